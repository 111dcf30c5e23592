/**
 * Writes the reader-agreement cases for tests/python/test_bvh_readers.py: for every preset and every rig the
 * tests know (tests/helpers/rig-corpus.ts) as the target and both methods (copy, the shipped network), the
 * BVH the library writes (`<n>.bvh`) and the library's own FK of that output on the rig's file joints
 * (`<n>.json`: `{ name, method, scale, joints, frames, positions }`, positions `[F, J, 3]` flat, cm).
 *
 * Usage: tsx tests/helpers/write-reader-cases.ts OUT_DIR
 */
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import {
  canonicalToMotion, copyRetarget, createRetargeter, exportBvh, forwardKinematics, importParsedBvh, loadBundle,
  parseBvh, presetRig, rigFromBvh, TARGET_PRESETS, type CanonicalRig,
} from '../../src/index.js';
import { dataFile } from './data.js';
import { rigCorpus } from './rig-corpus.js';
import { firstFrames } from './rigs.js';

const out = process.argv[2];
if (!out) {
  console.error('usage: tsx tests/helpers/write-reader-cases.ts OUT_DIR');
  process.exit(2);
}
mkdirSync(out, { recursive: true });
const REPO = resolve(import.meta.dirname, '..', '..');
const source = importParsedBvh(firstFrames(parseBvh(readFileSync(dataFile('test2.bvh'), 'utf8')), 30), { fileName: 'test2.bvh' }).clip;
const targets: { name: string; rig: CanonicalRig }[] = [
  ...TARGET_PRESETS.map((p) => ({ name: `preset ${p.name}`, rig: presetRig(p.name) })),
  ...rigCorpus(2).map((c) => ({ name: c.name, rig: rigFromBvh(c.bvh, { fileName: c.name }) })),
];
const retargeter = await createRetargeter(await loadBundle(join(REPO, 'public', 'models', 'default')), { executionProviders: ['wasm'], numThreads: 1 });
let n = 0;
for (const { name, rig } of targets) {
  for (const method of ['copy', 'tdcn'] as const) {
    const motion = method === 'copy' ? copyRetarget(source, rig.skeleton) : (await retargeter.retarget(source, rig.skeleton)).motion;
    const m = canonicalToMotion(motion, rig);
    const p = forwardKinematics(m.skeleton.parents, m.skeleton.offsets, m.rotations, m.rootPositions, m.translations).positions;
    writeFileSync(join(out, `${n}.bvh`), exportBvh(motion, rig));
    writeFileSync(join(out, `${n}.json`), JSON.stringify({
      name, method, scale: rig.source!.scale, joints: m.skeleton.names.length, frames: m.frameCount, positions: Array.from(p),
    }));
    n++;
  }
}
await retargeter.dispose();
console.log(`wrote ${n} cases to ${out}`);
