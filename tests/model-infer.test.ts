/**
 * Windowed inference through the tiny TDCN fixture (tests/fixtures/tiny-model, see make_tiny_model.py):
 * parity with onnxruntime-python, windowed == whole-sequence, progress, abort, and a 100,000-frame clip
 * within a memory bound.
 */
import { fileURLToPath } from 'node:url';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import expected from './fixtures/tiny-model/expected.json' with { type: 'json' };
import { loadBundle, type ModelBundle } from '../src/model/bundle.js';
import { DEFAULT_WINDOW_SIZE, runWindowed } from '../src/model/infer.js';
import { createSession, type ModelSession } from '../src/model/session.js';

const FIXTURE = fileURLToPath(new URL('./fixtures/tiny-model', import.meta.url));
const C = 223;
const PAD = 40;

let bundle: ModelBundle;
let session: ModelSession;

beforeAll(async () => {
  bundle = await loadBundle(FIXTURE);
  session = await createSession(bundle.onnx, { executionProviders: ['wasm'], inputName: 'x', outputName: 'y' });
});
afterAll(async () => {
  await session?.release();
});

/** Deterministic pseudo-features `[T, C]`. */
function features(T: number, seed = 1): Float32Array {
  const x = new Float32Array(T * C);
  for (let t = 0; t < T; t++) {
    for (let c = 0; c < C; c++) x[t * C + c] = Math.sin(0.21 * t * (1 + (c % 5)) + 0.7 * c + seed) + 0.1 * Math.cos(0.05 * t + c);
  }
  return x;
}

/** Whole-sequence reference: edge-pad by PAD frames on each side and run the graph once. */
async function wholeSequence(x: Float32Array, T: number): Promise<Float32Array> {
  const L = T + 2 * PAD;
  const padded = new Float32Array(L * C);
  for (let i = 0; i < L; i++) {
    const f = Math.min(T - 1, Math.max(0, i - PAD));
    padded.set(x.subarray(f * C, (f + 1) * C), i * C);
  }
  const y = await session.run(padded, [1, L, C]);
  expect(y.dims).toEqual([1, T, 91]);
  return y.data;
}

function maxAbsDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  expect(a.length).toBe(b.length);
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

describe('tiny model parity', () => {
  it('matches the stored onnxruntime-python output to 1e-5', async () => {
    const [N, L, Cin] = expected.inputShape;
    const { A, B, C: Cn, D, E } = expected.input;
    const x = new Float32Array(N * L * Cin);
    for (let n = 0; n < N; n++) {
      for (let t = 0; t < L; t++) {
        for (let c = 0; c < Cin; c++) x[(n * L + t) * Cin + c] = Math.sin(A * t + B * c + Cn * n) + D * Math.cos(E * t * ((c % 7) + 1));
      }
    }
    expect(maxAbsDiff(x.subarray(0, 8), expected.inputProbe.map(Math.fround))).toBe(0);
    const y = await session.run(x, [N, L, Cin]);
    expect(y.dims).toEqual(expected.outputShape);
    expect(maxAbsDiff(y.data, expected.output)).toBeLessThan(1e-5);
  });

  it('has a dynamic batch dimension', async () => {
    const T = 5, L = T + 2 * PAD;
    const one = features(L, 3);
    const two = new Float32Array(2 * L * C);
    two.set(one, 0);
    two.set(one, L * C);
    const y1 = await session.run(one, [1, L, C]);
    const y2 = await session.run(two, [2, L, C]);
    expect(y2.dims).toEqual([2, T, 91]);
    expect(maxAbsDiff(y2.data.subarray(0, T * 91), y1.data)).toBeLessThan(1e-6);
    expect(maxAbsDiff(y2.data.subarray(T * 91), y1.data)).toBeLessThan(1e-6);
  });
});

