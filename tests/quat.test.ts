import { describe, expect, it } from 'vitest';
import {
  qfromAxisAngle, qfromEulerDeg, qfromUnitVectors, qinv, qmul, qnormalize, qrot, qslerpAt, qtoEulerDeg, qtoEulerDegAt, qtoMatrix, eulerAxes,
  type Quat, type Vec3,
} from '../src/math/quat.js';
import { rng } from './helpers/random.js';

const ORDERS = ['XYZ', 'XZY', 'YXZ', 'YZX', 'ZXY', 'ZYX'];

/** Rotation distance: 0 for the same rotation, sign-independent (q and -q are the same rotation). */
function rotDist(a: ArrayLike<number>, b: ArrayLike<number>): number {
  const m = Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]);
  const p = Math.hypot(a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]);
  return Math.min(m, p);
}


/** Rotation matrix of one axis, for building expected matrices independently of the quaternion code. */
function axisMatrix(axis: string, deg: number): number[] {
  const c = Math.cos((deg * Math.PI) / 180), s = Math.sin((deg * Math.PI) / 180);
  if (axis === 'X') return [1, 0, 0, 0, c, -s, 0, s, c];
  if (axis === 'Y') return [c, 0, s, 0, 1, 0, -s, 0, c];
  return [c, -s, 0, s, c, 0, 0, 0, 1];
}
function matmul(a: number[], b: number[]): number[] {
  const r = new Array(9).fill(0);
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) for (let k = 0; k < 3; k++) r[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
  return r;
}

describe('quaternion basics', () => {
  it('qrot of 90 degrees about each axis', () => {
    const h = Math.PI / 2;
    const rx = qrot(qfromAxisAngle([1, 0, 0], h), [0, 1, 0]);
    const ry = qrot(qfromAxisAngle([0, 1, 0], h), [0, 0, 1]);
    const rz = qrot(qfromAxisAngle([0, 0, 1], h), [1, 0, 0]);
    [[rx, [0, 0, 1]], [ry, [1, 0, 0]], [rz, [0, 1, 0]]].forEach(([got, want]) => {
      for (let k = 0; k < 3; k++) expect(got[k]).toBeCloseTo(want[k], 12);
    });
  });

  it('qmul composes like matrices (Hamilton, R(a*b) = R(a) R(b)) and qinv undoes', () => {
    const r = rng(1);
    for (let n = 0; n < 50; n++) {
      const a = qnormalize([r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5]);
      const b = qnormalize([r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5]);
      const m = qtoMatrix(qmul(a, b)), want = matmul(qtoMatrix(a), qtoMatrix(b));
      for (let k = 0; k < 9; k++) expect(m[k]).toBeCloseTo(want[k], 12);
      expect(rotDist(qmul(a, qinv(a)), [1, 0, 0, 0])).toBeLessThan(1e-7);
    }
  });

  it('qfromEulerDeg(order) equals the product of axis matrices in channel order', () => {
    const r = rng(2);
    for (const order of ORDERS) {
      for (let n = 0; n < 20; n++) {
        const ang = [360 * r() - 180, 180 * r() - 90, 360 * r() - 180];
        const want = matmul(matmul(axisMatrix(order[0], ang[0]), axisMatrix(order[1], ang[1])), axisMatrix(order[2], ang[2]));
        const got = qtoMatrix(qfromEulerDeg(order, ang));
        for (let k = 0; k < 9; k++) expect(got[k]).toBeCloseTo(want[k], 12);
      }
    }
    // Subsets of channels (BVH files may have only some rotation channels).
    const m2 = qtoMatrix(qfromEulerDeg('ZX', [30, -40]));
    const w2 = matmul(axisMatrix('Z', 30), axisMatrix('X', -40));
    for (let k = 0; k < 9; k++) expect(m2[k]).toBeCloseTo(w2[k], 12);
  });
});

