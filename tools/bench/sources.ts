/**
 * `npx tsx tools/bench/sources.ts [--runs 5] [--seconds 60] [--character FILE]`: every source format, read to
 * written, onto a character. For each format (BVH; binary FBX and GLB written by Blender from that BVH; a
 * VRMA written by the library) a clip of `--seconds` of LAFAN1 test.bvh (30 fps) is read with `importMotion`,
 * retargeted with the network (onnxruntime-web WASM, one thread; the model loaded beforehand, as the page and
 * the batch workers do) onto a GLB character (`--character`, else the first avatar of ../shared/characters/valid,
 * else a humanoid GLB made by the test helpers), and written back into the character's GLB with the animation
 * (`addAnimationToGltf`). Medians of `--runs` runs after two warm-up runs, stages side by side in one process.
 */
import { existsSync, readFileSync } from 'node:fs';
import { parseArgs } from 'node:util';
import { join } from 'node:path';
import {
  addAnimationToGltf, copyRetarget, createRetargeter, importMotion, loadBundle, presetRig, retargetMotion, rigFromGltf, writeVrma,
} from '../../src/index.js';
import { readFbxMotion } from '../../src/fbx/index.js';
import { blenderExport } from '../../tests/helpers/blender.js';
import { AVATAR_DIR, avatarFiles, installFileReader, makeHumanoidGlb } from '../../tests/helpers/characters.js';
import { bvhFrames } from '../../tests/helpers/gltf-clips.js';
import { dataFile, readData } from '../../tests/helpers/data.js';
import { mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';

const { values } = parseArgs({ options: { runs: { type: 'string', default: '5' }, seconds: { type: 'string', default: '60' }, character: { type: 'string' } } });
const runs = Number(values.runs), frames = Math.round(Number(values.seconds) * 30);
installFileReader();
const dir = mkdtempSync(join(tmpdir(), 'tdcn-bench-sources-'));
const bvhPath = join(dir, 'clip.bvh');
writeFileSync(bvhPath, bvhFrames(readData('test.bvh'), 0, frames));
const vrmaBytes = writeVrma(copyRetarget((await importMotion(readFileSync(bvhPath), { fileName: 'clip.bvh' })).clip, presetRig('tall').skeleton), presetRig('tall'));
const inputs: [string, Uint8Array][] = [
  ['BVH', readFileSync(bvhPath)],
  ['FBX (Blender, binary)', readFileSync(blenderExport(bvhPath, { format: 'fbx', scale: 0.01, mixamoNames: true }))],
  ['GLB (Blender)', readFileSync(blenderExport(bvhPath, { format: 'glb', scale: 0.01 }))],
  ['VRMA (this library)', vrmaBytes],
];
void dataFile;
let characterName: string, characterBytes: Uint8Array;
if (values.character) { characterName = values.character; characterBytes = readFileSync(values.character); }
else if (existsSync(AVATAR_DIR) && avatarFiles().length) { characterName = avatarFiles()[0]; characterBytes = readFileSync(join(AVATAR_DIR, characterName)); }
else { characterName = 'a humanoid GLB made by tests/helpers/characters.ts'; characterBytes = await makeHumanoidGlb({ naming: 'mixamo' }); }
const retargeter = await createRetargeter(await loadBundle(join(import.meta.dirname, '..', '..', 'public', 'models', 'default')), { executionProviders: ['wasm'], numThreads: 1 });
const median = (xs: number[]) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

console.log(`sources: ${frames} frames (${values.seconds} s at 30 fps) of LAFAN1 test.bvh onto ${characterName}, network on WASM, 1 thread; medians of ${runs} runs after 2 warm-ups`);
console.log('| source | bytes | read ms | character rig ms | network ms | write GLB ms | read to written ms |\n|---|---:|---:|---:|---:|---:|---:|');
for (const [name, bytes] of inputs) {
  const t: Record<string, number[]> = { read: [], rig: [], net: [], write: [], total: [] };
  for (let r = 0; r < runs + 2; r++) {
    const t0 = performance.now();
    const src = await importMotion(bytes, { fileName: name, readers: { fbx: readFbxMotion } });
    const t1 = performance.now();
    const rig = await rigFromGltf(characterBytes, { fileName: characterName });
    const t2 = performance.now();
    const { motion } = await retargetMotion(src, rig, { method: 'tdcn', retargeter });
    const t3 = performance.now();
    const glb = addAnimationToGltf(characterBytes, motion, rig, { name: 'clip' });
    const t4 = performance.now();
    if (!(glb.length > characterBytes.length)) throw new Error('no animation written');
    if (r < 2) continue;
    t.read.push(t1 - t0); t.rig.push(t2 - t1); t.net.push(t3 - t2); t.write.push(t4 - t3); t.total.push(t4 - t0);
  }
  console.log(`| ${name} | ${bytes.length.toLocaleString('en')} | ${median(t.read).toFixed(0)} | ${median(t.rig).toFixed(0)} | ${median(t.net).toFixed(0)} | ${median(t.write).toFixed(0)} | **${median(t.total).toFixed(0)}** |`);
}
await retargeter.dispose();
