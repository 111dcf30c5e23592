/**
 * The side-bias metric (src/metrics/bone-direction.ts) on cases with known answers: the copy onto every preset
 * gives 0 for every limb (canonical rest offsets lie along the contract's bone directions), a forearm turned by
 * a known angle gives that angle on its side only.
 */
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import {
  CANONICAL_JOINTS, CANONICAL_PARENTS, SIDE_BIAS_LIMBS, TARGET_PRESETS, boneDirectionAngles, copyRetarget, importBvh, motionPositions,
  presetRig, type Motion,
} from '../src/index.js';
import { dataFile } from './helpers/data.js';

const J = CANONICAL_JOINTS.length;

function clip(n = 90): Motion {
  const c = importBvh(readFileSync(dataFile('test.bvh'), 'utf8')).clip;
  return { ...c, frameCount: n, rotations: c.rotations.slice(0, n * J * 4), rootPositions: c.rootPositions.slice(0, n * 3) };
}

describe('boneDirectionAngles', () => {
  it('the copy gives 0 on every limb onto every preset', () => {
    const m = clip();
    const src = motionPositions(m);
    for (const p of TARGET_PRESETS.map((t) => t.name)) {
      const a = boneDirectionAngles(motionPositions(copyRetarget(m, presetRig(p).skeleton)), src, CANONICAL_PARENTS);
      for (const [k, v] of Object.entries(a)) {
        expect(v.maxDeg, `${p} ${k}`).toBeLessThan(0.05);
      }
    }
  });

  it('the right forearm turned by 10 degrees: the right arm only, mean 10/3 (one bone of three), max 10', () => {
    const m = clip(30);
    const src = motionPositions(m);
    const rot = Float32Array.from(m.rotations);
    const hand = CANONICAL_JOINTS.indexOf('RightForeArm'); // its rotation turns the ForeArm -> Hand bone
    const h = (10 * Math.PI) / 180 / 2, q = [Math.cos(h), 0, 0, Math.sin(h)]; // about the joint's local z: perpendicular to the bone (x)
    for (let f = 0; f < m.frameCount; f++) {
      const o = (f * J + hand) * 4;
      const [w, x, y, z] = [rot[o], rot[o + 1], rot[o + 2], rot[o + 3]];
      rot[o] = w * q[0] - z * q[3];
      rot[o + 1] = x * q[0] + y * q[3];
      rot[o + 2] = y * q[0] - x * q[3];
      rot[o + 3] = z * q[0] + w * q[3];
    }
    const a = boneDirectionAngles(motionPositions({ ...m, rotations: rot }), src, CANONICAL_PARENTS);
    expect(a.rightArm.maxDeg).toBeCloseTo(10, 2);
    expect(a.rightArm.meanDeg).toBeCloseTo(10 / 3, 2);
    expect(a.leftArm.maxDeg).toBeLessThan(1e-3);
    expect(a.leftLeg.maxDeg + a.rightLeg.maxDeg).toBeLessThan(1e-3);
    expect(SIDE_BIAS_LIMBS.arm).toEqual(['Arm', 'ForeArm', 'Hand']);
  });

  it('refuses arrays of different shapes', () => {
    expect(() => boneDirectionAngles(new Float32Array(66), new Float32Array(132), CANONICAL_PARENTS)).toThrow(/\[F, 22, 3\]/);
  });
});
