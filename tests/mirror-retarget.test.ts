/**
 * No side bias (issue 19, item 2): retargeting a mirrored clip onto the mirrored target must give the mirrored
 * output. The copy retarget does so exactly (bit for bit); the shipped default network (public/models/default)
 * to the bound measured here, on a real clip it never saw (Boxing_Toes.bvh, 300 frames) onto two presets. The
 * bound is a measurement of today's shipped model, not a property of the method: a model trained with the
 * mirror augmentation (training/configs/cpu_v2.json) should lower it, and the bound is there to be tightened.
 */
import { describe, expect, it } from 'vitest';
import { join } from 'node:path';
import { readFileSync } from 'node:fs';
import {
  copyRetarget, createRetargeter, height, importBvh, loadBundle, mirrorMotion, mirrorSkeleton, motionPositions, presetRig, type Motion,
} from '../src/index.js';
import { MIRROR_JOINTS } from '../src/contract.js';
import { dataFile } from './helpers/data.js';

const DIR = join(import.meta.dirname, '..', 'public', 'models', 'default');
const J = 22;

/**
 * Largest and RMS distance (cm) between mirror(world positions of a) and the world positions of b, over every
 * frame and joint; `relRmsCm` the RMS of the same with each frame's root subtracted (the pose alone).
 */
function mirrorGap(a: Motion, b: Motion): { maxCm: number; rmsCm: number; relRmsCm: number } {
  const p = motionPositions(a), q = motionPositions(b);
  let max = 0, sum = 0, rel = 0;
  for (let f = 0; f < a.frameCount; f++) {
    const r = f * J * 3;
    for (let j = 0; j < J; j++) {
      const s = (f * J + MIRROR_JOINTS[j]) * 3, d = (f * J + j) * 3;
      const dx = q[d] + p[s], dy = q[d + 1] - p[s + 1], dz = q[d + 2] - p[s + 2];
      const e = Math.hypot(dx, dy, dz);
      max = Math.max(max, e);
      sum += e * e;
      rel += (dx - q[r] - p[r]) ** 2 + (dy - q[r + 1] + p[r + 1]) ** 2 + (dz - q[r + 2] + p[r + 2]) ** 2;
    }
  }
  const n = a.frameCount * J;
  return { maxCm: max, rmsCm: Math.sqrt(sum / n), relRmsCm: Math.sqrt(rel / n) };
}

function clip(frames: number): Motion {
  const src = importBvh(readFileSync(dataFile('Boxing_Toes.bvh'), 'utf8')).clip;
  return { ...src, frameCount: frames, rotations: src.rotations.slice(0, frames * J * 4), rootPositions: src.rootPositions.slice(0, frames * 3) };
}

describe('mirror equivariance of retargeting', () => {
  it('the copy retarget: exactly the mirrored output', () => {
    const c = clip(300);
    for (const name of ['big-torso', 'child']) {
      const target = presetRig(name).skeleton;
      const direct = mirrorMotion(copyRetarget(c, target));
      const viaMirror = copyRetarget(mirrorMotion(c), mirrorSkeleton(target));
      expect(Array.from(viaMirror.rotations)).toEqual(Array.from(direct.rotations));
      expect(Array.from(viaMirror.rootPositions)).toEqual(Array.from(direct.rootPositions));
    }
  });

  it('the shipped default network: the mirrored output to the measured bound (RMS 3.1 % of H, max 9.2 % of H)', async () => {
    const c = clip(300);
    const retargeter = await createRetargeter(await loadBundle(DIR), { executionProviders: ['wasm'] });
    for (const name of ['big-torso', 'child']) {
      const target = presetRig(name).skeleton;
      const H = height(target);
      const out = (await retargeter.retarget(c, target)).motion;
      const outOfMirror = (await retargeter.retarget(mirrorMotion(c), mirrorSkeleton(target))).motion;
      const g = mirrorGap(out, outOfMirror);
      console.log(`mirror gap, default network onto ${name} (H ${H.toFixed(1)} cm): RMS ${g.rmsCm.toFixed(3)} cm = ${(100 * g.rmsCm / H).toFixed(3)} % of H (root-relative ${(100 * g.relRmsCm / H).toFixed(3)} %), max ${g.maxCm.toFixed(3)} cm = ${(100 * g.maxCm / H).toFixed(3)} % of H`);
      expect(g.rmsCm / H).toBeLessThan(0.031); // measured 2.78 % (big-torso), 2.36 % (child)
      expect(g.maxCm / H).toBeLessThan(0.092); // measured 8.26 %, 7.25 %
    }
    await retargeter.dispose();
  }, 120_000);
});