describe('runWindowed', () => {
  it.each([
    { T: 200, W: 1 },
    { T: 200, W: 7 }, // does not divide T
    { T: 200, W: 64 },
    { T: 200, W: 200 },
    { T: 200, W: 512 }, // larger than T
    { T: 25, W: 4 }, // T smaller than pad
    { T: 1, W: 512 },
    { T: 3, W: 2 },
  ])('equals whole-sequence inference (T=$T, W=$W)', async ({ T, W }) => {
    const x = features(T);
    const whole = await wholeSequence(x, T);
    const windowed = await runWindowed(session, x, T, { pad: PAD, windowSize: W });
    expect(windowed.length).toBe(T * 91);
    expect(maxAbsDiff(windowed, whole)).toBeLessThan(1e-5);
  });

  it('reports increasing progress up to T, once per window', async () => {
    const T = 1000, W = 300;
    const calls: [number, number][] = [];
    await runWindowed(session, features(T), T, { pad: PAD, windowSize: W, onProgress: (d, t) => calls.push([d, t]) });
    expect(calls).toEqual([[300, T], [600, T], [900, T], [1000, T]]);
  });

  it('rejects with an AbortError when aborted before the start', async () => {
    const ac = new AbortController();
    ac.abort();
    await expect(runWindowed(session, features(10), 10, { pad: PAD, signal: ac.signal }))
      .rejects.toMatchObject({ name: 'AbortError' });
  });

  it('stops between windows when aborted during a run', async () => {
    const ac = new AbortController();
    const done: number[] = [];
    const T = 400;
    const p = runWindowed(session, features(T), T, {
      pad: PAD, windowSize: 50, signal: ac.signal,
      onProgress: (d) => { done.push(d); if (d >= 100) ac.abort(); },
    });
    const err = await p.then(() => null, (e: unknown) => e);
    expect(err).toBeInstanceOf(Error);
    expect((err as Error).name).toBe('AbortError');
    expect(done).toEqual([50, 100]);
  });

  it('rejects bad arguments', async () => {
    await expect(runWindowed(session, features(10), 10, { pad: PAD, windowSize: 0 })).rejects.toThrow(/windowSize/);
    await expect(runWindowed(session, features(10), 0, { pad: PAD })).rejects.toThrow(/T must be/);
    await expect(runWindowed(session, new Float32Array(10 * C + 1), 10, { pad: PAD })).rejects.toThrow(/features length/);
    await expect(runWindowed(session, features(10), 10, { pad: 39 })).rejects.toThrow(/is pad=39 right/);
  });

  it('gives the same float32 values for every window of 512 frames or more (the default included)', async () => {
    // DEFAULT_WINDOW_SIZE was raised from 512 for speed on the promise that the output does not change.
    const T = 5000, x = features(T, 3);
    const ref = await runWindowed(session, x, T, { pad: PAD, windowSize: 512 });
    for (const W of [DEFAULT_WINDOW_SIZE, 1000, 4096, T]) {
      const y = await runWindowed(session, x, T, { pad: PAD, windowSize: W });
      expect(Buffer.from(y.buffer).equals(Buffer.from(ref.buffer)), `window ${W}`).toBe(true);
    }
    expect(DEFAULT_WINDOW_SIZE).toBeGreaterThanOrEqual(512);
  });
  it('runs a 100,000-frame clip with memory bounded by the window size', async () => {
    const T = 100_000;
    const x = new Float32Array(T * C);
    for (let i = 0; i < x.length; i++) x[i] = Math.sin(i * 0.001);
    const outputBytes = T * 91 * 4;
    const mem = () => {
      const m = process.memoryUsage();
      return { js: m.heapUsed + m.arrayBuffers, rss: m.rss };
    };
    const before = mem();
    let peakJs = 0, peakRss = 0, calls = 0;
    const t0 = performance.now();
    const y = await runWindowed(session, x, T, {
      pad: PAD, windowSize: 512,
      onProgress: () => {
        calls++;
        const m = mem();
        peakJs = Math.max(peakJs, m.js);
        peakRss = Math.max(peakRss, m.rss);
      },
    });
    const ms = performance.now() - t0;
    expect(y.length).toBe(T * 91);
    expect(calls).toBe(Math.ceil(T / 512));
    const MB = 1024 * 1024;
    // Beyond the [T, 91] result itself, growth stays far below the 89 MB input (a whole-sequence padded
    // copy alone would exceed it).
    expect(peakJs - before.js).toBeLessThan(outputBytes + 32 * MB);
    expect(peakRss - before.rss).toBeLessThan(outputBytes + 64 * MB);
    // Spot-check the stitching: the first 300 frames against whole-sequence inference over them (the
    // first 300 outputs only see frames < 341).
    const head = await wholeSequence(x.subarray(0, 400 * C), 400);
    expect(maxAbsDiff(y.subarray(0, 300 * 91), head.subarray(0, 300 * 91))).toBeLessThan(1e-5);
    expect(ms).toBeLessThan(30_000);
  });
});
