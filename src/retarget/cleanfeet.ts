/**
 * Contact-aware foot clean-up of any retarget's output (network or copy) on the canonical skeleton: planted
 * feet stay planted, no foot or toe goes through the floor. Not part of Kim et al. 2020 (the paper names
 * contacts as its limit and points to IK); an option, off by default, of the library, CLI and page.
 *
 * Inputs: the output motion and the SOURCE's contacts ({@link sourceFootContacts}: the foot-skate metric's
 * contact rule, the source's foot positions and floor). The target floor is the source's floor
 * ({@link floorHeight}) times the hip-height ratio k = hipHeight(target) / hipHeight(source), the definition the
 * contact metrics use. Per leg and frame:
 * 1. Pins. During each contact interval of the source's foot (ankle) or toe joint, the output's joint is
 *    pinned: horizontally where the retarget put it when the contact began, moved on by `slide` times the
 *    source's own horizontal slide since then scaled by k (as the copy scales it), box-smoothed over
 *    `pathSmoothSeconds` so the capture's jitter is not followed; vertically at k times the source's
 *    (smoothed) height, so on the target floor where the source is on its floor, never below it. The
 *    correction (pin minus the joint's own path) fades in before and out after each interval with a
 *    smoothstep over `blendSeconds`, so the joint joins and leaves its pin without a jump. A pinned toe
 *    without a pinned heel pulls the ankle to foot length from the toe.
 * 2. Floor. Outside the pins, a leg whose ankle or toe goes below the target floor is lifted by a smooth
 *    envelope of how far it goes below (never less than that), so every foot and toe joint stays at or above
 *    the floor at every frame.
 * 3. Hips. Where a target is beyond `reach` x the leg's length from the hip (and beyond the leg's own
 *    extension in the pose), the hips come down, vertically only, by a smooth envelope of the drop needed
 *    (never less than needed, at most half a leg).
 * 4. IK. Analytic two-bone IK (src/math/ik.ts) puts the ankle on its target with the knee in the leg's current
 *    plane; the foot keeps its world orientation (its orientation to the floor) except for the turn that points
 *    it at a pinned toe, or lifts a toe that would go below the floor. The toe's local rotation is kept.
 * The root's rotation, its horizontal path and every joint above the hips keep their values; a leg whose
 * targets equal its pose is left bit for bit as it was.
 */
import { solveTwoBone, twoBoneLeg } from '../math/ik.js';
import { jointPositions } from '../math/fk.js';
import { CANONICAL_JOINTS } from '../skeleton/canonical.js';
import { height, hipHeight } from '../skeleton/height.js';
import type { Motion } from '../types.js';
import { FOOT_JOINT_INDEX } from '../contract.js';
import { contactsAt, floorAt } from '../metrics/index.js';

/** |(x, y[, z[, w]])| without Math.hypot (slow in V8 hot loops). */
const len = (x: number, y: number, z = 0, w = 0): number => Math.sqrt(x * x + y * y + z * z + w * w);

/** What the clean-up needs from the source: its contacts, foot positions, floor and hip height. */
export interface SourceFootContacts {
  frameCount: number;
  fps: number;
  /** `[F, 4]` 0/1 for LeftFoot, LeftToeBase, RightFoot, RightToeBase ({@link footContacts}). */
  contacts: Uint8Array;
  /** `[F, 4, 3]` the source's world positions (cm) of the same four joints. */
  feet: Float32Array;
  /** The source's floor, cm ({@link floorHeight}). */
  floor: number;
  /** hipHeight(source skeleton), cm. */
  hipHeight: number;
}

/** The columns of a `[F, 4, 3]` feet array. */
const FEET_COLUMNS = [0, 1, 2, 3];

/**
 * The source's foot contacts (the foot-skate metric's rule: speed below 0.3 heights/s and within 0.06 heights
 * of the clip's floor), foot positions, floor and hip height, for {@link cleanFeet}.
 * @param positions the source's world positions `[F, 22, 3]` when already computed
 * @param contacts its `[F, 4]` contacts when already computed
 */
