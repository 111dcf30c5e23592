/**
 * The fast paths of the foot clean-up's inputs give the same numbers as the general functions: FK of a few
 * joints (jointPositions) against the full FK, the floor and contacts of `[F, 4, 3]` foot paths (quickselect)
 * against those of the full positions, and sourceFootContacts with and without given positions.
 */
import { describe, expect, it } from 'vitest';
import { jointPositions, motionPositions } from '../src/math/fk.js';
import { contactsAt, floorAt, floorHeight, footContacts } from '../src/metrics/index.js';
import { CANONICAL_JOINTS, FOOT_JOINT_INDEX as FEET } from '../src/contract.js';
import { sourceFootContacts } from '../src/retarget/cleanfeet.js';
import { height } from '../src/skeleton/height.js';
import { importBvh } from '../src/io.js';
import { generateClip } from './helpers/data.js';
import { rng } from './helpers/random.js';

/** The q-quantile by sorting: the reference the quickselect must match exactly. */
function sortedRank(values: ArrayLike<number>, q: number): number {
  const s = Float64Array.from(values).sort();
  return s[Math.min(s.length - 1, Math.max(0, Math.floor(q * (s.length - 1))))];
}

describe('fast foot paths', () => {
  const { clip } = importBvh(generateClip(700).text, { units: 'cm' });
  const full = motionPositions(clip);
  const J = clip.skeleton.parents.length, F = clip.frameCount;

  it('jointPositions equals motionPositions at the chosen joints, bit for bit', () => {
    const which = [...FEET, 0, CANONICAL_JOINTS.indexOf('Head')];
    const few = jointPositions(clip, which);
    expect(few.length).toBe(F * which.length * 3);
    let worst = 0;
    for (let f = 0; f < F; f++) {
      which.forEach((j, k) => {
        for (let i = 0; i < 3; i++) worst = Math.max(worst, Math.abs(few[(f * which.length + k) * 3 + i] - full[(f * J + j) * 3 + i]));
      });
    }
    expect(worst).toBe(0);
  });

  it('jointPositions refuses a joint index outside the skeleton', () => {
    expect(() => jointPositions(clip, [J])).toThrow(/joint index 22/);
  });

  it('floor and contacts of [F, 4, 3] foot paths equal those of the full positions', () => {
    const feet = jointPositions(clip, FEET);
    expect(floorAt(feet, 4, [0, 1, 2, 3])).toBe(floorHeight(full));
    expect(contactsAt(feet, 4, [0, 1, 2, 3], height(clip.skeleton), clip.fps)).toEqual(footContacts(full, height(clip.skeleton), clip.fps));
    const a = sourceFootContacts(clip), b = sourceFootContacts(clip, full);
    expect(a.feet).toEqual(b.feet);
    expect(a.contacts).toEqual(b.contacts);
    expect(a.floor).toBe(b.floor);
  });

  it('the floor percentile by quickselect is the element a sort gives (random, ties, sorted, reversed)', () => {
    const r = rng(7);
    const cases: number[][] = [];
    for (const n of [1, 2, 3, 10, 101, 1000]) {
      cases.push(Array.from({ length: n }, () => r() * 100 - 50));
      cases.push(Array.from({ length: n }, () => Math.round(r() * 4))); // many ties
      cases.push(Array.from({ length: n }, (_, i) => i));
      cases.push(Array.from({ length: n }, (_, i) => n - i));
    }
    for (const ys of cases) {
      // One clip of 4 foot joints whose lowest joint per frame is ys (the others are higher).
      const n = ys.length, p = new Float32Array(n * 4 * 3);
      for (let f = 0; f < n; f++) for (let k = 0; k < 4; k++) p[(f * 4 + k) * 3 + 1] = ys[f] + k;
      expect(floorAt(p, 4, [0, 1, 2, 3])).toBe(sortedRank(Float32Array.from(ys), 0.05));
    }
  });
});
