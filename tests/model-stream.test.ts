/**
 * The streaming retargeter (src/model/stream.ts): flushed output equals batch `retarget` for the exact lookahead,
 * on the step graph and on the windowed graph; what smaller lookaheads give; flat memory over many frames.
 */
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { runInNewContext } from 'node:vm';
import { setFlagsFromString } from 'node:v8';
import { describe, expect, it } from 'vitest';
import {
  copyRetarget, createCopyStream, createRetargeter, createStreamRetargeter, importBvh, loadBundle, motionPositions, presetRig,
  type Motion, type StreamOutputFrame, type StreamRetargeter,
} from '../src/index.js';
import { dataFile } from './helpers/data.js';

const DEFAULT = join(import.meta.dirname, '..', 'public', 'models', 'default');
const TINY = join(import.meta.dirname, 'fixtures', 'tiny-model');
const CAUSAL = join(import.meta.dirname, '..', 'public', 'models', 'causal');
const J = 22;

let lafan: Motion | null = null;
/**
 * `n` frames of LAFAN1 test.bvh from frame `from`, canonical, at exactly the model's 30 fps (the file's Frame Time
 * 0.033333 reads as 30.0003 fps, which batch `retarget` would resample).
 */
function clip(n: number, from = 0): Motion {
  const c = lafan ??= importBvh(readFileSync(dataFile('test.bvh'), 'utf8')).clip;
  expect(Math.abs(c.fps - 30)).toBeLessThan(1e-3);
  return {
    skeleton: c.skeleton, fps: 30, frameCount: n,
    rotations: c.rotations.slice(from * J * 4, (from + n) * J * 4), rootPositions: c.rootPositions.slice(from * 3, (from + n) * 3),
  };
}

async function streamAll(s: StreamRetargeter, m: Motion): Promise<{ motion: Motion; outAt: number[] }> {
  const frames: StreamOutputFrame[] = [];
  const outAt: number[] = []; // the push (0-based) that returned each frame; -1: flush
  for (let f = 0; f < m.frameCount; f++) {
    const out = await s.push({ rotations: m.rotations.subarray(f * J * 4, (f + 1) * J * 4), root: m.rootPositions.subarray(f * 3, f * 3 + 3) });
    if (out) { frames.push(out); outAt.push(f); }
  }
  for (const out of await s.flush()) { frames.push(out); outAt.push(-1); }
  expect(frames.map((o) => o.index)).toEqual([...Array(m.frameCount).keys()]);
  const rotations = new Float32Array(m.frameCount * J * 4), rootPositions = new Float32Array(m.frameCount * 3);
  frames.forEach((o, i) => { rotations.set(o.rotations, i * J * 4); rootPositions.set(o.root, i * 3); });
  return { motion: { skeleton: presetRig('child').skeleton, fps: m.fps, frameCount: m.frameCount, rotations, rootPositions }, outAt };
}

/** Max |world position difference| in cm per frame. */
function frameDiffs(a: Motion, b: Motion): number[] {
  const pa = motionPositions(a), pb = motionPositions(b);
  const out: number[] = [];
  for (let f = 0; f < a.frameCount; f++) {
    let d = 0;
    for (let i = f * J * 3; i < (f + 1) * J * 3; i++) d = Math.max(d, Math.abs(pa[i] - pb[i]));
    out.push(d);
  }
  return out;
}