export function sourceFootContacts(source: Motion, positions?: Float32Array, contacts?: Uint8Array): SourceFootContacts {
  const J = source.skeleton.parents.length, F = source.frameCount;
  // [F, 4, 3]: from the given positions, or by FK of the legs alone (a quarter of the joints).
  let feet: Float32Array;
  if (positions) {
    feet = new Float32Array(F * 12);
    for (let f = 0; f < F; f++) {
      for (let k = 0; k < 4; k++) {
        const o = (f * 4 + k) * 3, i = (f * J + FOOT_JOINT_INDEX[k]) * 3;
        feet[o] = positions[i]; feet[o + 1] = positions[i + 1]; feet[o + 2] = positions[i + 2];
      }
    }
  } else {
    feet = jointPositions(source, FOOT_JOINT_INDEX);
  }
  const c = contacts ?? contactsAt(feet, 4, FEET_COLUMNS, height(source.skeleton), source.fps);
  return { frameCount: F, fps: source.fps, contacts: c, feet, floor: floorAt(feet, 4, FEET_COLUMNS), hipHeight: hipHeight(source.skeleton) };
}

/** Options of {@link cleanFeet}. */
export interface CleanFeetOptions {
  /** Seconds of the smoothstep blend into and out of each pin (default 0.4). */
  blendSeconds?: number;
  /** Radius in seconds of the envelopes of the floor lift and of the hip drop (default 0.1). */
  smoothSeconds?: number;
  /**
   * Fraction of the source's own horizontal slide during a contact (scaled by k) that a pin follows (default 1:
   * a copy onto a uniformly scaled source is kept; 0 = one fixed point per contact).
   */
  slide?: number;
  /** Radius in seconds of the box smoothing of the source's path that a pin follows (default 0.05). */
  pathSmoothSeconds?: number;
  /** Fraction of thigh + shin the IK may stretch to (beyond the pose's own extension) before the hips come down (default 0.99). */
  reach?: number;
}

/** Default options (docs/ARCHITECTURE.md, "Foot clean-up"). */
export const CLEAN_FEET_DEFAULTS: Required<CleanFeetOptions> = { blendSeconds: 0.4, smoothSeconds: 0.1, slide: 1, pathSmoothSeconds: 0.05, reach: 0.99 };

const idx = (n: string) => CANONICAL_JOINTS.indexOf(n);
/** The canonical legs: joint indices and their columns in a `[F, 4]` contacts array. */
export const LEGS = [
  { up: idx('LeftUpLeg'), knee: idx('LeftLeg'), foot: idx('LeftFoot'), toe: idx('LeftToeBase'), footCol: 0, toeCol: 1 },
  { up: idx('RightUpLeg'), knee: idx('RightLeg'), foot: idx('RightFoot'), toe: idx('RightToeBase'), footCol: 2, toeCol: 3 },
] as const;
/** One of {@link LEGS}. */
export type Leg = (typeof LEGS)[number];
/** A target this close (cm) to the pose counts as the pose: the leg is left exactly as it was. */
const SAME = 1e-4;
const ZERO3 = [0, 0, 0];

/** Running maximum over [f - r, f + r]. */
function maxFilter(x: Float64Array, r: number): Float64Array {
  const F = x.length, out = new Float64Array(F);
  for (let f = 0; f < F; f++) {
    let m = 0;
    for (let g = Math.max(0, f - r); g <= Math.min(F - 1, f + r); g++) if (x[g] > m) m = x[g];
    out[f] = m;
  }
  return out;
}

/** Box mean over [f - r, f + r] (clipped at the ends). */
function boxBlur(x: Float64Array, r: number): Float64Array {
  const F = x.length, out = new Float64Array(F);
  const pre = new Float64Array(F + 1);
  for (let f = 0; f < F; f++) pre[f + 1] = pre[f] + x[f];
  for (let f = 0; f < F; f++) {
    const a = Math.max(0, f - r), b = Math.min(F - 1, f + r);
    out[f] = (pre[b + 1] - pre[a]) / (b - a + 1);
  }
  return out;
}

