/**
 * The quaternion steps of the per-frame loops (canonicalise, decanonicalise, glTF tracks) as small functions
 * with fixed array types.
 *
 * They compute exactly what `qmulAt` into a float64 scratch, a float32 store and a later `qnormalizeAll` pass
 * computed (same expressions in the same order), in one step: the shared `qmulAt` is called with every array
 * type of the library, so V8's element loads in it go polymorphic, and the separate normalisation pass read
 * and wrote every quaternion of a clip a second time.
 */
import { hypot4 } from './hypot.js';

/** out[o..o+3] = a[ia] * b[ib] (Hamilton), in float64. */
export function qmulF64(out: Float64Array, o: number, a: Float32Array, ia: number, b: Float32Array, ib: number): void {
  const aw = a[ia], ax = a[ia + 1], ay = a[ia + 2], az = a[ia + 3];
  const bw = b[ib], bx = b[ib + 1], by = b[ib + 2], bz = b[ib + 3];
  out[o] = aw * bw - ax * bx - ay * by - az * bz;
  out[o + 1] = aw * bx + ax * bw + ay * bz - az * by;
  out[o + 2] = aw * by - ax * bz + ay * bw + az * bx;
  out[o + 3] = aw * bz + ax * by - ay * bx + az * bw;
}

/**
 * Store (w, x, y, z) as a unit float32 quaternion: what storing it in a Float32Array and then `qnormalizeAll`
 * gives (each component rounded to float32, divided by the norm of the rounded values, rounded again; the
 * identity where that norm is 0 or NaN).
 */
export function storeUnitF32(out: Float32Array, o: number, w: number, x: number, y: number, z: number): void {
  const fw = Math.fround(w), fx = Math.fround(x), fy = Math.fround(y), fz = Math.fround(z);
  const n = hypot4(fw, fx, fy, fz);
  if (n > 0) {
    out[o] = fw / n; out[o + 1] = fx / n; out[o + 2] = fy / n; out[o + 3] = fz / n;
  } else {
    out[o] = 1; out[o + 1] = 0; out[o + 2] = 0; out[o + 3] = 0;
  }
}

/** out[o] = unit(conj(G[p]) * G[g]) as {@link storeUnitF32}: a local rotation from two globals of one frame. */
export function storeLocalUnitF32(out: Float32Array, o: number, G: Float64Array, p: number, g: number): void {
  const aw = G[p], ax = -G[p + 1], ay = -G[p + 2], az = -G[p + 3];
  const bw = G[g], bx = G[g + 1], by = G[g + 2], bz = G[g + 3];
  storeUnitF32(out, o,
    aw * bw - ax * bx - ay * by - az * bz,
    aw * bx + ax * bw + ay * bz - az * by,
    aw * by - ax * bz + ay * bw + az * bx,
    aw * bz + ax * by - ay * bx + az * bw);
}