describe('createStreamRetargeter, the default bundle', () => {
  const target = presetRig('child').skeleton;

  it('step graph, lookahead = padRight: flushed output equals batch retarget to 1e-4 cm; one network frame per push', async () => {
    const bundle = await loadBundle(DEFAULT, { stream: true });
    const m = clip(300);
    const batch = (await (await createRetargeter(bundle, { executionProviders: ['wasm'] })).retarget(m, target)).motion;
    const s = await createStreamRetargeter({ bundle, source: m.skeleton, target });
    expect([s.engine, s.latencyFrames, s.networkFramesPerPush]).toEqual(['step', 40, 1]);
    const { motion, outAt } = await streamAll(s, m);
    expect(outAt.slice(0, 260)).toEqual([...Array(260).keys()].map((i) => i + 40)); // frame f out with frame f + 40
    expect(outAt.slice(260).every((a) => a === -1)).toBe(true);
    const d = frameDiffs(motion, batch);
    expect(Math.max(...d)).toBeLessThan(1e-4);
    // a second clip after reset starts afresh (its own origin and edge padding)
    await s.reset();
    const m2 = clip(90, 500);
    const batch2 = (await (await createRetargeter(bundle, { executionProviders: ['wasm'] })).retarget(m2, target)).motion;
    expect(Math.max(...frameDiffs((await streamAll(s, m2)).motion, batch2))).toBeLessThan(1e-4);
    await s.dispose();
  }, 120_000);

  it('windowed graph, lookahead = padRight, equals batch too (a bundle without the step graph)', async () => {
    const bundle = await loadBundle(DEFAULT);
    const m = clip(120, 1000);
    const batch = (await (await createRetargeter(bundle, { executionProviders: ['wasm'] })).retarget(m, target)).motion;
    const s = await createStreamRetargeter({ bundle, source: m.skeleton, target });
    expect([s.engine, s.networkFramesPerPush]).toEqual(['window', 81]);
    expect(Math.max(...frameDiffs((await streamAll(s, m)).motion, batch))).toBeLessThan(1e-4);
  }, 120_000);

  it('a short clip (fewer frames than the latency) comes out whole at flush', async () => {
    const bundle = await loadBundle(DEFAULT, { stream: true });
    const m = clip(7, 200);
    const batch = (await (await createRetargeter(bundle, { executionProviders: ['wasm'] })).retarget(m, target)).motion;
    const s = await createStreamRetargeter({ bundle, source: m.skeleton, target });
    const { motion, outAt } = await streamAll(s, m);
    expect(outAt.every((a) => a === -1)).toBe(true);
    expect(Math.max(...frameDiffs(motion, batch))).toBeLessThan(1e-4);
  }, 60_000);

  it.each([0, 10, 20])('lookahead %i: frame f comes with frame f + lookahead; the last lookahead frames equal batch, earlier ones differ (both engines agree)', async (L) => {
    const bundle = await loadBundle(DEFAULT, { stream: true });
    const m = clip(240, 2000);
    const batch = (await (await createRetargeter(bundle, { executionProviders: ['wasm'] })).retarget(m, target)).motion;
    const s = await createStreamRetargeter({ bundle, source: m.skeleton, target, lookahead: L, engine: 'step' });
    expect([s.latencyFrames, s.networkFramesPerPush]).toEqual([L, 41 - L]);
    const { motion, outAt } = await streamAll(s, m);
    expect(outAt.slice(0, 240 - L)).toEqual([...Array(240 - L).keys()].map((i) => i + L));
    const d = frameDiffs(motion, batch);
    expect(Math.max(...d.slice(240 - L).concat([0]))).toBeLessThan(1e-4); // made at flush: exact
    const early = d.slice(0, 240 - L).sort((a, b) => a - b);
    const median = early[early.length >> 1], max = early[early.length - 1];
    console.log(`lookahead ${L}: vs batch, world joint positions, median ${median.toFixed(3)} cm, max ${max.toFixed(3)} cm per frame`);
    expect(max).toBeGreaterThan(1e-3);
    // the windowed engine gives the same frames
    const w = await createStreamRetargeter({ bundle, source: m.skeleton, target, lookahead: L, engine: 'window' });
    expect(w.engine).toBe('window');
    expect(Math.max(...frameDiffs((await streamAll(w, m)).motion, motion))).toBeLessThan(1e-4);
  }, 180_000);

  it('rejects a lookahead beyond padRight, another frame rate, bad frames, push after flush', async () => {
    const bundle = await loadBundle(DEFAULT, { stream: true });
    const source = clip(1).skeleton;
    await expect(createStreamRetargeter({ bundle, source, target, lookahead: 41 })).rejects.toThrow(/lookahead must be an integer in 0..40/);
    await expect(createStreamRetargeter({ bundle, source, target, fps: 120 })).rejects.toThrow(/model's 30 fps, got 120/);
    const s = await createStreamRetargeter({ bundle, source, target, lookahead: 0 });
    expect(() => s.push({ rotations: new Float32Array(87), root: new Float32Array(3) })).toThrow(/frame 0: rotations must be a Float32Array \[88\]/);
    const rot = new Float32Array(88); rot[0] = NaN;
    expect(() => s.push({ rotations: rot, root: new Float32Array(3) })).toThrow(/not finite/);
    const ok = clip(1);
    await s.push({ rotations: ok.rotations, root: ok.rootPositions });
    await s.flush();
    await expect(s.push({ rotations: ok.rotations, root: ok.rootPositions })).rejects.toThrow(/push after flush; call reset/);
  }, 60_000);

  it('memory stays flat: 20,000 frames pushed, the heap does not grow with the count', async () => {
    setFlagsFromString('--expose_gc');
    const gc = runInNewContext('gc') as () => void;
    const bundle = await loadBundle(DEFAULT, { stream: true });
    const m = clip(2000, 100);
    const s = await createStreamRetargeter({ bundle, source: m.skeleton, target });
    const heap: number[] = [];
    let out = 0;
    for (let k = 0; k < 20_000; k++) {
      const f = k % 2000;
      if (await s.push({ rotations: m.rotations.subarray(f * J * 4, (f + 1) * J * 4), root: m.rootPositions.subarray(f * 3, f * 3 + 3) })) out++;
      if (k % 2000 === 1999) { gc(); heap.push(process.memoryUsage().heapUsed); }
    }
    expect(out).toBe(20_000 - 40);
    // kept per frame, the outputs alone would be 20,000 x 364 bytes = 7 MB, the features 18 MB
    const growth = heap[heap.length - 1] - heap[1];
    console.log(`heap after 4000..20000 frames: ${heap.map((h) => (h / 2 ** 20).toFixed(1)).join(' ')} MiB`);
    expect(growth).toBeLessThan(2 * 2 ** 20);
    expect((await s.flush()).length).toBe(40);
  }, 300_000);
});

describe('createStreamRetargeter, the causal bundle (A5: padRight 0)', () => {
  const target = presetRig('child').skeleton;

  it('lookahead 0 is exact: every frame comes out with its own push and equals batch retarget to 1e-4 cm; both engines', async () => {
    const bundle = await loadBundle(CAUSAL, { stream: true });
    expect([bundle.meta.causal, bundle.meta.padLeft, bundle.meta.padRight]).toEqual([true, 80, 0]);
    const m = clip(300, 400);
    const batch = (await (await createRetargeter(bundle, { executionProviders: ['wasm'] })).retarget(m, target)).motion;
    const s = await createStreamRetargeter({ bundle, source: m.skeleton, target });
    expect([s.engine, s.latencyFrames, s.networkFramesPerPush]).toEqual(['step', 0, 1]);
    const { motion, outAt } = await streamAll(s, m);
    expect(outAt).toEqual([...Array(300).keys()]); // no frame waits for the future: nothing is left for flush
    expect(Math.max(...frameDiffs(motion, batch))).toBeLessThan(1e-4);
    const w = await createStreamRetargeter({ bundle, source: m.skeleton, target, engine: 'window' });
    expect(Math.max(...frameDiffs((await streamAll(w, m)).motion, batch))).toBeLessThan(1e-4);
    // pushed in a second clip after reset: its own origin and start padding
    await s.reset();
    const m2 = clip(60, 900);
    const batch2 = (await (await createRetargeter(bundle, { executionProviders: ['wasm'] })).retarget(m2, target)).motion;
    expect(Math.max(...frameDiffs((await streamAll(s, m2)).motion, batch2))).toBeLessThan(1e-4);
    await s.dispose();
    await w.dispose();
  }, 180_000);

  it('refuses any lookahead above 0 (the model sees no future)', async () => {
    const bundle = await loadBundle(CAUSAL, { stream: true });
    await expect(createStreamRetargeter({ bundle, source: clip(1).skeleton, target, lookahead: 1 })).rejects.toThrow(/lookahead must be an integer in 0..0/);
  }, 60_000);
});

describe('the tiny fixture (no step graph): windowed engine equals batch', () => {
  it('lookahead 40', async () => {
    const bundle = await loadBundle(TINY, { stream: true });
    const m = clip(100, 300);
    const target = presetRig('tall').skeleton;
    const batch = (await (await createRetargeter(bundle, { executionProviders: ['wasm'] })).retarget(m, target)).motion;
    const s = await createStreamRetargeter({ bundle, source: m.skeleton, target });
    expect(s.engine).toBe('window');
    const { motion } = await streamAll(s, m);
    motion.skeleton = target;
    expect(Math.max(...frameDiffs(motion, batch))).toBeLessThan(1e-4);
  }, 60_000);
});

describe('createCopyStream', () => {
  it('equals copyRetarget frame for frame, latency 0', async () => {
    const m = clip(50, 700);
    const target = presetRig('child').skeleton;
    const s = createCopyStream({ source: m.skeleton, target });
    const { motion, outAt } = await streamAll(s, m);
    expect(outAt).toEqual([...Array(50).keys()]);
    const ref = copyRetarget(m, target);
    expect(motion.rootPositions).toEqual(ref.rootPositions);
    expect(motion.rotations).toEqual(ref.rotations);
  });
});