/**
 * A smooth envelope of a non-negative signal that is never below it: a running maximum of radius r, then two
 * box means whose radii add up to at most r (every frame of a mean's window has the centre in its maximum).
 * Zero stays zero away from any non-zero value. Frame f depends on x[f - 2r .. f + 2r] only (clipped at the
 * array's ends), so the online clean-up gets frame f's value from that window alone.
 */
export function envelope(x: Float64Array, r: number): Float64Array {
  if (r < 1 || !x.some((v) => v > 0)) return x.slice();
  const a = Math.floor(r / 2), b = r - a;
  const m = maxFilter(x, r);
  return boxBlur(a > 0 ? boxBlur(m, a) : m, b);
}

const smoothstep = (x: number) => (x <= 0 ? 0 : x >= 1 ? 1 : x * x * (3 - 2 * x));

/** The weight of a pin's correction n >= 1 frames before its contact begins or after it ends (a smoothstep over `blend` frames). */
export function fadeWeight(n: number, blend: number): number {
  return smoothstep(1 - n / (blend + 1));
}

/**
 * out[0..2] = the mean of column `col` of a `[*, 4, 3]` foot path over frames lo..hi. `ring` > 0: frame f is
 * row f % ring (the online clean-up's ring buffer); 0: row f.
 */
export function pathMean(S: ArrayLike<number>, ring: number, col: number, lo: number, hi: number, out: Float64Array): void {
  out[0] = 0; out[1] = 0; out[2] = 0;
  for (let u = lo; u <= hi; u++) {
    const o = (((ring ? u % ring : u) * 4) + col) * 3;
    out[0] += S[o]; out[1] += S[o + 1]; out[2] += S[o + 2];
  }
  const n = hi - lo + 1;
  out[0] /= n; out[1] /= n; out[2] /= n;
}

/**
 * A pin's correction (pin - own position) at one frame of a contact, into d[0..2]. The pin: horizontally where
 * the output's joint was when the contact began (`ownA` x, z), moved on by g = slide x k times the source's
 * smoothed path `sm` since then (`srcA`: the source's position at the contact's first frame); vertically k times
 * the source's smoothed height, never below the target floor. `own` at `o`: the output joint's position now.
 */
export function pinCorrection(d: Float64Array, ownAx: number, ownAz: number, srcAx: number, srcAz: number, sm: ArrayLike<number>,
  g: number, k: number, floorT: number, own: ArrayLike<number>, o: number): void {
  d[0] = ownAx + g * (sm[0] - srcAx) - own[o];
  d[1] = Math.max(floorT, k * sm[1]) - own[o + 1];
  d[2] = ownAz + g * (sm[2] - srcAz) - own[o + 2];
}

/**
 * The pins of one joint as corrections of its own path: for each frame the weight W (0..1) of the pins and
 * their weighted mean correction `[F, 3]` (pin - own position; valid where W > 0). Inside a contact interval
 * [a, b] the pin is {@link pinCorrection}'s, the source's path box-smoothed with a radius that shrinks to 0 at
 * a and b (no lag where the pin lets go); in the blend frames before a and after b the correction of a, or of
 * b, fades by {@link fadeWeight}, so the joint joins and leaves its pin without a jump. `own` is the output's
 * joint path `[F, 3]`; `col` the contact column.
 */
