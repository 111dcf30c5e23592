/**
 * createRetargeter end to end with the tiny fixture: backend report, the pipeline against a hand-assembled
 * one, frame-rate round trip to the source fps and length, progress, abort, input checks.
 */
import { fileURLToPath } from 'node:url';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import canonical from '../contract/canonical.json' with { type: 'json' };
import { qfromAxisAngle } from '../src/math/quat.js';
import { loadBundle, type ModelBundle } from '../src/model/bundle.js';
import { buildInputFeatures, decodeOutput, normaliseFeatures } from '../src/model/features.js';
import { runWindowed } from '../src/model/infer.js';
import { createRetargeter, SAME_RATE_TOLERANCE, type Retargeter } from '../src/model/retargeter.js';
import { createSession } from '../src/model/session.js';
import type { Motion, Skeleton } from '../src/types.js';

const FIXTURE = fileURLToPath(new URL('./fixtures/tiny-model', import.meta.url));

function skeleton(scale: number): Skeleton {
  const len = [0, 10, 10, 10, 15, 10, 9, 42, 40, 14, 9, 42, 40, 14, 8, 12, 27, 25, 8, 12, 27, 25];
  const offsets = new Float32Array(22 * 3);
  canonical.boneDirections.forEach((d, j) => {
    if (d) for (let k = 0; k < 3; k++) offsets[j * 3 + k] = d[k] * len[j] * scale;
  });
  return { names: [...canonical.joints], parents: Int32Array.from(canonical.parents), offsets };
}

function walk(skel: Skeleton, F: number, fps: number): Motion {
  const rotations = new Float32Array(F * 22 * 4);
  const rootPositions = new Float32Array(F * 3);
  for (let f = 0; f < F; f++) {
    const t = f / fps;
    for (let j = 0; j < 22; j++) {
      const a = j === 0 ? 0.3 * t : 0.4 * Math.sin(2 * Math.PI * t + j);
      rotations.set(qfromAxisAngle(j === 0 ? [0, 1, 0] : [1, 0, 0], a), (f * 22 + j) * 4);
    }
    rootPositions.set([100 + 120 * t, 90 + 2 * Math.sin(4 * Math.PI * t), -50 + 10 * t], f * 3);
  }
  return { skeleton: skel, fps, frameCount: F, rotations, rootPositions };
}

let bundle: ModelBundle;
let rt: Retargeter;
beforeAll(async () => {
  bundle = await loadBundle(FIXTURE);
  rt = await createRetargeter(bundle, { numThreads: 1 });
});
afterAll(async () => {
  await rt?.dispose();
});

