/**
 * Quaternion functions over flat typed arrays.
 *
 * Conventions: (w, x, y, z) order, Hamilton product, unit norm, active rotations of column vectors
 * (v' = q v q*). Batched functions take `[N, 4]` arrays (and `[N, 3]` vectors) and an optional output array;
 * single-element helpers take an offset into the array so no temporary objects are made in hot loops.
 */
import { hypot2, hypot4 } from './hypot.js';

/** A 3-vector (x, y, z), e.g. a position in cm. */
export type Vec3 = [number, number, number];
/** A quaternion (w, x, y, z); unit norm wherever it is a rotation. */
export type Quat = [number, number, number, number];
/** What the `...At` helpers write to: a flat typed array, from offset `o` on. */
export type OutArray = Float32Array | Float64Array;
/** What they read: a flat array of numbers, element i at offset `i * 4` (quaternions) or `i * 3` (vectors). */
export type InArray = ArrayLike<number>;

/** out[o] = a[ia] * b[ib] (Hamilton). `out` may alias `a` or `b`. */
export function qmulAt(out: OutArray, o: number, a: InArray, ia: number, b: InArray, ib: number): void {
  const aw = a[ia], ax = a[ia + 1], ay = a[ia + 2], az = a[ia + 3];
  const bw = b[ib], bx = b[ib + 1], by = b[ib + 2], bz = b[ib + 3];
  out[o] = aw * bw - ax * bx - ay * by - az * bz;
  out[o + 1] = aw * bx + ax * bw + ay * bz - az * by;
  out[o + 2] = aw * by - ax * bz + ay * bw + az * bx;
  out[o + 3] = aw * bz + ax * by - ay * bx + az * bw;
}

/** out[o..o+3] = rotate(q[iq], v[iv]). `out` may alias `v`. */
export function qrotAt(out: OutArray, o: number, q: InArray, iq: number, v: InArray, iv: number): void {
  const w = q[iq], x = q[iq + 1], y = q[iq + 2], z = q[iq + 3];
  const vx = v[iv], vy = v[iv + 1], vz = v[iv + 2];
  // t = 2 * cross(q.xyz, v); v' = v + w t + cross(q.xyz, t)
  const tx = 2 * (y * vz - z * vy);
  const ty = 2 * (z * vx - x * vz);
  const tz = 2 * (x * vy - y * vx);
  out[o] = vx + w * tx + (y * tz - z * ty);
  out[o + 1] = vy + w * ty + (z * tx - x * tz);
  out[o + 2] = vz + w * tz + (x * ty - y * tx);
}

/** The Hamilton product a * b (apply b, then a). */
export function qmul(a: Quat, b: Quat): Quat {
  const out = new Float64Array(4);
  qmulAt(out, 0, a, 0, b, 0);
  return [out[0], out[1], out[2], out[3]];
}

/** The vector v rotated by the unit quaternion q (q v q*). */
export function qrot(q: Quat, v: Vec3): Vec3 {
  const out = new Float64Array(3);
  qrotAt(out, 0, q, 0, v, 0);
  return [out[0], out[1], out[2]];
}

/** The conjugate (w, -x, -y, -z): the inverse rotation of a unit quaternion. */
export function qconj(q: Quat): Quat {
  return [q[0], -q[1], -q[2], -q[3]];
}

/** Inverse of a unit quaternion. */
export const qinv = qconj;

/** q scaled to unit norm; the identity for a zero (or non-finite) quaternion. */
export function qnormalize(q: Quat): Quat {
  const n = Math.hypot(q[0], q[1], q[2], q[3]);
  if (!(n > 0)) return [1, 0, 0, 0];
  return [q[0] / n, q[1] / n, q[2] / n, q[3] / n];
}

/** The identity rotation (1, 0, 0, 0). */
export const QUAT_IDENTITY: Quat = [1, 0, 0, 0];