function pins(src: SourceFootContacts, col: number, own: Float64Array, k: number, floorT: number, slide: number, blend: number, smooth: number):
  { weight: Float64Array; delta: Float64Array } {
  const F = src.frameCount, c = src.contacts, S = src.feet;
  const sum = new Float64Array(F), delta = new Float64Array(F * 3);
  const add = (t: number, w: number, d: ArrayLike<number>) => {
    sum[t] += w; delta[t * 3] += w * d[0]; delta[t * 3 + 1] += w * d[1]; delta[t * 3 + 2] += w * d[2];
  };
  const d = new Float64Array(3), first = new Float64Array(3), sm = new Float64Array(3);
  for (let a = 0; a < F; a++) {
    if (!c[a * 4 + col] || (a > 0 && c[(a - 1) * 4 + col])) continue;
    let b = a;
    while (b + 1 < F && c[(b + 1) * 4 + col]) b++;
    const srcAx = S[(a * 4 + col) * 3], srcAz = S[(a * 4 + col) * 3 + 2];
    const ownAx = own[a * 3], ownAz = own[a * 3 + 2];
    for (let t = a; t <= b; t++) {
      const r = Math.min(smooth, t - a, b - t); // symmetric, shrinking at the ends
      pathMean(S, 0, col, t - r, t + r, sm);
      pinCorrection(d, ownAx, ownAz, srcAx, srcAz, sm, slide * k, k, floorT, own, t * 3);
      if (t === a) first.set(d);
      add(t, 1, d);
    }
    for (let n = 1; n <= blend; n++) {
      const w = fadeWeight(n, blend);
      if (a - n >= 0) add(a - n, w, first);
      if (b + n < F) add(b + n, w, d);
    }
    a = b;
  }
  for (let t = 0; t < F; t++) {
    if (sum[t] > 0) { delta[t * 3] /= sum[t]; delta[t * 3 + 1] /= sum[t]; delta[t * 3 + 2] /= sum[t]; }
    sum[t] = Math.min(1, sum[t]);
  }
  return { weight: sum, delta };
}

/** out[o] = q * r, components. */
function mulInto(out: Float64Array | Float32Array, o: number, a: ArrayLike<number>, ia: number, b: ArrayLike<number>, ib: number, conjA = false): void {
  const s = conjA ? -1 : 1;
  const aw = a[ia], ax = s * a[ia + 1], ay = s * a[ia + 2], az = s * a[ia + 3];
  const bw = b[ib], bx = b[ib + 1], by = b[ib + 2], bz = b[ib + 3];
  out[o] = aw * bw - ax * bx - ay * by - az * bz;
  out[o + 1] = aw * bx + ax * bw + ay * bz - az * by;
  out[o + 2] = aw * by - ax * bz + ay * bw + az * bx;
  out[o + 3] = aw * bz + ax * by - ay * bx + az * bw;
}

/** out[o..o+2] = p[ip..] + rotate(q[iq..], v[iv..]). */
function addRotated(out: Float64Array, o: number, p: ArrayLike<number>, ip: number, q: ArrayLike<number>, iq: number, v: ArrayLike<number>, iv: number): void {
  const w = q[iq], x = q[iq + 1], y = q[iq + 2], z = q[iq + 3];
  const vx = v[iv], vy = v[iv + 1], vz = v[iv + 2];
  const tx = 2 * (y * vz - z * vy), ty = 2 * (z * vx - x * vz), tz = 2 * (x * vy - y * vx);
  out[o] = p[ip] + vx + w * tx + (y * tz - z * ty);
  out[o + 1] = p[ip + 1] + vy + w * ty + (z * tx - x * tz);
  out[o + 2] = p[ip + 2] + vz + w * tz + (x * ty - y * tx);
}

/** q = (minimal rotation taking direction a onto direction b) * q; a, b need not be unit. */
function turnTowards(q: Float64Array, ax: number, ay: number, az: number, bx: number, by: number, bz: number): void {
  const la = len(ax, ay, az), lb = len(bx, by, bz);
  if (!(la > 1e-9 && lb > 1e-9)) return;
  ax /= la; ay /= la; az /= la; bx /= lb; by /= lb; bz /= lb;
  let w = 1 + ax * bx + ay * by + az * bz, x = ay * bz - az * by, y = az * bx - ax * bz, z = ax * by - ay * bx;
  if (w < 1e-9) return; // opposite directions: no unique turn; leave the foot as it is
  const n = len(w, x, y, z);
  w /= n; x /= n; y /= n; z /= n;
  const qw = q[0], qx = q[1], qy = q[2], qz = q[3];
  q[0] = w * qw - x * qx - y * qy - z * qz;
  q[1] = w * qx + x * qw + y * qz - z * qy;
  q[2] = w * qy - x * qz + y * qw + z * qx;
  q[3] = w * qz + x * qy - y * qx + z * qw;
}