describe('Euler round trip, all six orders', () => {
  it('random angles', () => {
    const r = rng(3);
    for (const order of ORDERS) {
      for (let n = 0; n < 500; n++) {
        const ang = [360 * r() - 180, 178 * r() - 89, 360 * r() - 180];
        const q = qfromEulerDeg(order, ang);
        const e = qtoEulerDeg(order, q);
        expect(rotDist(qfromEulerDeg(order, e), q)).toBeLessThan(1e-9);
        // Away from gimbal lock the principal angles come back themselves.
        for (let k = 0; k < 3; k++) expect(e[k]).toBeCloseTo(ang[k], 7);
      }
    }
  });

  it('near and at gimbal lock the rotation is reproduced (regression: 1.7e-4 error at 89.99 degrees)', () => {
    for (const order of ORDERS) {
      for (const b of [89.9, 89.99, 89.999, 89.99999, 90, -90, -89.9999, 90 - 1e-9]) {
        for (const a of [-170, 10, 120]) {
          for (const c of [-150, 0, 40]) {
            const q = qfromEulerDeg(order, [a, b, c]);
            const e = qtoEulerDeg(order, q);
            expect(rotDist(qfromEulerDeg(order, e), q)).toBeLessThan(1e-7);
            expect(Math.abs(e[1])).toBeLessThanOrEqual(90 + 1e-9);
          }
        }
      }
    }
  });

  it('identity and half turns', () => {
    for (const order of ORDERS) {
      expect(qtoEulerDeg(order, [1, 0, 0, 0])).toEqual([0, 0, 0].map((x) => expect.closeTo(x, 12)));
      for (const axis of [[1, 0, 0], [0, 1, 0], [0, 0, 1]] as Vec3[]) {
        const q = qfromAxisAngle(axis, Math.PI);
        expect(rotDist(qfromEulerDeg(order, qtoEulerDeg(order, q)), q)).toBeLessThan(1e-9);
      }
    }
  });

  it('qtoEulerDegAt (the allocation-free form) equals qtoEulerDeg, for non-unit inputs and at an offset', () => {
    const r = rng(11);
    const out = new Float64Array(5);
    for (const order of ORDERS) {
      const [i, j, k] = eulerAxes(order);
      for (let n = 0; n < 200; n++) {
        const q: Quat = qnormalize([r() - 0.5, r() - 0.5, r() - 0.5, r() - 0.5]);
        const s = 0.1 + 3 * r();
        qtoEulerDegAt(out, 2, [9, s * q[0], s * q[1], s * q[2], s * q[3]], 1, i, j, k);
        const e = qtoEulerDeg(order, q);
        for (let c = 0; c < 3; c++) expect(out[2 + c]).toBeCloseTo(e[c], 9);
      }
    }
  });

  it('rejects orders that are not three distinct axes', () => {
    expect(() => qtoEulerDeg('XX', [1, 0, 0, 0])).toThrow(/three distinct axes/);
    expect(() => qtoEulerDeg('XYX', [1, 0, 0, 0])).toThrow(/three distinct axes/);
  });
});

