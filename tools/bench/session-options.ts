/**
 * `npx tsx tools/bench/session-options.ts [--model DIR] [--frames 10000] [--runs 5] [--threads 1,2]
 *   [--windows 512,1024,2048,4096] [--variants base,mem,...]`: what onnxruntime-web's session options and the
 * window size do to the network's time, side by side.
 *
 * For each thread count (its own Node process: `ort.env.wasm.numThreads` is process-wide) every variant gets its
 * own session on the same normalised features of a generated clip (tests/helpers/data.ts, onto the `child`
 * preset); the (variant, window) pairs are run round-robin, so load drift hits all alike. Each pair's output is
 * compared with the first pair's (bit-equal, or the max abs difference is printed). Medians of wall and CPU
 * (user + system) milliseconds of --runs rounds after one warm-up round. Variants (onnxruntime-web 1.31 passes
 * `enableCpuMemArena` and `enableMemPattern` as false unless given):
 *   base: what src/model/session.ts creates (graphOptimizationLevel 'all');
 *   arena, mem, arena+mem: enableCpuMemArena / enableMemPattern true;
 *   basic, extended, disabled: lower graphOptimizationLevel;
 *   parallel: executionMode 'parallel';
 *   nospin: session.intra_op.allow_spinning 0 (the pool's threads sleep between ops);
 *   fdo: freeDimensionOverrides N=1, T_padded=window + context (every window full length: the last one is
 *     edge-padded and cut).
 */
import { spawnSync } from 'node:child_process';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import type * as Ort from 'onnxruntime-web';
import { buildInputFeatures, importBvh, loadBundle, normaliseFeatures, presetRig } from '../../src/index.js';
import { generateClip } from '../../tests/helpers/data.js';

const REPO = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const SELF = fileURLToPath(import.meta.url);
const TSX = join(REPO, 'node_modules', 'tsx', 'dist', 'cli.mjs');
const median = (xs: number[]) => { const s = xs.slice().sort((a, b) => a - b); const m = s.length >> 1; return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2; };

function variants(window: number, context: number): Record<string, Ort.InferenceSession.SessionOptions> {
  const base: Ort.InferenceSession.SessionOptions = { executionProviders: ['wasm'], graphOptimizationLevel: 'all' };
  return {
    base,
    arena: { ...base, enableCpuMemArena: true },
    mem: { ...base, enableMemPattern: true },
    'arena+mem': { ...base, enableCpuMemArena: true, enableMemPattern: true },
    basic: { ...base, graphOptimizationLevel: 'basic' },
    extended: { ...base, graphOptimizationLevel: 'extended' },
    disabled: { ...base, graphOptimizationLevel: 'disabled' },
    parallel: { ...base, executionMode: 'parallel' },
    nospin: { ...base, extra: { session: { intra_op: { allow_spinning: '0' } } } },
    fdo: { ...base, freeDimensionOverrides: { N: 1, T_padded: window + context } },
  };
}

