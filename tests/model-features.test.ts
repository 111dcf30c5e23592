/** Feature building, normalisation and output decoding on hand-worked cases; height and hip height. */
import { describe, expect, it } from 'vitest';
import canonical from '../contract/canonical.json' with { type: 'json' };
import { restPositions } from '../src/math/fk.js';
import { qfromAxisAngle, type Quat } from '../src/math/quat.js';
import { buildInputFeatures, decodeOutput, normaliseFeatures, rootScale } from '../src/model/features.js';
import { height, hipHeight } from '../src/skeleton/height.js';
import type { Motion, Skeleton } from '../src/types.js';

const LENGTHS: Record<string, number> = {
  Spine: 10, Spine1: 10, Spine2: 10, Neck: 15, Head: 10,
  LeftUpLeg: 9, LeftLeg: 42, LeftFoot: 40, LeftToeBase: 14,
  RightUpLeg: 9, RightLeg: 42, RightFoot: 40, RightToeBase: 14,
  LeftShoulder: 8, LeftArm: 12, LeftForeArm: 27, LeftHand: 25,
  RightShoulder: 8, RightArm: 12, RightForeArm: 27, RightHand: 25,
};

function skeleton(scale = 1): Skeleton {
  const offsets = new Float32Array(22 * 3);
  canonical.joints.forEach((name, j) => {
    const d = canonical.boneDirections[j];
    if (d) for (let k = 0; k < 3; k++) offsets[j * 3 + k] = d[k] * LENGTHS[name] * scale;
  });
  return { names: [...canonical.joints], parents: Int32Array.from(canonical.parents), offsets };
}

function motion(skel: Skeleton, T: number, root: (t: number) => [number, number, number], rot?: (t: number, j: number) => Quat): Motion {
  const rotations = new Float32Array(T * 22 * 4);
  const rootPositions = new Float32Array(T * 3);
  for (let t = 0; t < T; t++) {
    rootPositions.set(root(t), t * 3);
    for (let j = 0; j < 22; j++) rotations.set(rot ? rot(t, j) : [1, 0, 0, 0], (t * 22 + j) * 4);
  }
  return { skeleton: skel, fps: 30, frameCount: T, rotations, rootPositions };
}

const P = 0, Q = 66, R = 154, S = 157, CH = 223;

describe('height', () => {
  it('sums the height joints and measures the hip height', () => {
    const s = skeleton();
    expect(height(s)).toBeCloseTo(10 + 10 + 10 + 15 + 10 + 42 + 40 + 14, 4);
    // Hips at 0; toes at -(42 + 40 + 0.4472136 * 14).
    expect(hipHeight(s)).toBeCloseTo(82 + 0.4472136 * 14, 4);
    expect(height(skeleton(2))).toBeCloseTo(2 * 151, 4);
  });

  it('names a missing joint', () => {
    const s = skeleton();
    expect(() => height({ ...s, names: s.names.map((n) => (n === 'Neck' ? 'neck' : n)) })).toThrow(/"Neck"/);
  });
});

describe('buildInputFeatures', () => {
  it('root at rest height, identity rotations: p = rest positions, q = identity, r = y/H, s = target', () => {
    const src = skeleton();
    const tgt = skeleton(1.3);
    tgt.offsets.set([5, 6, 7], 0); // a non-zero root row must come out as zero
    const H = height(src);
    const m = motion(src, 3, () => [0, 90, 0]);
    const { features, origin } = buildInputFeatures(m, tgt.offsets);
    expect(features.length).toBe(3 * CH);
    expect(origin).toEqual([0, 0]);
    const rest = restPositions(src.parents, src.offsets);
    for (let t = 0; t < 3; t++) {
      const f = features.subarray(t * CH, (t + 1) * CH);
      for (let i = 0; i < 66; i++) expect(f[P + i]).toBeCloseTo(rest[i], 5);
      for (let j = 0; j < 22; j++) expect(Array.from(f.subarray(Q + 4 * j, Q + 4 * j + 4))).toEqual([1, 0, 0, 0]);
      expect(f[R]).toBe(0);
      expect(f[R + 1]).toBeCloseTo(90 / H, 6);
      expect(f[R + 2]).toBe(0);
      expect(Array.from(f.subarray(S, S + 3))).toEqual([0, 0, 0]);
      for (let i = 3; i < 66; i++) expect(f[S + i]).toBe(tgt.offsets[i]);
    }
  });

  it('p is in the root frame, q has w >= 0, r is relative to the first frame', () => {
    const src = skeleton();
    const H = height(src);
    const yaw = qfromAxisAngle([0, 1, 0], Math.PI / 2);
    const negYaw: Quat = [-yaw[0], -yaw[1], -yaw[2], -yaw[3]]; // same rotation, w < 0
    const knee = qfromAxisAngle([1, 0, 0], Math.PI / 2); // LeftUpLeg rotated 90 deg about X
    const m = motion(src, 2, (t) => [10 + 5 * t, 80, -20 + 3 * t], (_t, j) => (j === 0 ? negYaw : j === 6 ? knee : [1, 0, 0, 0]));
    const { features, origin } = buildInputFeatures(m, src.offsets);
    expect(origin).toEqual([10, -20]);
    const rest = restPositions(src.parents, src.offsets);
    for (let t = 0; t < 2; t++) {
      const f = features.subarray(t * CH, (t + 1) * CH);
      // Root yaw does not change p; LeftLeg (7) = LeftUpLeg + Rx(90) * (0, -42, 0) = + (0, 0, -42).
      for (let k = 0; k < 3; k++) expect(f[P + k]).toBeCloseTo(0, 5);
      expect(f[P + 7 * 3]).toBeCloseTo(rest[6 * 3], 4);
      expect(f[P + 7 * 3 + 1]).toBeCloseTo(rest[6 * 3 + 1], 4);
      expect(f[P + 7 * 3 + 2]).toBeCloseTo(rest[6 * 3 + 2] - 42, 4);
      for (let k = 0; k < 3; k++) expect(f[P + 15 * 3 + k]).toBeCloseTo(rest[15 * 3 + k], 4); // LeftArm untouched
      for (let k = 0; k < 4; k++) expect(f[Q + k]).toBeCloseTo(yaw[k], 6);
      expect(f[Q]).toBeGreaterThan(0);
      expect(f[R]).toBeCloseTo((5 * t) / H, 6);
      expect(f[R + 1]).toBeCloseTo(80 / H, 6);
      expect(f[R + 2]).toBeCloseTo((3 * t) / H, 6);
    }
  });

  it('checks shapes', () => {
    const s = skeleton();
    expect(() => buildInputFeatures(motion(s, 2, () => [0, 0, 0]), new Float32Array(65))).toThrow(/targetOffsets/);
    const bad = motion(s, 2, () => [0, 0, 0]);
    bad.frameCount = 3;
    expect(() => buildInputFeatures(bad, s.offsets)).toThrow(/rotations must be \[3, 22, 4\]/);
  });

  it('handles clips longer than one FK chunk', () => {
    const s = skeleton();
    const T = 5000;
    const m = motion(s, T, (t) => [t, 90, 0], (t, j) => (j === 6 ? qfromAxisAngle([1, 0, 0], t * 1e-3) : [1, 0, 0, 0]));
    const { features } = buildInputFeatures(m, s.offsets);
    const short = buildInputFeatures({ ...m, frameCount: 1, rotations: m.rotations.subarray((T - 1) * 88, T * 88), rootPositions: new Float32Array([0, 90, 0]) }, s.offsets);
    // Frame T-1 of the long clip equals the same pose on its own (apart from r, which depends on the origin).
    for (let i = 0; i < R; i++) expect(features[(T - 1) * CH + i]).toBeCloseTo(short.features[i], 5);
  });
});

