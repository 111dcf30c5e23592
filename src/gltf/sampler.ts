/**
 * glTF animation samplers as pure functions over typed arrays: choosing the fixed frame rate a clip is
 * resampled to, and evaluating one sampler (LINEAR, STEP, CUBICSPLINE) at given times. glTF layout: key times
 * in seconds, values `[K, C]` (`[3K, C]` for CUBICSPLINE: in-tangent, value, out-tangent per key), rotations
 * (x, y, z, w) unit quaternions. Before the first key a sampler holds its first value, after the last its last.
 */

/** glTF sampler interpolations. */
export type Interpolation = 'LINEAR' | 'STEP' | 'CUBICSPLINE';

/** The frame grid of a resampled clip: frame f is at `start + f / fps` seconds. */
export interface FrameGrid {
  fps: number;
  start: number;
  frameCount: number;
  /** True when the keys lie on one regular grid (the clip's own rate), false when 30 fps was chosen. */
  regular: boolean;
}

/** The rate used when the key times are not regular. */
export const DEFAULT_GLTF_FPS = 30;

/** The fastest key rate taken as the clip's own (a finer grid is more likely rounding than a rate). */
export const MAX_GRID_FPS = 1000;

/**
 * Choose the frame grid from the key times of every channel of a clip.
 *
 * The union of the key times (s) is taken. When every key lies on one regular grid (step = the smallest
 * spacing, refined over the whole span from the whole steps between neighbours; each key within 0.1 % of a step, plus float32 rounding of the times,
 * of a grid point) the clip's own rate is used: `1 / step`, snapped to an integer only when it is one to
 * float32 precision (so a BVH-born 0.033333 s stays 30.0003 fps). Gaps are allowed (exporters drop repeated
 * keys), as long as the grid has at most 10 points per key and at most {@link MAX_GRID_FPS}. Otherwise the
 * keys are uneven and {@link DEFAULT_GLTF_FPS} is used. The grid starts at the earliest key and ends at the
 * grid point nearest the latest key (a sample past the last key holds the last value).
 * @param keyTimes key times of each channel, seconds
 * @returns the grid; `frameCount` 0 when the clip has no length (one key time)
 */
export function frameGrid(keyTimes: readonly ArrayLike<number>[]): FrameGrid {
  const all: number[] = [];
  for (const t of keyTimes) for (let i = 0; i < t.length; i++) all.push(t[i]);
  all.sort((a, b) => a - b);
  if (!all.length) return { fps: DEFAULT_GLTF_FPS, start: 0, frameCount: 0, regular: false };
  const start = all[0], end = all[all.length - 1];
  const eps = Math.max(Math.abs(start), Math.abs(end)) * 4 * 2 ** -23 + 1e-9; // float32 rounding of a time
  const unique: number[] = [start];
  for (const t of all) if (t - unique[unique.length - 1] > eps) unique.push(t);
  const span = end - start;
  if (unique.length < 2 || !(span > eps)) return { fps: DEFAULT_GLTF_FPS, start, frameCount: 0, regular: false };
  // Grid steps between neighbouring keys, counted locally in units of the smallest spacing (robust to the
  // float32 rounding of that spacing), then one step over the whole span.
  let minStep = Infinity;
  for (let i = 1; i < unique.length; i++) minStep = Math.min(minStep, unique[i] - unique[i - 1]);
  let steps = 0;
  for (let i = 1; i < unique.length; i++) steps += Math.max(1, Math.round((unique[i] - unique[i - 1]) / minStep));
  const step = span / steps;
  let regular = steps <= 10 * unique.length && 1 / step <= MAX_GRID_FPS;
  for (let i = 1; i < unique.length && regular; i++) {
    const k = (unique[i] - start) / step;
    if (Math.abs(k - Math.round(k)) * step > 1e-3 * step + 2 * eps) regular = false;
  }
  if (regular) {
    let fps = 1 / step;
    if (Math.abs(fps - Math.round(fps)) <= fps * (2 * eps / span)) fps = Math.round(fps);
    return { fps, start, frameCount: steps + 1, regular };
  }
  return { fps: DEFAULT_GLTF_FPS, start, frameCount: Math.round(span * DEFAULT_GLTF_FPS) + 1, regular };
}

