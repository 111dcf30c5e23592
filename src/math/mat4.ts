/**
 * 4x4 affine matrices, column-major (glTF's and three.js's layout: element (row r, column c) at `c * 4 + r`),
 * stored in Float64Array(16). Only what reading a glTF node hierarchy needs: compose from TRS, multiply,
 * invert, transform a point, and the rotation of a matrix whose linear part is a rotation times a scale.
 */
import type { Quat, Vec3 } from './quat.js';

/** A column-major 4x4 matrix. */
export type Mat4 = Float64Array;

/** The identity matrix. */
export function mat4Identity(): Mat4 {
  const m = new Float64Array(16);
  m[0] = m[5] = m[10] = m[15] = 1;
  return m;
}

/** T * R * S from a translation, a unit quaternion (w, x, y, z) and a scale (glTF's node transform). */
export function mat4FromTrs(t: Vec3, q: Quat, s: Vec3): Mat4 {
  const [w, x, y, z] = q;
  const m = new Float64Array(16);
  m[0] = (1 - 2 * (y * y + z * z)) * s[0];
  m[1] = 2 * (x * y + w * z) * s[0];
  m[2] = 2 * (x * z - w * y) * s[0];
  m[4] = 2 * (x * y - w * z) * s[1];
  m[5] = (1 - 2 * (x * x + z * z)) * s[1];
  m[6] = 2 * (y * z + w * x) * s[1];
  m[8] = 2 * (x * z + w * y) * s[2];
  m[9] = 2 * (y * z - w * x) * s[2];
  m[10] = (1 - 2 * (x * x + y * y)) * s[2];
  m[12] = t[0]; m[13] = t[1]; m[14] = t[2]; m[15] = 1;
  return m;
}

/** a * b. */
export function mat4Multiply(a: ArrayLike<number>, b: ArrayLike<number>): Mat4 {
  const m = new Float64Array(16);
  for (let c = 0; c < 4; c++) {
    for (let r = 0; r < 4; r++) {
      m[c * 4 + r] = a[r] * b[c * 4] + a[4 + r] * b[c * 4 + 1] + a[8 + r] * b[c * 4 + 2] + a[12 + r] * b[c * 4 + 3];
    }
  }
  return m;
}

/** Inverse of an affine matrix (last row 0 0 0 1); throws on a singular linear part. */
export function mat4InvertAffine(m: ArrayLike<number>): Mat4 {
  const a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
  const A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const det = a * A + b * B + c * C;
  if (!(Math.abs(det) > 1e-300)) throw new Error('singular transform (a zero scale?)');
  const inv = new Float64Array(16);
  inv[0] = A / det; inv[4] = -(b * i - c * h) / det; inv[8] = (b * f - c * e) / det;
  inv[1] = B / det; inv[5] = (a * i - c * g) / det; inv[9] = -(a * f - c * d) / det;
  inv[2] = C / det; inv[6] = -(a * h - b * g) / det; inv[10] = (a * e - b * d) / det;
  const tx = m[12], ty = m[13], tz = m[14];
  inv[12] = -(inv[0] * tx + inv[4] * ty + inv[8] * tz);
  inv[13] = -(inv[1] * tx + inv[5] * ty + inv[9] * tz);
  inv[14] = -(inv[2] * tx + inv[6] * ty + inv[10] * tz);
  inv[15] = 1;
  return inv;
}

/** m * (p, 1). */
export function mat4TransformPoint(m: ArrayLike<number>, p: ArrayLike<number>): Vec3 {
  return [
    m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
    m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
    m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14],
  ];
}

/** The column lengths of the linear part (the scale of a T * R * S chain with uniform scales). */
export function mat4Scale(m: ArrayLike<number>): Vec3 {
  return [Math.hypot(m[0], m[1], m[2]), Math.hypot(m[4], m[5], m[6]), Math.hypot(m[8], m[9], m[10])];
}

/**
 * The rotation (w, x, y, z) of the linear part after dividing each column by its length. Exact for a product
 * of TRS nodes whose scales are uniform (what skeletons use); a shear from non-uniform scales is not a rotation,
 * and callers check {@link mat4Scale} before relying on it.
 */
export function mat4Rotation(m: ArrayLike<number>): Quat {
  const [sx, sy, sz] = mat4Scale(m);
  const r00 = m[0] / sx, r10 = m[1] / sx, r20 = m[2] / sx;
  const r01 = m[4] / sy, r11 = m[5] / sy, r21 = m[6] / sy;
  const r02 = m[8] / sz, r12 = m[9] / sz, r22 = m[10] / sz;
  const tr = r00 + r11 + r22;
  let w: number, x: number, y: number, z: number;
  if (tr > 0) {
    const s = 2 * Math.sqrt(tr + 1);
    w = s / 4; x = (r21 - r12) / s; y = (r02 - r20) / s; z = (r10 - r01) / s;
  } else if (r00 > r11 && r00 > r22) {
    const s = 2 * Math.sqrt(1 + r00 - r11 - r22);
    w = (r21 - r12) / s; x = s / 4; y = (r01 + r10) / s; z = (r02 + r20) / s;
  } else if (r11 > r22) {
    const s = 2 * Math.sqrt(1 + r11 - r00 - r22);
    w = (r02 - r20) / s; x = (r01 + r10) / s; y = s / 4; z = (r12 + r21) / s;
  } else {
    const s = 2 * Math.sqrt(1 + r22 - r00 - r11);
    w = (r10 - r01) / s; x = (r02 + r20) / s; y = (r12 + r21) / s; z = s / 4;
  }
  const n = Math.hypot(w, x, y, z);
  return [w / n, x / n, y / n, z / n];
}