/**
 * A leg's world path in float64, one slot per frame: hip (U), knee (K), ankle (A), toe (T) positions `[n, 3]`
 * cm; thigh (Gt), shin (Gk), foot (Gf) world rotations `[n, 4]`.
 */
export interface LegPaths {
  U: Float64Array; K: Float64Array; A: Float64Array; T: Float64Array;
  Gt: Float64Array; Gk: Float64Array; Gf: Float64Array;
}

/** {@link LegPaths} of `n` slots. */
export function legPaths(n: number): LegPaths {
  const v = () => new Float64Array(n * 3), q = () => new Float64Array(n * 4);
  return { U: v(), K: v(), A: v(), T: v(), Gt: q(), Gk: q(), Gf: q() };
}

/**
 * FK of one leg of one frame into slot s of `p`: `rot` holds the frame's canonical local rotations from index
 * r (`[22, 4]`, the root's global), `root` its root position from index i (cm), `off` the skeleton's offsets.
 */
export function legFk(L: Leg, off: ArrayLike<number>, rot: ArrayLike<number>, r: number, root: ArrayLike<number>, i: number, p: LegPaths, s: number): void {
  const s3 = s * 3, s4 = s * 4;
  addRotated(p.U, s3, root, i, rot, r, off, L.up * 3);
  mulInto(p.Gt, s4, rot, r, rot, r + L.up * 4);
  addRotated(p.K, s3, p.U, s3, p.Gt, s4, off, L.knee * 3);
  mulInto(p.Gk, s4, p.Gt, s4, rot, r + L.knee * 4);
  addRotated(p.A, s3, p.K, s3, p.Gk, s4, off, L.foot * 3);
  mulInto(p.Gf, s4, p.Gk, s4, rot, r + L.foot * 4);
  addRotated(p.T, s3, p.A, s3, p.Gf, s4, off, L.toe * 3);
}

/**
 * acc[0..2] += the knee's plane normal (thigh x shin) at slot s, in the thigh's frame. Summed over frames (bent
 * frames weigh most) it is the knee's hinge reference: the side it flexes to most of the time.
 */
export function addHingeNormal(p: LegPaths, s: number, acc: Float64Array): void {
  const { U, K, A, Gt } = p, i = s * 3, q4 = s * 4;
  const ux = K[i] - U[i], uy = K[i + 1] - U[i + 1], uz = K[i + 2] - U[i + 2];
  const sx = A[i] - K[i], sy = A[i + 1] - K[i + 1], sz = A[i + 2] - K[i + 2];
  const nx = uy * sz - uz * sy, ny = uz * sx - ux * sz, nz = ux * sy - uy * sx;
  // rotate n by inv(thigh)
  const w = Gt[q4], x = -Gt[q4 + 1], y = -Gt[q4 + 2], z = -Gt[q4 + 3];
  const tx = 2 * (y * nz - z * ny), ty = 2 * (z * nx - x * nz), tz = 2 * (x * ny - y * nx);
  acc[0] += nx + w * tx + (y * tz - z * ty); acc[1] += ny + w * ty + (z * tx - x * tz); acc[2] += nz + w * tz + (x * ty - y * tx);
}

/** The unit hinge reference of a sum of {@link addHingeNormal}s (the x axis when it is zero). */
export function hingeAxis(acc: ArrayLike<number>): Float64Array {
  const n = len(acc[0], acc[1], acc[2]);
  return Float64Array.from(n > 0 ? [acc[0] / n, acc[1] / n, acc[2] / n] : [1, 0, 0]);
}

/** A leg's thigh + shin and foot lengths (cm) on skeleton offsets `off`. */
export function legLengths(L: Leg, off: ArrayLike<number>): { legLen: number; footLen: number } {
  const l = (j: number) => len(off[j * 3], off[j * 3 + 1], off[j * 3 + 2]);
  return { legLen: l(L.knee) + l(L.foot), footLen: l(L.toe) };
}