describe('normaliseFeatures and decodeOutput', () => {
  it('normalises per channel in place', () => {
    const x = new Float32Array([1, 2, 3, 4, 5, 6]);
    const r = normaliseFeatures(x, [1, 2, 3], [1, 2, 0.5]);
    expect(r).toBe(x);
    expect(Array.from(x)).toEqual([0, 0, 0, 3, 1.5, 6]);
    expect(() => normaliseFeatures(new Float32Array(4), [0, 0, 0], [1, 1, 1])).toThrow(/multiple of 3/);
  });

  it('normalises the quaternions and places the root in target heights', () => {
    const tgt = skeleton(1.2);
    const H = height(tgt);
    const T = 2;
    const y = new Float32Array(T * 91);
    for (let t = 0; t < T; t++) {
      for (let j = 0; j < 22; j++) y.set(j === 3 ? [0, 0, 0, 0] : [2, 0, 0, 2 * t], t * 91 + 4 * j);
      y.set([0.1, 0.5, -0.2 * t], t * 91 + 88);
    }
    const m = decodeOutput(y, tgt, [7, -3], 30);
    expect(m.frameCount).toBe(2);
    expect(m.fps).toBe(30);
    expect(m.skeleton).toBe(tgt);
    expect(Array.from(m.rotations.subarray(0, 4))).toEqual([1, 0, 0, 0]);
    expect(Array.from(m.rotations.subarray(12, 16))).toEqual([1, 0, 0, 0]); // zero quaternion -> identity
    expect(m.rotations[88]).toBeCloseTo(Math.SQRT1_2, 6);
    expect(m.rotations[91]).toBeCloseTo(Math.SQRT1_2, 6);
    expect(m.rootPositions[0]).toBeCloseTo(0.1 * H + 7, 4);
    expect(m.rootPositions[1]).toBeCloseTo(0.5 * H, 4);
    expect(m.rootPositions[2]).toBeCloseTo(-3, 5);
    expect(m.rootPositions[5]).toBeCloseTo(-0.2 * H - 3, 4);
  });
});

describe('rootNormalisation "hip" (issue 11)', () => {
  it('measures r in the source hip height and decodes it in the target hip height', () => {
    const src = skeleton();
    const tgt = skeleton(1.3);
    const m = motion(src, 2, (t) => [10 * t, 90, 0]);
    const { features, origin } = buildInputFeatures(m, tgt.offsets, 'hip');
    const L = hipHeight(src);
    expect(features[CH + R]).toBeCloseTo(10 / L, 6);
    expect(features[R + 1]).toBeCloseTo(90 / L, 6);
    // passing r through unchanged puts the root at the hip-height ratio: where the copy puts it
    const y = new Float32Array(2 * 91);
    for (let t = 0; t < 2; t++) {
      y.set([1, 0, 0, 0], t * 91);
      y.set(features.subarray(t * CH + R, t * CH + R + 3), t * 91 + 88);
    }
    const out = decodeOutput(y, tgt, origin, 30, 'hip');
    const k = hipHeight(tgt) / hipHeight(src);
    expect(out.rootPositions[3]).toBeCloseTo(10 * k, 4);
    expect(out.rootPositions[4]).toBeCloseTo(90 * k, 4);
    expect(rootScale(tgt, 'hip')).toBeCloseTo(hipHeight(tgt), 6);
    expect(rootScale(tgt)).toBeCloseTo(height(tgt), 6);
  });
});