describe('createRetargeter', () => {
  it("reports the backend ('wasm' under Node, after trying WebGPU)", () => {
    expect(rt.backend).toBe('wasm');
    expect(rt.fallbacks.map((f) => f.provider)).toEqual(['webgpu']);
    expect(rt.meta.name).toBe('tiny-fixture');
  });

  it('equals the hand-assembled pipeline at the model fps', async () => {
    const src = walk(skeleton(1), 150, 30);
    const tgt = skeleton(1.25);
    const { motion, backend, ms } = await rt.retarget(src, tgt, { windowSize: 64 });
    expect(backend).toBe('wasm');
    expect(ms).toBeGreaterThan(0);
    expect(motion.fps).toBe(30);
    expect(motion.frameCount).toBe(150);
    expect(motion.skeleton).toBe(tgt);

    const { features, origin } = buildInputFeatures(src, tgt.offsets);
    normaliseFeatures(features, bundle.mean, bundle.std);
    const s = await createSession(bundle.onnx, { executionProviders: ['wasm'] });
    const y = await runWindowed(s, features, 150, { pad: 40, windowSize: 1000 });
    await s.release();
    const ref = decodeOutput(y, tgt, origin, 30);
    let dr = 0, dp = 0;
    for (let i = 0; i < ref.rotations.length; i++) dr = Math.max(dr, Math.abs(ref.rotations[i] - motion.rotations[i]));
    for (let i = 0; i < ref.rootPositions.length; i++) dp = Math.max(dp, Math.abs(ref.rootPositions[i] - motion.rootPositions[i]));
    expect(dr).toBeLessThan(1e-5);
    expect(dp).toBeLessThan(1e-3);
    for (let i = 0; i < motion.rotations.length; i += 4) {
      const r = motion.rotations;
      expect(Math.hypot(r[i], r[i + 1], r[i + 2], r[i + 3])).toBeCloseTo(1, 5);
    }
  });

  it("runs a clip within SAME_RATE_TOLERANCE of the model's rate frame for frame (Frame Time 0.033333)", async () => {
    const fps = 1 / 0.033333; // 30.0003: how a 30 fps BVH states its rate
    const src = { ...walk(skeleton(1), 150, 30), fps };
    const tgt = skeleton(1.25);
    const { motion } = await rt.retarget(src, tgt);
    expect(motion.fps).toBe(fps);
    expect(motion.frameCount).toBe(150);
    // Exactly the network's result for the frames as they are (no resampling to 30 fps and back).
    const exact = await rt.retarget({ ...src, fps: 30 }, tgt);
    expect(Buffer.from(motion.rotations.buffer).equals(Buffer.from(exact.motion.rotations.buffer))).toBe(true);
    expect(Buffer.from(motion.rootPositions.buffer).equals(Buffer.from(exact.motion.rootPositions.buffer))).toBe(true);
    // Beyond the tolerance the clip is resampled to 30 fps and back, which changes the values.
    const other = await rt.retarget({ ...src, fps: 30 * (1 + 3 * SAME_RATE_TOLERANCE) }, tgt);
    expect(other.motion.frameCount).toBe(150);
    expect(Buffer.from(other.motion.rotations.buffer).equals(Buffer.from(exact.motion.rotations.buffer))).toBe(false);
  });

  it.each([[120, 37], [24, 50], [60, 1]])('returns the source fps and frame count (%i fps, %i frames)', async (fps, F) => {
    const calls: [number, number][] = [];
    const { motion } = await rt.retarget(walk(skeleton(1), F, fps), skeleton(0.8), { windowSize: 16, onProgress: (d, t) => calls.push([d, t]) });
    expect(motion.fps).toBe(fps);
    expect(motion.frameCount).toBe(F);
    expect(motion.rotations.length).toBe(F * 88);
    expect(motion.rootPositions.length).toBe(F * 3);
    expect(Array.from(motion.rootPositions).every(Number.isFinite)).toBe(true);
    // Progress counts model-fps frames: increasing, ending at the total.
    const total = calls[0][1];
    expect(total).toBe(Math.ceil(((F - 1) * 30) / fps - 1e-6) + 1);
    expect(calls.map((c) => c[0])).toEqual([...calls.map((c) => c[0])].sort((a, b) => a - b));
    expect(calls[calls.length - 1]).toEqual([total, total]);
  });

  it('aborts with an AbortError', async () => {
    const ac = new AbortController();
    const p = rt.retarget(walk(skeleton(1), 300, 30), skeleton(1), {
      windowSize: 32, signal: ac.signal, onProgress: () => ac.abort(),
    });
    await expect(p).rejects.toMatchObject({ name: 'AbortError' });
    const ac2 = new AbortController();
    ac2.abort();
    await expect(rt.retarget(walk(skeleton(1), 10, 30), skeleton(1), { signal: ac2.signal })).rejects.toMatchObject({ name: 'AbortError' });
  });

  it('rejects non-canonical clips and targets', async () => {
    const src = walk(skeleton(1), 10, 30);
    const bad = { ...skeleton(1), names: canonical.joints.map((n) => n.toLowerCase()) };
    await expect(rt.retarget(src, bad)).rejects.toThrow(/target must be on the canonical 22-joint skeleton/);
    await expect(rt.retarget({ ...src, skeleton: bad }, skeleton(1))).rejects.toThrow(/source must be/);
  });

  it('runs concurrent calls on one session', async () => {
    const src = walk(skeleton(1), 90, 30);
    const [a, b] = await Promise.all([rt.retarget(src, skeleton(1)), rt.retarget(src, skeleton(1))]);
    expect(Array.from(a.motion.rotations)).toEqual(Array.from(b.motion.rotations));
  });

  it('cannot be used after dispose', async () => {
    const r2 = await createRetargeter(bundle, { executionProviders: ['wasm'] });
    expect(r2.fallbacks).toEqual([]);
    await r2.dispose();
    await expect(r2.retarget(walk(skeleton(1), 10, 30), skeleton(1))).rejects.toThrow(/disposed/);
  });
});