/** How far (cm, >= 0) below the target floor the lower of the ankle and the toe at slot s is. */
export function floorDeficit(p: LegPaths, s: number, floorT: number): number {
  return Math.max(0, floorT - p.A[s * 3 + 1], floorT - p.T[s * 3 + 1]);
}

/**
 * The ankle's IK target at slot s into out[o..o+2] (and the toe's goal into toeGoal[o..]): the ankle moved by
 * its pin (weight w, correction ad[ao..]), lifted by (1 - w) x `lift` (the pins are on or above the floor
 * themselves), held at foot length from a planted toe (weight wt, correction td[ao..]) where the heel is not
 * planted, never below the floor.
 */
export function ankleTarget(p: LegPaths, s: number, w: number, ad: ArrayLike<number>, lift: number, wt: number, td: ArrayLike<number>, ao: number,
  footLen: number, floorT: number, out: Float64Array, toeGoal: Float64Array, o: number): void {
  const { A, T } = p, i = s * 3;
  let x = A[i] + w * ad[ao];
  let y = A[i + 1] + (1 - w) * lift + w * ad[ao + 1];
  let z = A[i + 2] + w * ad[ao + 2];
  for (let c = 0; c < 3; c++) toeGoal[o + c] = T[i + c] + td[ao + c];
  if (wt > 0 && w < 1) { // a planted toe holds the ankle at foot length from it
    const tx = toeGoal[o], ty = toeGoal[o + 1], tz = toeGoal[o + 2];
    const d = len(x - tx, y - ty, z - tz) || 1;
    const m = wt * (1 - w);
    x += m * (tx + ((x - tx) * footLen) / d - x);
    y += m * (ty + ((y - ty) * footLen) / d - y);
    z += m * (tz + ((z - tz) * footLen) / d - z);
  }
  out[o] = x; out[o + 1] = Math.max(floorT, y); out[o + 2] = z;
}

/**
 * How far (cm, 0..half a leg) the hips must come down, vertically, for the ankle at slot s to reach its target
 * (target[o..]) within `reach` x legLen, and never less than the leg's own extension in the pose.
 */
export function dropNeeded(p: LegPaths, s: number, target: ArrayLike<number>, o: number, legLen: number, reach: number): number {
  const { U, A } = p, i = s * 3;
  const R = reach * legLen, cap = 0.5 * legLen;
  const dx = target[o] - U[i], dy = target[o + 1] - U[i + 1], dz = target[o + 2] - U[i + 2];
  const own = len(A[i] - U[i], A[i + 1] - U[i + 1], A[i + 2] - U[i + 2]);
  const Rf = Math.max(R, Math.min(own, legLen));
  if (dx * dx + dy * dy + dz * dz <= Rf * Rf) return 0;
  const h = -dy - Math.sqrt(Math.max(0, Rf * Rf - dx * dx - dz * dz));
  return Math.min(cap, Math.max(0, h));
}

/** Scratch of {@link solveLegFrame}. */
export interface LegSolveScratch { leg: ReturnType<typeof twoBoneLeg>; gf: Float64Array; v: Float64Array; t: Float64Array; hw: Float64Array }
/** A {@link LegSolveScratch}. */
export function legSolveScratch(): LegSolveScratch {
  return { leg: twoBoneLeg(), gf: new Float64Array(4), v: new Float64Array(3), t: new Float64Array(3), hw: new Float64Array(3) };
}

/**
 * Step 4 of one leg at one frame: two-bone IK of the leg at slot s of `p` (hips lowered by h) onto the ankle
 * target (target[o..]); the foot keeps its world rotation, turned towards a planted toe (weight wt, goal
 * toeGoal[o..], correction td[o..]) and lifted off the floor if needed. Writes the thigh's, shin's and foot's
 * local rotations into outRot at row r (`rot`'s row r is the frame's input); a leg whose targets are its own
 * pose (within 1e-4 cm) and above the floor is left as it was.
 */
