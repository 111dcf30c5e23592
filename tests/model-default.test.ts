/**
 * The shipped default model (public/models/default): its ONNX graph under onnxruntime-web (WASM, Node) equals
 * the stored output on a fixed input (parity.json: onnxruntime on the self-referenced graph, which
 * `python -m training self-reference` built from the torch-checked plain graph), and it retargets a real clip end
 * to end.
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import {
  copyRetarget, createRetargeter, createSession, forwardKinematics, height, importBvh, loadBundle, mseHLong, presetRig,
} from '../src/index.js';
import { dataFile } from './helpers/data.js';

const DIR = join(import.meta.dirname, '..', 'public', 'models', 'default');
const parity = JSON.parse(readFileSync(join(DIR, 'parity.json'), 'utf8'));

function parityInput(): Float32Array {
  const [N, L, C] = parity.inputShape;
  const { A, B, C: Cn, D, E } = parity.input;
  const x = new Float32Array(N * L * C);
  for (let n = 0; n < N; n++) for (let t = 0; t < L; t++) for (let c = 0; c < C; c++) {
    x[(n * L + t) * C + c] = Math.sin(A * t + B * c + Cn * n) + D * Math.cos(E * t * ((c % 7) + 1));
  }
  return x;
}

/** The self-referenced graph's parity reference input (training/selfref_graph.py `parity_reference`), cm. */
function parityReference(): Float32Array {
  const [N, C] = parity.referenceShape;
  const s = new Float32Array(N * C);
  for (let n = 0; n < N; n++) for (let c = 0; c < C; c++) s[n * C + c] = 12 * Math.sin(0.7 * c + 0.3 * n + 0.1);
  return s;
}

describe('the shipped default model', () => {
  it('equals the stored reference output on a fixed input (onnxruntime-web WASM)', async () => {
    const bundle = await loadBundle(DIR);
    expect(bundle.meta.name).toBe('default');
    expect(bundle.meta.selfReference).toBe(true); // issue 19: exact onto the source's own proportions
    const session = await createSession(bundle.onnx, { executionProviders: ['wasm'] });
    const ref = bundle.meta.onnx.referenceInput!;
    const y = await session.run(parityInput(), parity.inputShape, { [ref]: { data: parityReference(), dims: parity.referenceShape } });
    expect(y.dims).toEqual(parity.outputShape);
    const scale = Math.max(1, ...parity.output.map(Math.abs));
    let worst = 0;
    for (let i = 0; i < y.data.length; i++) worst = Math.max(worst, Math.abs(y.data[i] - parity.output[i]));
    expect(worst / scale).toBeLessThan(1e-5);
    await session.release();
  });

  it('retargets a real unseen clip onto a preset: finite, unit rotations, the source frame count', async () => {
    const src = importBvh(readFileSync(dataFile('Boxing_Toes.bvh'), 'utf8')).clip;
    const clip = { ...src, frameCount: 400, rotations: src.rotations.slice(0, 400 * 22 * 4), rootPositions: src.rootPositions.slice(0, 400 * 3) };
    const target = presetRig('child').skeleton;
    const retargeter = await createRetargeter(await loadBundle(DIR), { executionProviders: ['wasm'] });
    const { motion, backend } = await retargeter.retarget(clip, target);
    expect(backend).toBe('wasm');
    expect(motion.frameCount).toBe(400);
    for (let i = 0; i < motion.rotations.length; i += 4) {
      expect(Math.hypot(motion.rotations[i], motion.rotations[i + 1], motion.rotations[i + 2], motion.rotations[i + 3])).toBeCloseTo(1, 4);
    }
    const p = forwardKinematics(target.parents, target.offsets, motion.rotations, motion.rootPositions).positions;
    expect(p.every(Number.isFinite)).toBe(true);
    // The network stays near the classical reference on a clip it never saw (MSE_h in cm^2 / H, long protocol).
    const copy = copyRetarget(clip, target);
    const pc = forwardKinematics(target.parents, target.offsets, copy.rotations, copy.rootPositions).positions;
    expect(mseHLong(p, pc, 22, height(target))).toBeLessThan(5);
    await retargeter.dispose();
  });
});
