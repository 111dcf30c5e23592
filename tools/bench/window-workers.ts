/**
 * `npx tsx tools/bench/window-workers.ts [--model DIR] [--frames 10000] [--runs 5] [--window 2048]`: the network on
 * both cores two ways, side by side: one onnxruntime-web session with two WASM threads (intra-op: each
 * convolution split between the threads, what `numThreads: 2` does), against two worker threads with a
 * one-thread session each, the windows dealt out between them (inter-window: no synchronisation inside a window).
 * One process per configuration (`numThreads` is process-wide); the sessions are made before the timed runs, as
 * the retargeter's are. The features are those of a generated clip onto the `child` preset; every configuration's
 * output is checked bit-equal to one session's. Medians of --runs runs after one warm-up run.
 */
import { spawnSync } from 'node:child_process';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import { isMainThread, parentPort, Worker, workerData } from 'node:worker_threads';
import { buildInputFeatures, createSession, importBvh, loadBundle, normaliseFeatures, presetRig } from '../../src/index.js';
import { runWindowed } from '../../src/model/infer.js';
import { generateClip } from '../../tests/helpers/data.js';

const REPO = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const SELF = fileURLToPath(import.meta.url);
const TSX = join(REPO, 'node_modules', 'tsx', 'dist', 'cli.mjs');
const median = (xs: number[]) => { const s = xs.slice().sort((a, b) => a - b); const m = s.length >> 1; return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2; };

interface Job { modelDir: string; features: SharedArrayBuffer; out: SharedArrayBuffer; T: number; window: number; index: number; count: number }

/** A worker: one single-thread session; on each 'run' it does windows index, index + count, ... into `out`. */
async function windowWorker(job: Job): Promise<void> {
  const bundle = await loadBundle(job.modelDir);
  const session = await createSession(bundle.onnx, { executionProviders: ['wasm'], numThreads: 1, inputName: bundle.meta.onnx.input, outputName: bundle.meta.onnx.output });
  const { padLeft, padRight } = bundle.meta;
  const C = bundle.inputChannels, Co = bundle.outputChannels, T = job.T, W = job.window;
  const features = new Float32Array(job.features), out = new Float32Array(job.out);
  parentPort!.on('message', async () => {
    for (let k = job.index; k * W < T; k += job.count) {
      const start = k * W, w = Math.min(W, T - start), L = w + padLeft + padRight;
      const x = new Float32Array(L * C);
      for (let i = 0; i < L; i++) { const f = Math.min(T - 1, Math.max(0, start - padLeft + i)); x.set(features.subarray(f * C, (f + 1) * C), i * C); }
      const y = await session.run(x, [1, L, C]);
      out.set(y.data.subarray(0, w * Co), start * Co);
    }
    parentPort!.postMessage('done');
  });
  parentPort!.postMessage('ready');
}

async function configuration(kind: string, modelDir: string, frames: number, runs: number, window: number): Promise<void> {
  const bundle = await loadBundle(modelDir);
  const { clip } = importBvh(generateClip(frames).text, { units: 'cm' });
  const { features } = buildInputFeatures(clip, presetRig('child').skeleton.offsets, bundle.meta.rootNormalisation);
  normaliseFeatures(features, bundle.mean, bundle.std, bundle.clip);
  const opts = { pad: bundle.meta.pad, padLeft: bundle.meta.padLeft, padRight: bundle.meta.padRight, windowSize: window };
  const ms: number[] = [];
  let y: Float32Array;
  if (kind === 'workers') {
    const shared = new SharedArrayBuffer(features.byteLength);
    new Float32Array(shared).set(features);
    const out = new SharedArrayBuffer(frames * bundle.outputChannels * 4);
    // Under tsx the worker registers its loader first (as src/cli/batch.ts does).
    const boot = `import('tsx/esm/api').then((m) => { m.register(); return import(${JSON.stringify(import.meta.url)}); })`;
    const workers = [0, 1].map((index) => new Worker(boot, { eval: true, workerData: { modelDir, features: shared, out, T: frames, window, index, count: 2 } satisfies Job }));
    await Promise.all(workers.map((w) => new Promise((ok) => w.once('message', ok))));
    for (let r = -1; r < runs; r++) {
      const t0 = performance.now();
      await Promise.all(workers.map((w) => new Promise((ok) => { w.once('message', ok); w.postMessage('run'); })));
      if (r >= 0) ms.push(performance.now() - t0);
    }
    y = new Float32Array(out).slice();
    await Promise.all(workers.map((w) => w.terminate()));
  } else {
    const session = await createSession(bundle.onnx, { executionProviders: ['wasm'], numThreads: kind === '2 threads' ? 2 : 1, inputName: bundle.meta.onnx.input, outputName: bundle.meta.onnx.output });
    for (let r = -1; r < runs; r++) {
      const t0 = performance.now();
      y = await runWindowed(session, features, frames, opts);
      if (r >= 0) ms.push(performance.now() - t0);
    }
    await session.release();
  }
  process.stdout.write(JSON.stringify({ kind, ms: median(ms), all: ms, hash: hash(y!) }) + '\n');
}

/** FNV-1a of the float32 bytes: equal outputs, equal hashes. */
function hash(y: Float32Array): string {
  const b = new Uint8Array(y.buffer, y.byteOffset, y.byteLength);
  let h = 0x811c9dc5;
  for (let i = 0; i < b.length; i++) h = Math.imul(h ^ b[i], 0x01000193) >>> 0;
  return h.toString(16);
}

async function main(): Promise<void> {
  const { values } = parseArgs({ options: { model: { type: 'string' }, frames: { type: 'string' }, runs: { type: 'string' }, window: { type: 'string' }, kind: { type: 'string' } } });
  const modelDir = resolve(values.model ?? join(REPO, 'public', 'models', 'default'));
  const frames = Number(values.frames ?? 10000), runs = Number(values.runs ?? 5), window = Number(values.window ?? 2048);
  if (values.kind) return configuration(values.kind, modelDir, frames, runs, window);
  const kinds = ['1 thread', '2 threads', 'workers'];
  const res: Record<string, { ms: number; hash: string }> = {};
  for (const kind of kinds) {
    const r = spawnSync(process.execPath, [TSX, SELF, '--kind', kind, '--model', modelDir, '--frames', String(frames), '--runs', String(runs), '--window', String(window)], { encoding: 'utf8', cwd: REPO, maxBuffer: 2 ** 26 });
    if (r.status !== 0) throw new Error(`${kind} failed: ${r.stderr.trim().split('\n').slice(-3).join(' | ')}`);
    res[kind] = JSON.parse(r.stdout.trim().split('\n').pop()!);
  }
  const one = res['1 thread'].ms;
  process.stdout.write(`${frames} frames, windows of ${window}, medians of ${runs} runs\n\n| configuration | ms | speed-up vs 1 thread | output equal to 1 thread |\n|---|---:|---:|---|\n`);
  const label: Record<string, string> = { '1 thread': 'one session, 1 WASM thread', '2 threads': 'one session, 2 WASM threads (intra-op)', workers: 'two worker threads, 1-thread session each (windows dealt out)' };
  for (const k of kinds) process.stdout.write(`| ${label[k]} | ${res[k].ms.toFixed(0)} | ${(one / res[k].ms).toFixed(2)}x | ${res[k].hash === res['1 thread'].hash ? 'yes' : 'NO'} |\n`);
}

if (isMainThread) main().catch((e) => { process.stderr.write(`window-workers: ${e instanceof Error ? e.stack : String(e)}\n`); process.exitCode = 1; });
else void windowWorker(workerData as Job);