describe('slerp', () => {
  it('qslerpAt equals its Math.hypot formula bit for bit (it normalises with hypot4)', () => {
    const ref = (a: number[], b: number[], t: number): number[] => {
      let [bw, bx, by, bz] = b;
      const [aw, ax, ay, az] = a;
      let d = aw * bw + ax * bx + ay * by + az * bz;
      if (d < 0) { d = -d; bw = -bw; bx = -bx; by = -by; bz = -bz; }
      let s0: number, s1: number;
      if (d > 0.9995) { s0 = 1 - t; s1 = t; } else {
        const th = Math.acos(Math.min(1, d)), sn = Math.sin(th);
        s0 = Math.sin((1 - t) * th) / sn; s1 = Math.sin(t * th) / sn;
      }
      const w = s0 * aw + s1 * bw, x = s0 * ax + s1 * bx, y = s0 * ay + s1 * by, z = s0 * az + s1 * bz;
      const n = Math.hypot(w, x, y, z) || 1;
      return [w / n, x / n, y / n, z / n];
    };
    let seed = 7;
    const r = () => ((seed = (seed * 16807) % 2147483647) / 2147483647) * 2 - 1;
    const out = new Float64Array(4);
    for (let i = 0; i < 20000; i++) {
      const a = [r(), r(), r(), r()], b = i % 3 ? [a[0] + 1e-3 * r(), a[1], a[2], a[3]] : [r(), r(), r(), r()], t = (r() + 1) / 2;
      if (i % 997 === 0) a.fill(0);
      qslerpAt(out, 0, a, 0, b, 0, t);
      const e = ref(a, b, t);
      for (let c = 0; c < 4; c++) if (!Object.is(out[c], e[c])) throw new Error(`case ${i}: ${[...out]} vs ${e}`);
    }
  });
  const a = qfromAxisAngle([0, 1, 0], 0.3);
  const b = qfromAxisAngle([0, 1, 0], 1.9);
  const out = new Float64Array(4);
  it('hits the endpoints', () => {
    qslerpAt(out, 0, a, 0, b, 0, 0);
    expect(rotDist([out[0], out[1], out[2], out[3]], a)).toBeLessThan(1e-12);
    qslerpAt(out, 0, a, 0, b, 0, 1);
    expect(rotDist([out[0], out[1], out[2], out[3]], b)).toBeLessThan(1e-7);
  });
  it('is uniform in angle and takes the short way round', () => {
    qslerpAt(out, 0, a, 0, b, 0, 0.25);
    expect(rotDist([out[0], out[1], out[2], out[3]], qfromAxisAngle([0, 1, 0], 0.3 + 0.25 * 1.6))).toBeLessThan(1e-12);
    const nb: Quat = [-b[0], -b[1], -b[2], -b[3]]; // same rotation as b
    qslerpAt(out, 0, a, 0, nb, 0, 0.5);
    expect(rotDist([out[0], out[1], out[2], out[3]], qfromAxisAngle([0, 1, 0], 1.1))).toBeLessThan(1e-12);
  });
  it('nearly equal inputs stay normalised', () => {
    const c = qfromAxisAngle([1, 0, 0], 1e-5);
    qslerpAt(out, 0, [1, 0, 0, 0], 0, c, 0, 0.5);
    expect(Math.hypot(out[0], out[1], out[2], out[3])).toBeCloseTo(1, 14);
  });
});

describe('qfromUnitVectors', () => {
  it('maps a onto b with the minimal rotation', () => {
    const r = rng(4);
    for (let n = 0; n < 200; n++) {
      const u = (): Vec3 => {
        const v: Vec3 = [r() - 0.5, r() - 0.5, r() - 0.5];
        const l = Math.hypot(...v);
        return [v[0] / l, v[1] / l, v[2] / l];
      };
      const a = u(), b = u();
      const q = qfromUnitVectors(a, b);
      const got = qrot(q, a);
      for (let k = 0; k < 3; k++) expect(got[k]).toBeCloseTo(b[k], 10);
      // Minimal: the rotation angle is the angle between a and b.
      const angle = 2 * Math.acos(Math.min(1, Math.abs(q[0])));
      expect(angle).toBeCloseTo(Math.acos(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]), 7);
    }
  });
  it('handles equal and opposite vectors', () => {
    expect(rotDist(qfromUnitVectors([0, 1, 0], [0, 1, 0]), [1, 0, 0, 0])).toBeLessThan(1e-12);
    for (const a of [[0, 1, 0], [1, 0, 0], [0, 0, -1]] as Vec3[]) {
      const b: Vec3 = [-a[0], -a[1], -a[2]];
      const got = qrot(qfromUnitVectors(a, b), a);
      for (let k = 0; k < 3; k++) expect(got[k]).toBeCloseTo(b[k], 12);
    }
  });
});
