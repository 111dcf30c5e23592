/**
 * Self-referenced models (model.json `selfReference`; docs/ARCHITECTURE.md, "Self reference"; issue 19 item 1):
 * onto the source's own skeleton, or that skeleton scaled by 0.8 or 1.25, the output is the (scaled) source, for
 * every registry clip, whatever the weights (tests/fixtures/tiny-selfref has random ones), and the cycle
 * A -> B -> A returns the source; onto other proportions the output moves; the stream equals batch; the bundle's
 * flag, its graph's inputs and its step graph's states are checked.
 */
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import {
  BundleError, copyRetarget, createRetargeter, createStreamRetargeter, height, importBvh, loadBundle, motionPositions,
  referenceOffsets, resampleMotion, resampledFrameCount, rmsError, type ModelBundle, type Motion, type Retargeter, type Skeleton,
} from '../src/index.js';
import { REAL_BVH_FILES, dataFile } from './helpers/data.js';
import { rootScale } from '../src/model/features.js';

const TINY_SR = join(import.meta.dirname, 'fixtures', 'tiny-selfref');
const TINY = join(import.meta.dirname, 'fixtures', 'tiny-model');
const J = 22;
/** Frames of each clip (at 30 fps) the tests run on: several receptive fields, and a short clip below one. */
const FRAMES = 240;

function scaled(s: Skeleton, k: number): Skeleton {
  return { ...s, offsets: s.offsets.map((v) => v * k), endSites: s.endSites?.map((e) => (e ? e.map((v) => v * k) : null)) };
}

/** The first `n` frames of a registry clip, canonical, resampled to 30 fps (the model's) so nothing else moves it. */
function clip30(file: string, n = FRAMES): Motion {
  const c = importBvh(readFileSync(dataFile(file), 'utf8')).clip;
  const at30 = c.fps === 30 ? c : resampleMotion(c, 30, resampledFrameCount(c.frameCount, c.fps, 30));
  const F = Math.min(n, at30.frameCount);
  return { skeleton: at30.skeleton, fps: 30, frameCount: F, rotations: at30.rotations.slice(0, F * J * 4), rootPositions: at30.rootPositions.slice(0, F * 3) };
}

/** The first 8 s of a registry clip at its own frame rate (120 fps CMU, 24 fps Rigify, 100 fps Boxing_Toes...). */
function clipNative(file: string, seconds = 8): Motion {
  const c = importBvh(readFileSync(dataFile(file), 'utf8')).clip;
  const F = Math.min(c.frameCount, Math.round(seconds * c.fps));
  return { skeleton: c.skeleton, fps: c.fps, frameCount: F, rotations: c.rotations.slice(0, F * J * 4), rootPositions: c.rootPositions.slice(0, F * 3) };
}

/** The exact answer onto the source scaled by k: the source's rotations, the root scaled about (x0, 0, z0). */
function exactScaled(m: Motion, k: number): Float32Array {
  const r = m.rootPositions, root = new Float32Array(r.length);
  for (let f = 0; f < m.frameCount; f++) {
    root[f * 3] = r[0] + (r[f * 3] - r[0]) * k;
    root[f * 3 + 1] = r[f * 3 + 1] * k;
    root[f * 3 + 2] = r[2] + (r[f * 3 + 2] - r[2]) * k;
  }
  return motionPositions({ ...m, skeleton: scaled(m.skeleton, k), rootPositions: root });
}

let retargeter: Retargeter | null = null;
async function tiny(): Promise<Retargeter> {
  return retargeter ??= await createRetargeter(await loadBundle(TINY_SR), { executionProviders: ['wasm'] });
}

describe('referenceOffsets', () => {
  it('is the source at the target size: the target itself when the target is the source scaled', () => {
    const src = clip30('test.bvh', 2).skeleton;
    for (const k of [0.8, 1.25]) {
      const ref = referenceOffsets(src, scaled(src, k), 'hip');
      const want = scaled(src, k).offsets;
      expect(ref.subarray(0, 3)).toEqual(new Float32Array(3));
      for (let i = 3; i < 3 * J; i++) expect(Math.abs(ref[i] - want[i])).toBeLessThan(1e-5 * Math.max(1, Math.abs(want[i])));
    }
    const other = { ...src, offsets: src.offsets.map((v, i) => (i >= 21 && i < 27 ? v * 1.4 : v)) }; // longer left shin and foot
    for (const rn of ['hip', 'height'] as const) {
      const ref = referenceOffsets(src, other, rn);
      const k = rootScale(other, rn) / rootScale(src, rn);
      expect(k).not.toBeCloseTo(1, 3);
      for (let i = 3; i < 3 * J; i++) expect(ref[i]).toBeCloseTo(src.offsets[i] * k, 4);
      expect(rootScale({ ...src, offsets: ref }, rn)).toBeCloseTo(rootScale(other, rn), 3);
    }
    expect(() => referenceOffsets(src, { ...src, offsets: new Float32Array(9) })).toThrow(/22-joint/);
  });
});