export function solveLegFrame(sc: LegSolveScratch, L: Leg, p: LegPaths, s: number, h: number, target: ArrayLike<number>, toeGoal: ArrayLike<number>,
  td: ArrayLike<number>, o: number, wt: number, hinge: ArrayLike<number>, floorT: number, off: ArrayLike<number>,
  rot: ArrayLike<number>, r: number, outRot: Float32Array): void {
  const { U, K, A, T } = p, i = s * 3, s4 = s * 4;
  const { leg, gf, v, t } = sc;
  const moved = len(target[o] - A[i], target[o + 1] - A[i + 1], target[o + 2] - A[i + 2]);
  const toeMoved = wt > 0 && len(td[o], td[o + 1], td[o + 2]) > SAME;
  if (h === 0 && moved <= SAME && !toeMoved && T[i + 1] >= floorT) return;
  for (let c = 0; c < 3; c++) {
    const dy = c === 1 ? h : 0;
    leg.hip[c] = U[i + c] - dy; leg.knee[c] = K[i + c] - dy; leg.ankle[c] = A[i + c] - dy;
  }
  for (let c = 0; c < 4; c++) { leg.thigh[c] = p.Gt[s4 + c]; leg.shin[c] = p.Gk[s4 + c]; gf[c] = p.Gf[s4 + c]; }
  addRotated(leg.hinge, 0, ZERO3, 0, leg.thigh, 0, hinge, 0); // the hinge reference in world space
  solveTwoBone(leg, target[o], target[o + 1], target[o + 2]);
  // The foot keeps its world rotation, turned towards a pinned toe and lifted off the floor if needed.
  v[0] = T[i] - A[i]; v[1] = T[i + 1] - A[i + 1]; v[2] = T[i + 2] - A[i + 2];
  if (wt > 0) {
    for (let c = 0; c < 3; c++) t[c] = (1 - wt) * (leg.ankle[c] + v[c]) + wt * toeGoal[o + c] - leg.ankle[c];
    turnTowards(gf, v[0], v[1], v[2], t[0], t[1], t[2]);
  }
  addRotated(t, 0, ZERO3, 0, gf, 0, off, L.toe * 3); // ankle -> toe now
  const below = floorT - (leg.ankle[1] + t[1]);
  if (below > 0) {
    const tl = len(t[0], t[1], t[2]), wy = Math.max(-tl, floorT - leg.ankle[1]);
    const hz = len(t[0], t[2]), sc2 = hz > 1e-9 ? Math.sqrt(tl * tl - wy * wy) / hz : 0;
    turnTowards(gf, t[0], t[1], t[2], t[0] * sc2, wy, t[2] * sc2);
  }
  // Locals: thigh under the (unchanged) hips, shin under the thigh, foot under the shin.
  mulInto(outRot, r + L.up * 4, rot, r, leg.thigh, 0, true);
  mulInto(outRot, r + L.knee * 4, leg.thigh, 0, leg.shin, 0, true);
  mulInto(outRot, r + L.foot * 4, leg.shin, 0, gf, 0, true);
}

/**
 * The output `motion` with its legs cleaned up against the source's contacts (see the module notes).
 * @param motion a canonical (22-joint) retarget result on the target skeleton, without per-frame translations
 * @param contacts {@link sourceFootContacts} of the source it was retargeted from (same frame count)
 * @returns a new motion on the same skeleton: new rotations for the legs, new root heights
 * @throws Error when the frame counts differ or the motion is not canonical
 */