/** Rotation of `angle` radians about the unit `axis`. */
export function qfromAxisAngle(axis: Vec3, angle: number): Quat {
  const s = Math.sin(angle / 2);
  return [Math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s];
}

/** Minimal rotation taking unit vector `a` onto unit vector `b`. */
export function qfromUnitVectors(a: Vec3, b: Vec3): Quat {
  const d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  if (d < -1 + 1e-9) {
    // Opposite: rotate by pi about any axis orthogonal to a.
    let ax: Vec3 = Math.abs(a[0]) < 0.9 ? [0, -a[2], a[1]] : [-a[1], a[0], 0];
    const n = Math.hypot(ax[0], ax[1], ax[2]);
    ax = [ax[0] / n, ax[1] / n, ax[2] / n];
    return [0, ax[0], ax[1], ax[2]];
  }
  const cx = a[1] * b[2] - a[2] * b[1];
  const cy = a[2] * b[0] - a[0] * b[2];
  const cz = a[0] * b[1] - a[1] * b[0];
  return qnormalize([1 + d, cx, cy, cz]);
}

/** Normalise every quaternion of a `[N, 4]` array in place (zero quaternions become identity). */
export function qnormalizeAll(q: Float32Array): Float32Array {
  for (let i = 0; i < q.length; i += 4) {
    const n = hypot4(q[i], q[i + 1], q[i + 2], q[i + 3]); // = Math.hypot, inlinable (src/math/hypot.ts)
    if (n > 0) {
      q[i] /= n; q[i + 1] /= n; q[i + 2] /= n; q[i + 3] /= n;
    } else {
      q[i] = 1; q[i + 1] = 0; q[i + 2] = 0; q[i + 3] = 0;
    }
  }
  return q;
}

/** Spherical interpolation between a[ia] and b[ib] (shortest path), written to out[o]. */
export function qslerpAt(out: OutArray, o: number, a: InArray, ia: number, b: InArray, ib: number, t: number): void {
  let bw = b[ib], bx = b[ib + 1], by = b[ib + 2], bz = b[ib + 3];
  const aw = a[ia], ax = a[ia + 1], ay = a[ia + 2], az = a[ia + 3];
  let d = aw * bw + ax * bx + ay * by + az * bz;
  if (d < 0) { d = -d; bw = -bw; bx = -bx; by = -by; bz = -bz; }
  let s0: number, s1: number;
  if (d > 0.9995) {
    s0 = 1 - t; s1 = t;
  } else {
    const th = Math.acos(Math.min(1, d));
    const sn = Math.sin(th);
    s0 = Math.sin((1 - t) * th) / sn;
    s1 = Math.sin(t * th) / sn;
  }
  const w = s0 * aw + s1 * bw, x = s0 * ax + s1 * bx, y = s0 * ay + s1 * by, z = s0 * az + s1 * bz;
  const n = hypot4(w, x, y, z) || 1; // = Math.hypot, inlinable (src/math/hypot.ts)
  out[o] = w / n; out[o + 1] = x / n; out[o + 2] = y / n; out[o + 3] = z / n;
}

/** Axis letters of an Euler order, e.g. 'ZYX' means R = Rz * Ry * Rx (the BVH channel order). */
export type EulerOrder = string;

const AXES: Record<string, Vec3> = { X: [1, 0, 0], Y: [0, 1, 0], Z: [0, 0, 1] };

/**
 * Quaternion of Euler angles in degrees applied in `order` as written in BVH: for 'ZYX' the rotation is
 * Rz(a0) * Ry(a1) * Rx(a2). Any length 1..3 (a subset of the channels) is accepted.
 */
export function qfromEulerDeg(order: EulerOrder, anglesDeg: ArrayLike<number>): Quat {
  let q: Quat = [1, 0, 0, 0];
  for (let i = 0; i < order.length; i++) {
    const axis = AXES[order[i]];
    q = qmul(q, qfromAxisAngle(axis, (anglesDeg[i] * Math.PI) / 180));
  }
  return q;
}