/** The times of a grid's frames `[F]` (s). */
export function gridTimes(grid: FrameGrid): Float64Array {
  const out = new Float64Array(grid.frameCount);
  for (let f = 0; f < grid.frameCount; f++) out[f] = grid.start + f / grid.fps;
  return out;
}

/**
 * Evaluate one sampler at increasing times.
 * @param times key times `[K]` (s), strictly increasing
 * @param values `[K, C]`, or `[3K, C]` for CUBICSPLINE (in-tangent, value, out-tangent per key)
 * @param components C (4 for rotations, which are slerped when LINEAR and normalised when CUBICSPLINE)
 * @param interpolation the sampler's interpolation
 * @param at sample times `[N]` (s), non-decreasing
 * @param quaternion whether the values are (x, y, z, w) rotations
 * @returns `[N, C]`
 */
export function sampleAt(
  times: ArrayLike<number>, values: ArrayLike<number>, components: number, interpolation: Interpolation,
  at: ArrayLike<number>, quaternion: boolean,
): Float64Array {
  const K = times.length, C = components, N = at.length;
  const out = new Float64Array(N * C);
  const cubic = interpolation === 'CUBICSPLINE';
  const valueAt = (k: number, c: number) => (cubic ? values[(k * 3 + 1) * C + c] : values[k * C + c]);
  let k = 0;
  for (let i = 0; i < N; i++) {
    const t = at[i];
    while (k < K - 2 && times[k + 1] <= t) k++;
    const o = i * C;
    if (K === 1 || t <= times[0] || t >= times[K - 1]) {
      const key = K === 1 || t <= times[0] ? 0 : K - 1;
      for (let c = 0; c < C; c++) out[o + c] = valueAt(key, c);
      continue;
    }
    const t0 = times[k], t1 = times[k + 1], dt = t1 - t0;
    const s = (t - t0) / dt;
    if (interpolation === 'STEP') {
      for (let c = 0; c < C; c++) out[o + c] = valueAt(k, c);
    } else if (cubic) {
      hermite(out, o, values, k, C, s, dt);
      if (quaternion) normalise(out, o);
    } else if (quaternion) {
      slerpXyzw(out, o, values, k * 4, (k + 1) * 4, s);
    } else {
      for (let c = 0; c < C; c++) out[o + c] = values[k * C + c] * (1 - s) + values[(k + 1) * C + c] * s;
    }
  }
  return out;
}

/** glTF's cubic Hermite spline between keys k and k + 1 at s in [0, 1] (tangents scaled by the key spacing dt). */
function hermite(out: Float64Array, o: number, v: ArrayLike<number>, k: number, C: number, s: number, dt: number): void {
  const s2 = s * s, s3 = s2 * s;
  const h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  const p0 = (k * 3 + 1) * C, b0 = (k * 3 + 2) * C; // value and out-tangent of key k
  const a1 = (k * 3 + 3) * C, p1 = (k * 3 + 4) * C; // in-tangent and value of key k + 1
  for (let c = 0; c < C; c++) {
    out[o + c] = h00 * v[p0 + c] + h10 * dt * v[b0 + c] + h01 * v[p1 + c] + h11 * dt * v[a1 + c];
  }
}

function normalise(q: Float64Array, o: number): void {
  const n = Math.hypot(q[o], q[o + 1], q[o + 2], q[o + 3]);
  if (n > 0) for (let c = 0; c < 4; c++) q[o + c] /= n;
  else { q[o] = q[o + 1] = q[o + 2] = 0; q[o + 3] = 1; }
}

/** Shortest-path slerp of two (x, y, z, w) quaternions. */
function slerpXyzw(out: Float64Array, o: number, v: ArrayLike<number>, ia: number, ib: number, s: number): void {
  let d = v[ia] * v[ib] + v[ia + 1] * v[ib + 1] + v[ia + 2] * v[ib + 2] + v[ia + 3] * v[ib + 3];
  const sign = d < 0 ? -1 : 1;
  d *= sign;
  let s0: number, s1: number;
  if (d > 0.9995) { s0 = 1 - s; s1 = s; } else {
    const th = Math.acos(Math.min(1, d)), sn = Math.sin(th);
    s0 = Math.sin((1 - s) * th) / sn; s1 = Math.sin(s * th) / sn;
  }
  for (let c = 0; c < 4; c++) out[o + c] = s0 * v[ia + c] + sign * s1 * v[ib + c];
  normalise(out, o);
}