describe('a self-referenced model with random weights (tests/fixtures/tiny-selfref)', () => {
  it('loads with selfReference and its reference input; an old bundle has none', async () => {
    const b = await loadBundle(TINY_SR);
    expect(b.meta.selfReference).toBe(true);
    expect(b.meta.onnx.referenceInput).toBe('s_ref');
    expect((await loadBundle(TINY)).meta.selfReference).toBe(false);
  });

  for (const file of REAL_BVH_FILES) {
    it(`${file}: onto itself and onto itself x 0.8 and x 1.25 it gives the (scaled) source, and the cycle returns it`, async () => {
      const r = await tiny();
      const m = clipNative(file); // at its own rate: the correction, not the motion, is resampled (correction.ts)
      for (const k of [1, 0.8, 1.25]) {
        const target = scaled(m.skeleton, k);
        const out = (await r.retarget(m, target)).motion;
        const err = rmsError(motionPositions(out), exactScaled(m, k), height(target));
        expect(err, `${file} x ${k}`).toBeLessThanOrEqual(1e-3); // issue 19 item 1: 0.1 % of the height, RMS
        expect(err, `${file} x ${k}`).toBeLessThan(1e-5); // in fact float rounding
        const back = (await r.retarget(out, m.skeleton)).motion;
        expect(rmsError(motionPositions(back), motionPositions(m), height(m.skeleton))).toBeLessThanOrEqual(0.01);
      }
    });
  }

  it('at another frame rate the output is the network\'s at the model frames (the correction is resampled, not lost)', async () => {
    const m30 = clip30('test.bvh', 90);
    const m60 = resampleMotion(m30, 60, 179); // 60 fps: frame 2k is model frame k
    const other = { ...m30.skeleton, offsets: m30.skeleton.offsets.map((v, i) => (i >= 45 && i < 54 ? v * 0.8 : v * 1.1)) };
    const a = (await (await tiny()).retarget(m30, other)).motion;
    const b = (await (await tiny()).retarget(m60, other)).motion;
    expect(b.frameCount).toBe(179);
    const pa = motionPositions(a), pb = motionPositions(b);
    let worst = 0;
    for (let k = 0; k < 90; k++) for (let i = 0; i < J * 3; i++) worst = Math.max(worst, Math.abs(pb[(2 * k) * J * 3 + i] - pa[k * J * 3 + i]));
    expect(worst).toBeLessThan(1e-3);
    expect(rmsError(pa, motionPositions(copyRetarget(m30, other)), height(other))).toBeGreaterThan(1e-3); // and it is not the copy
  });

  it('a clip shorter than the receptive field (40 frames) gives the copy onto itself too', async () => {
    const m = clip30('test.bvh', 40);
    const out = (await (await tiny()).retarget(m, scaled(m.skeleton, 1.25))).motion;
    expect(rmsError(motionPositions(out), exactScaled(m, 1.25), height(m.skeleton) * 1.25)).toBeLessThan(1e-5);
  });

  it('onto other proportions the output moves away from the copy (the correction is not cancelled)', async () => {
    const m = clip30('test.bvh', 120);
    const other = { ...m.skeleton, offsets: m.skeleton.offsets.map((v, i) => (i >= 21 && i < 27 ? v * 1.4 : i >= 45 && i < 54 ? v * 0.8 : v)) };
    const out = motionPositions((await (await tiny()).retarget(m, other)).motion);
    const copy = motionPositions(copyRetarget(m, other));
    expect(rmsError(out, copy, height(other))).toBeGreaterThan(1e-3);
  });

  // 1e-3 cm here (6e-6 of the height): this untrained model's corrections are large, and float32 rounding in the
  // step graph's Gemm taps against the full graph's Conv grows with them (the shipped default meets 1e-4 cm:
  // tests/model-stream.test.ts).
  it('the stream equals batch to 1e-3 cm, step and window engines, onto other proportions', async () => {
    const bundle = await loadBundle(TINY_SR, { stream: true });
    expect(bundle.meta.stream?.referenceInput).toBe('s_ref');
    expect(bundle.meta.stream?.states.every((s) => s.shape[0] === 2)).toBe(true);
    const m = clip30('test.bvh', 100);
    const target = { ...m.skeleton, offsets: m.skeleton.offsets.map((v, i) => (i >= 45 && i < 54 ? v * 0.8 : v * 1.1)) };
    const batch = motionPositions((await (await tiny()).retarget(m, target)).motion);
    for (const engine of ['step', 'window'] as const) {
      const s = await createStreamRetargeter({ bundle, source: m.skeleton, target, engine });
      const rot = new Float32Array(m.frameCount * J * 4), root = new Float32Array(m.frameCount * 3);
      const put = (o: { rotations: Float32Array; root: Float32Array; index: number }) => { rot.set(o.rotations, o.index * J * 4); root.set(o.root, o.index * 3); };
      for (let f = 0; f < m.frameCount; f++) {
        const o = await s.push({ rotations: m.rotations.subarray(f * J * 4, (f + 1) * J * 4), root: m.rootPositions.subarray(f * 3, f * 3 + 3) });
        if (o) put(o);
      }
      for (const o of await s.flush()) put(o);
      await s.dispose();
      const p = motionPositions({ skeleton: target, fps: 30, frameCount: m.frameCount, rotations: rot, rootPositions: root });
      let worst = 0;
      for (let i = 0; i < p.length; i++) worst = Math.max(worst, Math.abs(p[i] - batch[i]));
      expect(worst, engine).toBeLessThan(1e-3);
    }
  });
});