export function cleanFeet(motion: Motion, contacts: SourceFootContacts, options: CleanFeetOptions = {}): Motion {
  const o = checkCleanFeetOptions(options, 'cleanFeet');
  const F = motion.frameCount, sk = motion.skeleton, J = sk.parents.length;
  if (J !== CANONICAL_JOINTS.length) throw new Error(`cleanFeet: needs a canonical (22-joint) motion, got ${J} joints`);
  if (contacts.frameCount !== F || contacts.contacts.length !== F * 4) {
    throw new Error(`cleanFeet: the source's contacts have ${contacts.frameCount} frames, the motion has ${F}`);
  }
  if (motion.translations) throw new Error('cleanFeet: the motion has per-frame joint translations; canonical motions have none');
  const k = hipHeight(sk) / contacts.hipHeight;
  if (!(k > 0 && Number.isFinite(k))) throw new Error('cleanFeet: a skeleton has no positive hip height');
  const floorT = contacts.floor * k;
  const { blend, smooth, pathSmooth } = cleanFeetFrames(o, motion.fps);
  const rot = motion.rotations, root = motion.rootPositions, off = sk.offsets;

  const legs = LEGS.map((L) => {
    const p = legPaths(F);
    const acc = new Float64Array(3);
    for (let f = 0; f < F; f++) { legFk(L, off, rot, f * J * 4, root, f * 3, p, f); addHingeNormal(p, f, acc); }
    // 2. The floor lift of the leg's own path, and 1. the pins.
    const deficit = new Float64Array(F);
    for (let f = 0; f < F; f++) deficit[f] = floorDeficit(p, f, floorT);
    const lift = envelope(deficit, smooth);
    const ankle = pins(contacts, L.footCol, p.A, k, floorT, o.slide, blend, pathSmooth);
    const toe = pins(contacts, L.toeCol, p.T, k, floorT, o.slide, blend, pathSmooth);
    const { legLen, footLen } = legLengths(L, off);
    const target = new Float64Array(F * 3), toeGoal = new Float64Array(F * 3);
    for (let f = 0; f < F; f++) {
      ankleTarget(p, f, ankle.weight[f], ankle.delta, lift[f], toe.weight[f], toe.delta, f * 3, footLen, floorT, target, toeGoal, f * 3);
    }
    // The knee's hinge in the thigh's frame: the mean over the clip of the leg plane's normal.
    return { L, p, target, toe, toeGoal, legLen, hinge: hingeAxis(acc) };
  });

  // 3. The hips' drop: enough for both legs to reach within `reach` of their length.
  const need = new Float64Array(F);
  for (const g of legs) for (let f = 0; f < F; f++) need[f] = Math.max(need[f], dropNeeded(g.p, f, g.target, f * 3, g.legLen, o.reach));
  const drop = envelope(need, smooth);

  // 4. IK, frame by frame.
  const outRot = new Float32Array(rot), outRoot = new Float32Array(root.subarray(0, F * 3)); // copies (not .from: slow in V8)
  const sc = legSolveScratch();
  for (let f = 0; f < F; f++) {
    const h = drop[f], i = f * 3, r = f * J * 4;
    outRoot[i + 1] = root[i + 1] - h;
    for (const g of legs) {
      solveLegFrame(sc, g.L, g.p, f, h, g.target, g.toeGoal, g.toe.delta, i, g.toe.weight[f], g.hinge, floorT, off, rot, r, outRot);
    }
  }
  return { ...motion, rotations: outRot, rootPositions: outRoot };
}

/**
 * The options with their defaults, checked.
 * @throws Error naming the option (and `who`) when one is not a finite number >= 0
 */
export function checkCleanFeetOptions(options: CleanFeetOptions, who: string): Required<CleanFeetOptions> {
  const o = { ...CLEAN_FEET_DEFAULTS, ...options };
  for (const name of Object.keys(CLEAN_FEET_DEFAULTS) as (keyof CleanFeetOptions)[]) {
    const v = o[name];
    if (typeof v !== 'number' || !Number.isFinite(v) || v < 0) throw new Error(`${who}: option ${name} must be a number >= 0, got ${String(v)}`);
  }
  return o;
}

/** The options' durations in frames at `fps` (30 when not positive): pin blend, envelope radius, pin path smoothing. */
export function cleanFeetFrames(o: Required<CleanFeetOptions>, fps: number): { blend: number; smooth: number; pathSmooth: number } {
  const r = fps > 0 ? fps : 30;
  return { blend: Math.round(o.blendSeconds * r), smooth: Math.round(o.smoothSeconds * r), pathSmooth: Math.round(o.pathSmoothSeconds * r) };
}
