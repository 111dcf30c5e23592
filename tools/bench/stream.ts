/**
 * The streaming retargeter's cost per push, against batch inference's cost per frame, and its memory over a long
 * stream (docs/ARCHITECTURE.md, "Streaming").
 *
 *   npx tsx tools/bench/stream.ts [--model DIR] [--frames 3000] [--rounds 3] [--long 108000] [--long-seconds 300]
 *
 * onnxruntime-web WASM, one thread, under Node. The clip is LAFAN1 test.bvh (.cache/data, `python -m training
 * fetch`) at the model's 30 fps, cycled, onto the `child` preset. Side by side in one process, in rounds (the
 * CPU is shared: quote medians and ratios): batch `retarget` of `--frames` frames (ms per frame), the step engine
 * at the exact lookahead (padRight: 40 centred, 0 causal) and at 0, and the window engine at padRight (each push
 * timed alone: median and 99th percentile), with the latency in frames and ms. Then `--long` frames through the step engine (or as many as fit in `--long-seconds`), RSS and heap
 * sampled every 10,000 frames.
 */
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { parseArgs } from 'node:util';
import { createRetargeter, createStreamRetargeter, importBvh, loadBundle, presetRig, type Motion, type StreamRetargeter } from '../../src/index.js';

const { values } = parseArgs({
  options: {
    model: { type: 'string', default: join(import.meta.dirname, '..', '..', 'public', 'models', 'default') },
    frames: { type: 'string', default: '3000' }, rounds: { type: 'string', default: '3' },
    long: { type: 'string', default: '108000' }, 'long-seconds': { type: 'string', default: '300' },
  },
});
const FRAMES = Number(values.frames), ROUNDS = Number(values.rounds), LONG = Number(values.long), LONG_S = Number(values['long-seconds']);
const J = 22;

const c = importBvh(readFileSync(join(import.meta.dirname, '..', '..', '.cache', 'data', 'test.bvh'), 'utf8')).clip;
const clip: Motion = { ...c, fps: 30 };
const target = presetRig('child').skeleton;
const bundle = await loadBundle(values.model!, { stream: true });
const quant = (xs: number[], q: number): number => { const s = [...xs].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(q * s.length))]; };
const median = (xs: number[]): number => quant(xs, 0.5);
const frameOf = (k: number) => {
  const f = k % clip.frameCount;
  return { rotations: clip.rotations.subarray(f * J * 4, (f + 1) * J * 4), root: clip.rootPositions.subarray(f * 3, f * 3 + 3) };
};

async function timePushes(s: StreamRetargeter, n: number, warm = 100): Promise<number[]> {
  await s.reset();
  for (let k = 0; k < warm; k++) await s.push(frameOf(k));
  const ts: number[] = [];
  for (let k = warm; k < warm + n; k++) {
    const t0 = performance.now();
    await s.push(frameOf(k));
    ts.push(performance.now() - t0);
  }
  return ts;
}

const retargeter = await createRetargeter(bundle, { executionProviders: ['wasm'], numThreads: 1 });
const batchClip: Motion = { ...clip, frameCount: FRAMES, rotations: clip.rotations.slice(0, FRAMES * J * 4), rootPositions: clip.rootPositions.slice(0, FRAMES * 3) };
// The lookaheads worth timing: the exact one (padRight: 40 for the centred model, 0 for the causal one) and 0.
const PR = bundle.meta.padRight;
const lookaheads = [...new Set([PR, 0])];
const engines: { key: string; lookahead: number; s: StreamRetargeter; pushes: number }[] = [];
for (const lookahead of lookaheads) {
  engines.push({ key: `step${lookahead}`, lookahead, s: await createStreamRetargeter({ bundle, source: clip.skeleton, target, lookahead }), pushes: lookahead === PR ? FRAMES : Math.round(FRAMES / 4) });
}
engines.push({ key: `window${PR}`, lookahead: PR, s: await createStreamRetargeter({ bundle, source: clip.skeleton, target, engine: 'window' }), pushes: Math.round(FRAMES / 10) });
await retargeter.retarget(batchClip, target); // warm-up
const rows: Record<string, number[][]> = { batch: [] };
for (const e of engines) rows[e.key] = [];
for (let r = 0; r < ROUNDS; r++) {
  const t0 = performance.now();
  await retargeter.retarget(batchClip, target);
  rows.batch.push([(performance.now() - t0) / FRAMES]);
  for (const e of engines) rows[e.key].push(await timePushes(e.s, e.pushes));
}
const batchMs = median(rows.batch.flat());
const fps = bundle.meta.fps;
console.log(`model ${values.model} (padLeft ${bundle.meta.padLeft}, padRight ${PR}${bundle.meta.causal ? ', causal' : ''}), WASM 1 thread, Node ${process.version}; ${ROUNDS} rounds side by side`);
console.log(`batch retarget, ${FRAMES} frames: ${batchMs.toFixed(3)} ms per frame (median of rounds: ${rows.batch.flat().map((x) => x.toFixed(3)).join(', ')})`);
for (const e of engines) {
  const all = rows[e.key].flat();
  const med = median(all);
  // latency: the lookahead's frames of waiting at the source's rate, plus the push that completes the frame
  const latencyMs = (e.lookahead / fps) * 1000 + med;
  console.log(`${e.key.padEnd(9)} per push: median ${med.toFixed(3)} ms, p99 ${quant(all, 0.99).toFixed(3)} ms (${all.length} pushes; ${(med / batchMs).toFixed(2)}x the batch per-frame cost); latency ${e.s.latencyFrames} frames = ${latencyMs.toFixed(1)} ms at ${fps} fps`);
}

// Long run: RSS over many frames.
const long = await createStreamRetargeter({ bundle, source: clip.skeleton, target });
const t0 = performance.now();
const samples: string[] = [];
let k = 0, out = 0;
const rss0 = process.memoryUsage().rss;
for (; k < LONG; k++) {
  if (await long.push(frameOf(k))) out++;
  if (k % 10_000 === 9_999) {
    const m = process.memoryUsage();
    samples.push(`${k + 1}: rss ${(m.rss / 2 ** 20).toFixed(1)} MiB, heap ${(m.heapUsed / 2 ** 20).toFixed(1)} MiB`);
    if ((performance.now() - t0) / 1000 > LONG_S) { k++; break; }
  }
}
const rss1 = process.memoryUsage().rss;
console.log(`long stream: ${k} frames pushed (${out} out) in ${((performance.now() - t0) / 1000).toFixed(1)} s; RSS ${(rss0 / 2 ** 20).toFixed(1)} -> ${(rss1 / 2 ** 20).toFixed(1)} MiB`);
for (const s of samples) console.log(`  ${s}`);
for (const s of [...engines.map((e) => e.s), long]) await s.dispose();
await retargeter.dispose();
