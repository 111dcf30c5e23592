/**
 * The distance between two segments in 3D (the closest points of Ericson, "Real-Time Collision Detection",
 * 5.1.9, with the degenerate cases made explicit); training/metrics.py `segment_distance` is the same rule.
 */

/** Squared length (cm^2) below which a segment counts as a point. */
export const SEGMENT_EPS = 1e-12;
/**
 * Segments whose direction cross product is this small relative to their lengths (`a e - b^2 <= PARALLEL_EPS a e`,
 * the squared sine of the angle between them) count as parallel: the closest point of the first is then taken
 * at its start (any point gives the same distance on the overlap; the clamping below handles the rest).
 */
export const PARALLEL_EPS = 1e-12;

const clamp01 = (x: number) => (x < 0 ? 0 : x > 1 ? 1 : x);

/**
 * Distance (cm) between the segments `p1 q1` and `p2 q2`, read as `s[o .. o + 6)` = (p.xyz, q.xyz) at offsets
 * `o1` and `o2` of `seg` (any array of 3D points in cm). Exact for parallel, crossing and zero-length segments
 * (a zero-length segment is a point): the minimum over both segments of `|p1 + s d1 - p2 - t d2|`.
 */
export function segmentDistanceAt(seg: ArrayLike<number>, o1: number, o2: number): number {
  const p1x = seg[o1], p1y = seg[o1 + 1], p1z = seg[o1 + 2];
  const p2x = seg[o2], p2y = seg[o2 + 1], p2z = seg[o2 + 2];
  const d1x = seg[o1 + 3] - p1x, d1y = seg[o1 + 4] - p1y, d1z = seg[o1 + 5] - p1z;
  const d2x = seg[o2 + 3] - p2x, d2y = seg[o2 + 4] - p2y, d2z = seg[o2 + 5] - p2z;
  const rx = p1x - p2x, ry = p1y - p2y, rz = p1z - p2z;
  const a = d1x * d1x + d1y * d1y + d1z * d1z;
  const e = d2x * d2x + d2y * d2y + d2z * d2z;
  const f = d2x * rx + d2y * ry + d2z * rz;
  let s = 0, t = 0;
  if (a <= SEGMENT_EPS && e <= SEGMENT_EPS) {
    s = 0; t = 0;
  } else if (a <= SEGMENT_EPS) {
    s = 0; t = clamp01(f / e);
  } else {
    const c = d1x * rx + d1y * ry + d1z * rz;
    if (e <= SEGMENT_EPS) {
      t = 0; s = clamp01(-c / a);
    } else {
      const b = d1x * d2x + d1y * d2y + d1z * d2z;
      const denom = a * e - b * b;
      s = denom > PARALLEL_EPS * a * e ? clamp01((b * f - c * e) / denom) : 0;
      t = (b * s + f) / e;
      if (t < 0) { t = 0; s = clamp01(-c / a); } else if (t > 1) { t = 1; s = clamp01((b - c) / a); }
    }
  }
  const x = rx + d1x * s - d2x * t, y = ry + d1y * s - d2y * t, z = rz + d1z * s - d2z * t;
  return Math.sqrt(x * x + y * y + z * z);
}

/** Distance (cm) between segment `p1 q1` and segment `p2 q2` (points `[x, y, z]` in cm); see {@link segmentDistanceAt}. */
export function segmentDistance(p1: readonly number[], q1: readonly number[], p2: readonly number[], q2: readonly number[]): number {
  return segmentDistanceAt([...p1, ...q1, ...p2, ...q2], 0, 6);
}