async function child(modelDir: string, frames: number, runs: number, threads: number, windows: number[], names: string[]): Promise<void> {
  const ort = await import('onnxruntime-web');
  ort.env.wasm.numThreads = threads;
  const bundle = await loadBundle(modelDir);
  const { padLeft, padRight } = bundle.meta;
  const { clip } = importBvh(generateClip(frames).text, { units: 'cm' });
  const { features } = buildInputFeatures(clip, presetRig('child').skeleton.offsets, bundle.meta.rootNormalisation);
  normaliseFeatures(features, bundle.mean, bundle.std, bundle.clip);
  const C = bundle.inputChannels, Co = bundle.outputChannels, T = frames;
  const pairs: { name: string; W: number; session: Ort.InferenceSession; full: boolean }[] = [];
  for (const name of names) {
    for (const W of windows) {
      const opts = variants(W, padLeft + padRight)[name];
      if (!opts) throw new Error(`unknown variant ${name}`);
      // One session per window only where the window is part of the options.
      const shared = name !== 'fdo' ? pairs.find((p) => p.name === name)?.session : undefined;
      pairs.push({ name, W, session: shared ?? await ort.InferenceSession.create(bundle.onnx, opts), full: name === 'fdo' });
    }
  }
  const run = async (p: (typeof pairs)[number]) => {
    const out = new Float32Array(T * Co);
    for (let start = 0; start < T; start += p.W) {
      const w0 = Math.min(p.W, T - start), w = p.full ? p.W : w0, L = w + padLeft + padRight;
      const x = new Float32Array(L * C);
      for (let i = 0; i < L; i++) { const f = Math.min(T - 1, Math.max(0, start - padLeft + i)); x.set(features.subarray(f * C, (f + 1) * C), i * C); }
      const r = await p.session.run({ [bundle.meta.onnx.input]: new ort.Tensor('float32', x, [1, L, C]) });
      out.set((r[bundle.meta.onnx.output].data as Float32Array).subarray(0, w0 * Co), start * Co);
    }
    return out;
  };
  const wall = pairs.map(() => [] as number[]), cpu = pairs.map(() => [] as number[]);
  const diff: number[] = [];
  let ref: Float32Array | null = null;
  for (let r = -1; r < runs; r++) {
    for (const [k, p] of pairs.entries()) {
      const c0 = process.cpuUsage(), t0 = performance.now();
      const y = await run(p);
      const dt = performance.now() - t0, c = process.cpuUsage(c0);
      if (r < 0) {
        ref ??= y;
        let d = 0;
        for (let i = 0; i < y.length; i++) d = Math.max(d, Math.abs(y[i] - ref[i]));
        diff[k] = d;
        continue;
      }
      wall[k].push(dt); cpu[k].push((c.user + c.system) / 1000);
    }
  }
  process.stdout.write(JSON.stringify(pairs.map((p, k) => ({ threads, variant: p.name, window: p.W, wallMs: median(wall[k]), cpuMs: median(cpu[k]), maxAbsDiff: diff[k] }))) + '\n');
}

async function main(): Promise<void> {
  const { values } = parseArgs({
    options: {
      model: { type: 'string' }, frames: { type: 'string' }, runs: { type: 'string' }, threads: { type: 'string' },
      windows: { type: 'string' }, variants: { type: 'string' }, child: { type: 'string' },
    },
  });
  const modelDir = resolve(values.model ?? join(REPO, 'public', 'models', 'default'));
  const frames = Number(values.frames ?? 10000), runs = Number(values.runs ?? 5);
  const windows = (values.windows ?? '512,1024,2048,4096').split(',').map(Number);
  const names = (values.variants ?? Object.keys(variants(1, 0)).join(',')).split(',');
  if (values.child) return child(modelDir, frames, runs, Number(values.child), windows, names);
  const rows: { threads: number; variant: string; window: number; wallMs: number; cpuMs: number; maxAbsDiff: number }[] = [];
  for (const t of (values.threads ?? '1,2').split(',').map(Number)) {
    const r = spawnSync(process.execPath, [TSX, SELF, '--child', String(t), '--model', modelDir, '--frames', String(frames), '--runs', String(runs), '--windows', windows.join(','), '--variants', names.join(',')], { encoding: 'utf8', maxBuffer: 2 ** 26 });
    if (r.status !== 0) throw new Error(`child ${t} failed: ${r.stderr.trim().split('\n').slice(-3).join(' | ')}`);
    rows.push(...JSON.parse(r.stdout.trim().split('\n').pop()!));
  }
  process.stdout.write(`${frames} frames, ${runs} rounds; wall / CPU ms (medians); max abs diff vs the first pair\n\n`);
  process.stdout.write('| threads | variant | window | wall ms | CPU ms | max abs diff |\n|---:|---|---:|---:|---:|---:|\n');
  for (const x of rows) process.stdout.write(`| ${x.threads} | ${x.variant} | ${x.window} | ${x.wallMs.toFixed(0)} | ${x.cpuMs.toFixed(0)} | ${x.maxAbsDiff === 0 ? '0' : x.maxAbsDiff.toExponential(1)} |\n`);
}

main().catch((e) => { process.stderr.write(`session-options: ${e instanceof Error ? e.stack : String(e)}\n`); process.exitCode = 1; });
