/**
 * `npm run bench -- --stages [--frames 10000] [--runs 9] [--warm 3] [--character FILE] [--only parse,canonicalise,export,parts,glb]`: frames/s of the stages outside
 * the network, today's code against the code before the speed work (the verbatim copies in
 * tests/helpers/reference-*.ts), in one process, on the same inputs.
 *
 * Stages, on tests/helpers/data.ts `generateClip(frames)` (22 joints, 69 channels, 30 fps):
 * - parse: parseBvh of the text;
 * - canonicalise: bvhToMotion (cm) + canonicalise (mapping, rest alignment, canonical clip);
 * - export BVH: exportBvh of the copy onto the `child` preset (31 joints, back to file joints, Euler angles,
 *   finiteness, text), and its parts: canonicalToMotion, motionToBvh, writeBvh;
 * - write GLB: addAnimationToGltf of the copy onto an avatar (../shared/characters/valid, or --character).
 * Each pair is called alternately (old, new; then new, old: drift and load hit both alike), after warm-up calls;
 * the figures are medians of the CPU time (user + system) of --runs runs. Every pair's outputs are compared first (text ===, bytes equal,
 * float32 arrays bit-equal); a difference is printed and makes the exit status 1.
 */
import { existsSync, readFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import { parseBvh } from '../../src/bvh/parse.js';
import { bvhToMotion, motionToBvh } from '../../src/bvh/motion.js';
import { writeBvh } from '../../src/bvh/write.js';
import { canonicalise, canonicalToMotion } from '../../src/skeleton/canonicalise.js';
import { exportBvh } from '../../src/io.js';
import { presetRig } from '../../src/skeleton/presets.js';
import { copyRetarget } from '../../src/retarget/copy.js';
import { rigFromGltf } from '../../src/gltf/rig.js';
import { addAnimationToGltf } from '../../src/gltf/animation.js';
import { generateClip } from '../../tests/helpers/data.js';
import { avatarFiles, AVATAR_DIR } from '../../tests/helpers/characters.js';
import { writeBvh as refWriteBvh } from '../../tests/helpers/reference-bvh-writer.js';
import { bvhToMotion as refBvhToMotion, motionToBvh as refMotionToBvh } from '../../tests/helpers/reference-bvh-motion.js';
import { canonicalise as refCanonicalise, canonicalToMotion as refCanonicalToMotion } from '../../tests/helpers/reference-canonicalise.js';
import { exportBvh as refExportBvh } from '../../tests/helpers/reference-export.js';
import { addAnimationToGltf as refAddAnimationToGltf } from '../../tests/helpers/reference-gltf-animation.js';
import { parseBvh as refParseBvh } from '../../tests/helpers/reference-bvh-parse.js';

const median = (xs: number[]): number => {
  const s = xs.slice().sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
};
const kfps = (frames: number, ms: number) => (frames / ms).toFixed(0).padStart(6) + ' k';

/** Bit-level equality of what the stages return (strings, typed arrays, plain objects of them). */
function same(a: unknown, b: unknown): boolean {
  if (typeof a === 'string' || typeof a === 'number' || a === null || a === undefined) return Object.is(a, b);
  if (ArrayBuffer.isView(a)) {
    if (!ArrayBuffer.isView(b) || a.byteLength !== b.byteLength) return false;
    const x = new Uint8Array(a.buffer, a.byteOffset, a.byteLength), y = new Uint8Array(b.buffer, b.byteOffset, b.byteLength);
    for (let i = 0; i < x.length; i++) if (x[i] !== y[i]) return false;
    return true;
  }
  if (Array.isArray(a)) return Array.isArray(b) && a.length === b.length && a.every((v, i) => same(v, b[i]));
  if (typeof a === 'object') {
    const ka = Object.keys(a as object).sort(), kb = Object.keys(b as object).sort();
    return same(ka, kb) && ka.every((k) => same((a as Record<string, unknown>)[k], (b as Record<string, unknown>)[k]));
  }
  return a === b;
}

/**
 * CPU time of this process (user + system, ms). On a machine whose cores are shared with other jobs, wall time
 * counts the time other processes held the core; CPU time does not (V8's parallel GC threads are counted).
 */
const cpuMs = (): number => { const u = process.cpuUsage(); return (u.user + u.system) / 1000; };

interface Pair { stage: string; oldMs: number; newMs: number; identical: boolean }

/** Time `oldFn` and `newFn` alternately; medians of `runs` runs after `warm` warm-up calls of each. */
function compare(stage: string, frames: number, runs: number, warm: number, oldFn: () => unknown, newFn: () => unknown, key: (r: unknown) => unknown = (r) => r): Pair {
  const identical = same(key(oldFn()), key(newFn()));
  for (let i = 0; i < warm; i++) { oldFn(); newFn(); }
  const a: number[] = [], b: number[] = [];
  for (let r = 0; r < runs; r++) {
    const order = r % 2 === 0 ? [0, 1] : [1, 0];
    for (const k of order) {
      const t0 = cpuMs();
      (k === 0 ? oldFn : newFn)();
      (k === 0 ? a : b).push(cpuMs() - t0);
    }
  }
  const p: Pair = { stage, oldMs: median(a), newMs: median(b), identical };
  process.stdout.write(`| ${stage.padEnd(34)} | ${p.oldMs.toFixed(1).padStart(7)} | ${p.newMs.toFixed(1).padStart(7)} | ${kfps(frames, p.oldMs)} | ${kfps(frames, p.newMs)} | ${(p.oldMs / p.newMs).toFixed(2).padStart(5)}x | ${identical ? 'yes' : '**NO**'} |\n`);
  return p;
}

export async function stagesMain(argv: string[]): Promise<number> {
  const { values } = parseArgs({
    args: argv, strict: true, allowPositionals: false,
    options: { frames: { type: 'string' }, runs: { type: 'string' }, warm: { type: 'string' }, character: { type: 'string' }, only: { type: 'string' } },
  });
  const frames = Math.max(1, Number(values.frames ?? 10_000) || 10_000);
  const runs = Math.max(5, Number(values.runs ?? 9) || 9);
  const warm = Math.max(1, Number(values.warm ?? 3) || 3);
  const only = values.only?.split(',');
  const want = (k: string) => !only || only.includes(k);
  const { text } = generateClip(frames);
  process.stdout.write(`Stages at ${frames.toLocaleString('en')} frames (generateClip, 22 joints, 69 channels): medians of the CPU time of ${runs} alternating runs after ${warm} warm-up calls each; frames/s in thousands.\n\n`);
  process.stdout.write('| stage | before ms | now ms | before frames/s | now frames/s | speed-up | identical output |\n|---|---:|---:|---:|---:|---:|---|\n');
  const pairs: Pair[] = [];
  if (want('parse')) pairs.push(compare('parse (parseBvh)', frames, runs, warm, () => refParseBvh(text), () => parseBvh(text)));
  const file = parseBvh(text);
  const canonKey = (r: unknown) => { const c = (r as ReturnType<typeof canonicalise>).clip; return [c.rotations, c.rootPositions, (r as ReturnType<typeof canonicalise>).rig.restAlign]; };
  if (want('canonicalise')) pairs.push(compare('canonicalise (bvhToMotion + canonicalise)', frames, runs, warm,
    () => refCanonicalise(refBvhToMotion(file, { units: 'cm' }).motion), () => canonicalise(bvhToMotion(file, { units: 'cm' }).motion), canonKey));
  const { clip } = canonicalise(bvhToMotion(file, { units: 'cm' }).motion);
  const child = presetRig('child');
  const motion = copyRetarget(clip, child.skeleton);
  if (want('export')) pairs.push(compare('export BVH (exportBvh onto child)', frames, runs, warm, () => refExportBvh(motion, child), () => exportBvh(motion, child)));
  const fileMotion = canonicalToMotion(motion, child);
  if (want('parts')) pairs.push(compare('  part: canonicalToMotion', frames, runs, warm, () => refCanonicalToMotion(motion, child), () => canonicalToMotion(motion, child),
    (r) => [(r as typeof fileMotion).rotations, (r as typeof fileMotion).rootPositions]));
  const tpl = child.source!.bvh, scale = child.source!.scale;
  if (want('parts')) pairs.push(compare('  part: motionToBvh', frames, runs, warm, () => refMotionToBvh(fileMotion, tpl, scale), () => motionToBvh(fileMotion, tpl, scale)));
  const out = motionToBvh(fileMotion, tpl, scale);
  if (want('parts')) pairs.push(compare('  part: writeBvh', frames, runs, warm, () => refWriteBvh(out), () => writeBvh(out)));
  const charFile = values.character ? resolve(values.character) : avatarFiles()[0] ? join(AVATAR_DIR, avatarFiles()[0]) : null;
  if (!want('glb')) { /* skipped */ } else if (charFile && existsSync(charFile)) {
    const bytes = new Uint8Array(readFileSync(charFile));
    const rig = await rigFromGltf(bytes, { fileName: charFile });
    const m = copyRetarget(clip, rig.skeleton);
    pairs.push(compare(`write GLB (addAnimationToGltf, ${rig.fileSkeleton.names.length} joints)`, frames, runs, warm,
      () => refAddAnimationToGltf(bytes, m, rig), () => addAnimationToGltf(bytes, m, rig)));
  } else {
    process.stdout.write('| write GLB | - | - | - | - | - | no avatar in ../shared/characters/valid and no --character |\n');
  }
  return pairs.every((p) => p.identical) ? 0 : 1;
}

const invoked = process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url);
if (invoked) {
  stagesMain(process.argv.slice(2)).then((code) => { process.exitCode = code; }, (e) => {
    process.stderr.write(`bench --stages: ${e instanceof Error ? e.stack ?? e.message : String(e)}\n`);
    process.exitCode = 1;
  });
}
