/**
 * `npx tsx tools/bench/outside-session.ts [--frames 10000] [--runs 25]`: CPU ms of what `retargeter.retarget`
 * does outside the onnxruntime session, on a generated clip (Frame Time 0.033333) onto the `child` preset with
 * the default bundle: resampling to the model's 30 fps and back (skipped since the clip is within
 * SAME_RATE_TOLERANCE of it, timed here for comparison), the features, their normalisation and the decoding
 * (of a synthetic network output). Medians of --runs runs, one process.
 */
import { parseArgs } from 'node:util';
import { buildInputFeatures, decodeOutput, importBvh, loadBundle, normaliseFeatures, presetRig, resampleMotion, type Motion } from '../../src/index.js';
import { generateClip } from '../../tests/helpers/data.js';

const { values } = parseArgs({ options: { frames: { type: 'string' }, runs: { type: 'string' } } });
const T = Number(values.frames ?? 10000), runs = Number(values.runs ?? 25);
const bundle = await loadBundle(new URL('../../public/models/default', import.meta.url).pathname);
const rig = presetRig('child');
const clip = importBvh(generateClip(T).text, { fileName: 'bench.bvh' }).clip;
const cpu = (fn: () => void) => { const c = process.cpuUsage(); fn(); const d = process.cpuUsage(c); return (d.user + d.system) / 1000; };
const acc: Record<string, number[]> = {};
const y = new Float32Array(T * bundle.outputChannels).map((_, i) => Math.sin(i));
const add = (k: string, ms: number) => (acc[k] ??= []).push(ms);
for (let r = 0; r < runs; r++) {
  let m!: Motion, f!: ReturnType<typeof buildInputFeatures>, d!: Motion;
  add('resample to 30 fps (skipped now)', cpu(() => { m = resampleMotion(clip, bundle.meta.fps, T); }));
  add('features', cpu(() => { f = buildInputFeatures(clip, rig.skeleton.offsets, bundle.meta.rootNormalisation); }));
  add('normalise', cpu(() => normaliseFeatures(f.features, bundle.mean, bundle.std, bundle.clip)));
  add('decode', cpu(() => { d = decodeOutput(y, rig.skeleton, f.origin, bundle.meta.fps, bundle.meta.rootNormalisation); }));
  add('resample back (skipped now)', cpu(() => resampleMotion(d, clip.fps, T)));
  void m;
}
const med = (xs: number[]) => xs.slice().sort((a, b) => a - b)[xs.length >> 1];
process.stdout.write(`${T} frames (source ${clip.fps.toFixed(4)} fps), CPU ms, medians of ${runs} runs\n\n| part | CPU ms |\n|---|---:|\n`);
for (const [k, v] of Object.entries(acc)) process.stdout.write(`| ${k} | ${med(v).toFixed(1)} |\n`);