describe('selfReference and the graph must agree', () => {
  async function mixed(meta: (m: Record<string, unknown>) => void, onnxFrom: string): Promise<ModelBundle> {
    const json = JSON.parse(readFileSync(join(TINY_SR, 'model.json'), 'utf8')) as Record<string, unknown>;
    const tinyJson = JSON.parse(readFileSync(join(TINY, 'model.json'), 'utf8')) as Record<string, unknown>;
    // the plain fixture's normalisation fits both graphs (223 channels); only the flag and the inputs differ
    meta(json);
    delete (json.onnx as Record<string, unknown>).sha256;
    delete json.stream;
    void tinyJson;
    return loadBundle({ json, onnx: readFileSync(join(onnxFrom, 'model.onnx')) });
  }

  it('a plain graph under selfReference, and a self-referenced graph without it, fail naming the field', async () => {
    const a = await mixed(() => undefined, TINY);
    await expect(createRetargeter(a, { executionProviders: ['wasm'] })).rejects.toThrow(BundleError);
    await expect(createRetargeter(a, { executionProviders: ['wasm'] })).rejects.toThrow(/onnx.referenceInput|s_ref/);
    const b = await mixed((m) => { delete m.selfReference; delete (m.onnx as Record<string, unknown>).referenceInput; }, TINY_SR);
    await expect(createRetargeter(b, { executionProviders: ['wasm'] })).rejects.toThrow(/no "selfReference": true/);
  });

  it('model.json: selfReference must be a boolean, and needs onnx.referenceInput; stream states carry both passes', async () => {
    const json = JSON.parse(readFileSync(join(TINY_SR, 'model.json'), 'utf8')) as Record<string, any>;
    const onnx = readFileSync(join(TINY_SR, 'model.onnx'));
    await expect(loadBundle({ json: { ...json, selfReference: 'yes' }, onnx })).rejects.toThrow(/"selfReference" must be true or false/);
    await expect(loadBundle({ json: { ...json, onnx: { ...json.onnx, referenceInput: undefined } }, onnx })).rejects.toThrow(/"onnx.referenceInput" is missing/);
    const states = json.stream.states.map((s: { shape: number[] }) => ({ ...s, shape: [1, ...s.shape.slice(1)] }));
    await expect(loadBundle({ json: { ...json, stream: { ...json.stream, states } }, onnx })).rejects.toThrow(/stream.states\[0\].shape" must be \[2, a, b\]/);
    await expect(loadBundle({ json: { ...json, selfReference: false }, onnx })).rejects.toThrow(/onnx.referenceInput" is only for a self-referenced model/);
  });
});