/** Rotation matrix (row-major 3x3) of a unit quaternion. */
export function qtoMatrix(q: Quat): number[] {
  const [w, x, y, z] = q;
  return [
    1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
    2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
    2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
  ];
}

/** Axis indices (0 = X, 1 = Y, 2 = Z) of a three-axis Euler order; throws unless the axes are distinct. */
export function eulerAxes(order: string): [number, number, number] {
  const i = 'XYZ'.indexOf(order[0]), j = 'XYZ'.indexOf(order[1]), k = 'XYZ'.indexOf(order[2]);
  if (order.length !== 3 || i < 0 || j < 0 || k < 0 || i === j || j === k || i === k) {
    throw new Error(`Euler order must be three distinct axes, got '${order}'`);
  }
  return [i, j, k];
}

/**
 * Euler angles in degrees for a three-axis `order` of distinct axes (e.g. 'ZYX', 'XZY'), such that
 * qfromEulerDeg(order, result) equals q (up to sign). At gimbal lock the last angle is set to zero.
 */
export function qtoEulerDeg(order: EulerOrder, q: Quat): Vec3 {
  const [i, j, k] = eulerAxes(order);
  const out = new Float64Array(3);
  qtoEulerDegAt(out, 0, q, 0, i, j, k);
  return [out[0], out[1], out[2]];
}

const EULER_SCRATCH = new Float64Array(9);

/**
 * {@link qtoEulerDeg} without temporaries, for hot loops: the angles of q[iq] (not necessarily unit) for the
 * axis indices `i, j, k` of {@link eulerAxes} go to out[o..o+2].
 */
export function qtoEulerDegAt(out: OutArray, o: number, q: InArray, iq: number, i: number, j: number, k: number): void {
  let w = q[iq], x = q[iq + 1], y = q[iq + 2], z = q[iq + 3];
  const n = hypot4(w, x, y, z); // = Math.hypot, inlinable (src/math/hypot.ts)
  if (n > 0) { w /= n; x /= n; y /= n; z /= n; } else { w = 1; x = 0; y = 0; z = 0; }
  const m = EULER_SCRATCH; // row-major rotation matrix; module scratch so hot loops allocate nothing
  m[0] = 1 - 2 * (y * y + z * z); m[1] = 2 * (x * y - w * z); m[2] = 2 * (x * z + w * y);
  m[3] = 2 * (x * y + w * z); m[4] = 1 - 2 * (x * x + z * z); m[5] = 2 * (y * z - w * x);
  m[6] = 2 * (x * z - w * y); m[7] = 2 * (y * z + w * x); m[8] = 1 - 2 * (x * x + y * y);
  // R = R_i(a) R_j(b) R_k(c). Parity: +1 when (i,j,k) is a cyclic permutation of (0,1,2).
  const sign = (j - i + 3) % 3 === 1 ? 1 : -1;
  const sb = sign * m[i * 3 + k];
  // cos(b) from the same row rather than sqrt(1 - sb^2): atan2 keeps b accurate near +-90 degrees, and the
  // general branch stays valid (and exact in the rotation it reconstructs) until cos(b) is truly negligible.
  // An asin + |sb| < 0.9999999 threshold left rotation errors of ~2e-4 just short of gimbal lock.
  const cb = hypot2(m[i * 3 + i], m[i * 3 + j]);
  const b = Math.atan2(sb, cb);
  let a: number, c: number;
  if (cb > 1e-9) {
    a = Math.atan2(-sign * m[j * 3 + k], m[k * 3 + k]);
    c = Math.atan2(-sign * m[i * 3 + j], m[i * 3 + i]);
  } else {
    // Gimbal lock: fold everything into the first angle.
    a = Math.atan2(sign * m[k * 3 + j], m[j * 3 + j]);
    c = 0;
  }
  const r = 180 / Math.PI;
  out[o] = a * r; out[o + 1] = b * r; out[o + 2] = c * r;
}
