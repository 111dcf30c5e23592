/**
 * mirrorMotion / mirrorSkeleton (src/skeleton/mirror.ts) on known answers: mirror twice = identity, FK of the
 * mirror = the reflected, swapped FK, the contract's left/right map, and the Python side's numbers
 * (tests/fixtures/shared_vectors.json `mirror`, written by training/mirror.py).
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { CANONICAL_JOINTS, CANONICAL_PARENTS, mirrorMotion, mirrorSkeleton, motionPositions, type Motion, type Skeleton } from '../src/index.js';
import { MIRROR_JOINTS } from '../src/contract.js';

const V = JSON.parse(readFileSync(join(import.meta.dirname, 'fixtures', 'shared_vectors.json'), 'utf8'));
const flat = (a: unknown) => Float32Array.from((a as number[]).flat(3) as number[]);
const J = 22;
const skel = (offsets: number[][]): Skeleton => ({ names: [...CANONICAL_JOINTS], parents: Int32Array.from(CANONICAL_PARENTS), offsets: flat(offsets) });
const clip: Motion = {
  skeleton: skel(V.mirror.offsets), fps: 30, frameCount: V.motion.rotations.length,
  rotations: flat(V.motion.rotations), rootPositions: flat(V.motion.root),
};

function worst(a: ArrayLike<number>, b: ArrayLike<number>): number {
  expect(a.length).toBe(b.length);
  let w = 0;
  for (let i = 0; i < a.length; i++) w = Math.max(w, Math.abs(a[i] - b[i]));
  return w;
}

describe('mirror', () => {
  it('the map swaps Left and Right and keeps the midline (the same map as Python)', () => {
    expect(Array.from(MIRROR_JOINTS)).toEqual(V.mirror.map);
    CANONICAL_JOINTS.forEach((n, j) => {
      const m = CANONICAL_JOINTS[MIRROR_JOINTS[j]];
      expect(m).toBe(n.startsWith('Left') ? 'Right' + n.slice(4) : n.startsWith('Right') ? 'Left' + n.slice(5) : n);
    });
  });

  it('twice is the identity', () => {
    const back = mirrorMotion(mirrorMotion(clip));
    expect(worst(back.rotations, clip.rotations)).toBe(0);
    expect(worst(back.rootPositions, clip.rootPositions)).toBe(0);
    expect(worst(back.skeleton.offsets, clip.skeleton.offsets)).toBe(0);
  });

  it('FK of the mirror is the reflected, swapped FK (1e-4 cm)', () => {
    const p = motionPositions(clip), q = motionPositions(mirrorMotion(clip));
    const want = new Float32Array(p.length);
    for (let f = 0; f < clip.frameCount; f++) {
      for (let j = 0; j < J; j++) {
        const s = (f * J + MIRROR_JOINTS[j]) * 3, d = (f * J + j) * 3;
        want[d] = -p[s]; want[d + 1] = p[s + 1]; want[d + 2] = p[s + 2];
      }
    }
    expect(worst(q, want)).toBeLessThan(1e-4);
  });

  it("agrees with training/mirror.py's numbers", () => {
    const m = mirrorMotion(clip);
    expect(worst(m.rotations, flat(V.mirror.rotations))).toBeLessThan(1e-6);
    expect(worst(m.rootPositions, flat(V.mirror.root))).toBeLessThan(1e-4);
    expect(worst(m.skeleton.offsets, flat(V.mirror.mirroredOffsets))).toBeLessThan(1e-5);
    expect(worst(motionPositions(m), flat(V.mirror.positions))).toBeLessThan(1e-3);
  });

  it('a known quaternion and offset', () => {
    const rot = new Float32Array(J * 4);
    for (let j = 0; j < J; j++) rot[j * 4] = 1;
    const la = CANONICAL_JOINTS.indexOf('LeftArm'), ra = CANONICAL_JOINTS.indexOf('RightArm');
    rot.set([0.5, 0.5, 0.5, 0.5], la * 4);
    const m = mirrorMotion({ ...clip, frameCount: 1, rotations: rot, rootPositions: Float32Array.from([3, 90, 4]) });
    expect(Array.from(m.rotations.slice(ra * 4, ra * 4 + 4))).toEqual([0.5, 0.5, -0.5, -0.5]);
    expect(Array.from(m.rotations.slice(la * 4, la * 4 + 4))).toEqual([1, 0, 0, 0]);
    expect(Array.from(m.rootPositions)).toEqual([-3, 90, 4]);
    const lh = CANONICAL_JOINTS.indexOf('LeftHand'), rh = CANONICAL_JOINTS.indexOf('RightHand');
    const off = new Float32Array(J * 3);
    off.set([25, 1, 2], lh * 3);
    expect(Array.from(mirrorSkeleton({ ...clip.skeleton, offsets: off }).offsets.slice(rh * 3, rh * 3 + 3))).toEqual([-25, 1, 2]);
  });

  it('refuses a skeleton that is not the canonical one, naming the joint', () => {
    const names = [...CANONICAL_JOINTS];
    names[6] = 'lfemur';
    expect(() => mirrorSkeleton({ ...clip.skeleton, names })).toThrow(/joint 6 is 'lfemur'/);
    expect(() => mirrorMotion({ ...clip, frameCount: 9 })).toThrow(/9 frames/);
  });
});
