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
const LEGS = [
  { up: idx('LeftUpLeg'), knee: idx('LeftLeg'), foot: idx('LeftFoot'), toe: idx('LeftToeBase'), footCol: 0, toeCol: 1 },
  { up: idx('RightUpLeg'), knee: idx('RightLeg'), foot: idx('RightFoot'), toe: idx('RightToeBase'), footCol: 2, toeCol: 3 },
];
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
 * Zero stays zero away from any non-zero value.
 */
export function envelope(x: Float64Array, r: number): Float64Array {
  if (r < 1 || !x.some((v) => v > 0)) return x.slice();
  const a = Math.floor(r / 2), b = r - a;
  const m = maxFilter(x, r);
  return boxBlur(a > 0 ? boxBlur(m, a) : m, b);
}

const smoothstep = (x: number) => (x <= 0 ? 0 : x >= 1 ? 1 : x * x * (3 - 2 * x));

/**
 * The pins of one joint as corrections of its own path: for each frame the weight W (0..1) of the pins and
 * their weighted mean correction `[F, 3]` (pin - own position; valid where W > 0). Inside a contact interval
 * [a, b] the pin is (own x, z at a + slide k (source x, z - source x, z at a), max(floor, k source y)); in the
 * blend frames before a and after b the correction of a, or of b, fades with a smoothstep, so the joint joins
 * and leaves its pin without a jump. `own` is the output's joint path `[F, 3]`; `col` the contact column.
 */
function pins(src: SourceFootContacts, col: number, own: Float64Array, k: number, floorT: number, slide: number, blend: number, smooth: number):
  { weight: Float64Array; delta: Float64Array } {
  const F = src.frameCount, c = src.contacts, S = src.feet;
  const sum = new Float64Array(F), delta = new Float64Array(F * 3);
  const add = (t: number, w: number, d: ArrayLike<number>) => {
    sum[t] += w; delta[t * 3] += w * d[0]; delta[t * 3 + 1] += w * d[1]; delta[t * 3 + 2] += w * d[2];
  };
  const d = new Float64Array(3), first = new Float64Array(3);
  for (let a = 0; a < F; a++) {
    if (!c[a * 4 + col] || (a > 0 && c[(a - 1) * 4 + col])) continue;
    let b = a;
    while (b + 1 < F && c[(b + 1) * 4 + col]) b++;
    // The pin's horizontal path: the source's own (smoothed) steps times slide x k, as the copy scales them.
    // The source's path over the interval, box-smoothed (radius `smooth`, symmetric, shrinking to 0 at the
    // interval's ends) so the capture's jitter does not become the pin's.
    const n = b - a + 1;
    const sm = new Float64Array(n * 3);
    for (let t = 0; t < n; t++) {
      const r = Math.min(smooth, t, n - 1 - t); // symmetric, shrinking at the ends: no lag where the pin lets go
      const lo = t - r, hi = t + r;
      for (let u = lo; u <= hi; u++) for (let i = 0; i < 3; i++) sm[t * 3 + i] += S[((a + u) * 4 + col) * 3 + i];
      for (let i = 0; i < 3; i++) sm[t * 3 + i] /= hi - lo + 1;
    }
    let px = own[a * 3], pz = own[a * 3 + 2];
    for (let t = a; t <= b; t++) {
      const s = (t - a) * 3;
      if (t > a) {
        const sx = sm[s] - sm[s - 3], sz = sm[s + 2] - sm[s - 1];
        const g = slide * k;
        px += g * sx; pz += g * sz;
      }
      d[0] = px - own[t * 3];
      d[1] = Math.max(floorT, k * sm[s + 1]) - own[t * 3 + 1];
      d[2] = pz - own[t * 3 + 2];
      if (t === a) first.set(d);
      add(t, 1, d);
    }
    for (let n = 1; n <= blend; n++) {
      const w = smoothstep(1 - n / (blend + 1));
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
 * The output `motion` with its legs cleaned up against the source's contacts (see the module notes).
 * @param motion a canonical (22-joint) retarget result on the target skeleton, without per-frame translations
 * @param contacts {@link sourceFootContacts} of the source it was retargeted from (same frame count)
 * @returns a new motion on the same skeleton: new rotations for the legs, new root heights
 * @throws Error when the frame counts differ or the motion is not canonical
 */
export function cleanFeet(motion: Motion, contacts: SourceFootContacts, options: CleanFeetOptions = {}): Motion {
  const o = { ...CLEAN_FEET_DEFAULTS, ...options };
  const F = motion.frameCount, sk = motion.skeleton, J = sk.parents.length;
  if (J !== CANONICAL_JOINTS.length) throw new Error(`cleanFeet: needs a canonical (22-joint) motion, got ${J} joints`);
  if (contacts.frameCount !== F || contacts.contacts.length !== F * 4) {
    throw new Error(`cleanFeet: the source's contacts have ${contacts.frameCount} frames, the motion has ${F}`);
  }
  if (motion.translations) throw new Error('cleanFeet: the motion has per-frame joint translations; canonical motions have none');
  for (const [name, v] of Object.entries(o)) if (!Number.isFinite(v) || v < 0) throw new Error(`cleanFeet: option ${name} must be a number >= 0, got ${v}`);
  const k = hipHeight(sk) / contacts.hipHeight;
  if (!(k > 0 && Number.isFinite(k))) throw new Error('cleanFeet: a skeleton has no positive hip height');
  const floorT = contacts.floor * k;
  const fps = motion.fps > 0 ? motion.fps : 30;
  const blend = Math.round(o.blendSeconds * fps), smooth = Math.round(o.smoothSeconds * fps);
  const pathSmooth = Math.round(o.pathSmoothSeconds * fps);
  const rot = motion.rotations, root = motion.rootPositions, off = sk.offsets;

  // The legs' world positions and rotations in float64: hip (U), knee (K), ankle (A), toe (T); thigh, shin, foot.
  const legs = LEGS.map((L) => {
    const U = new Float64Array(F * 3), K = new Float64Array(F * 3), A = new Float64Array(F * 3), T = new Float64Array(F * 3);
    const Gt = new Float64Array(F * 4), Gk = new Float64Array(F * 4), Gf = new Float64Array(F * 4);
    for (let f = 0; f < F; f++) {
      const r = f * J * 4;
      addRotated(U, f * 3, root, f * 3, rot, r, off, L.up * 3);
      mulInto(Gt, f * 4, rot, r, rot, r + L.up * 4);
      addRotated(K, f * 3, U, f * 3, Gt, f * 4, off, L.knee * 3);
      mulInto(Gk, f * 4, Gt, f * 4, rot, r + L.knee * 4);
      addRotated(A, f * 3, K, f * 3, Gk, f * 4, off, L.foot * 3);
      mulInto(Gf, f * 4, Gk, f * 4, rot, r + L.foot * 4);
      addRotated(T, f * 3, A, f * 3, Gf, f * 4, off, L.toe * 3);
    }
    // 2. The floor lift of the leg's own path, and 1. the pins.
    const deficit = new Float64Array(F);
    for (let f = 0; f < F; f++) deficit[f] = Math.max(0, floorT - A[f * 3 + 1], floorT - T[f * 3 + 1]);
    const lift = envelope(deficit, smooth);
    const ankle = pins(contacts, L.footCol, A, k, floorT, o.slide, blend, pathSmooth);
    const toe = pins(contacts, L.toeCol, T, k, floorT, o.slide, blend, pathSmooth);
    const footLen = len(off[L.toe * 3], off[L.toe * 3 + 1], off[L.toe * 3 + 2]);
    const target = new Float64Array(F * 3), toeGoal = new Float64Array(F * 3);
    for (let f = 0; f < F; f++) {
      const w = ankle.weight[f], i = f * 3;
      // The lift fades where the pins take over (they are on or above the floor themselves).
      let x = A[i] + w * ankle.delta[i];
      let y = A[i + 1] + (1 - w) * lift[f] + w * ankle.delta[i + 1];
      let z = A[i + 2] + w * ankle.delta[i + 2];
      const wt = toe.weight[f];
      for (let c = 0; c < 3; c++) toeGoal[i + c] = T[i + c] + toe.delta[i + c];
      if (wt > 0 && w < 1) { // a planted toe holds the ankle at foot length from it
        const tx = toeGoal[i], ty = toeGoal[i + 1], tz = toeGoal[i + 2];
        const d = len(x - tx, y - ty, z - tz) || 1;
        const m = wt * (1 - w);
        x += m * (tx + ((x - tx) * footLen) / d - x);
        y += m * (ty + ((y - ty) * footLen) / d - y);
        z += m * (tz + ((z - tz) * footLen) / d - z);
      }
      target[i] = x; target[i + 1] = Math.max(floorT, y); target[i + 2] = z;
    }
    // The knee's hinge in the thigh's frame, from the pose itself: the mean of the thigh x shin normal over
    // the clip (bent frames weigh most), so the side a knee flexes to is the side it flexes to most of the time.
    let hx = 0, hy = 0, hz = 0;
    for (let f = 0; f < F; f++) {
      const i = f * 3, q4 = f * 4;
      const ux = K[i] - U[i], uy = K[i + 1] - U[i + 1], uz = K[i + 2] - U[i + 2];
      const sx = A[i] - K[i], sy = A[i + 1] - K[i + 1], sz = A[i + 2] - K[i + 2];
      const nx = uy * sz - uz * sy, ny = uz * sx - ux * sz, nz = ux * sy - uy * sx;
      // rotate n by inv(thigh)
      const w = Gt[q4], x = -Gt[q4 + 1], y = -Gt[q4 + 2], z = -Gt[q4 + 3];
      const tx = 2 * (y * nz - z * ny), ty = 2 * (z * nx - x * nz), tz = 2 * (x * ny - y * nx);
      hx += nx + w * tx + (y * tz - z * ty); hy += ny + w * ty + (z * tx - x * tz); hz += nz + w * tz + (x * ty - y * tx);
    }
    const hn = len(hx, hy, hz);
    const hinge = hn > 0 ? [hx / hn, hy / hn, hz / hn] : [1, 0, 0];
    const legLen = len(off[L.knee * 3], off[L.knee * 3 + 1], off[L.knee * 3 + 2])
      + len(off[L.foot * 3], off[L.foot * 3 + 1], off[L.foot * 3 + 2]);
    return { L, U, K, A, T, Gt, Gk, Gf, target, toe, toeGoal, legLen, hinge };
  });

  // 3. The hips' drop: enough for both legs to reach within `reach` of their length.
  const need = new Float64Array(F);
  for (const g of legs) {
    const { target, U, A, legLen } = g;
    const R = o.reach * legLen, cap = 0.5 * legLen;
    for (let f = 0; f < F; f++) {
      const i = f * 3;
      const dx = target[i] - U[i], dy = target[i + 1] - U[i + 1], dz = target[i + 2] - U[i + 2];
      // Never less than the leg's own extension in the pose: the hips come down for what the clean-up asks.
      const own = len(A[i] - U[i], A[i + 1] - U[i + 1], A[i + 2] - U[i + 2]);
      const Rf = Math.max(R, Math.min(own, legLen));
      if (dx * dx + dy * dy + dz * dz <= Rf * Rf) continue;
      const h = -dy - Math.sqrt(Math.max(0, Rf * Rf - dx * dx - dz * dz));
      need[f] = Math.max(need[f], Math.min(cap, Math.max(0, h)));
    }
  }
  const drop = envelope(need, smooth);

  // 4. IK, frame by frame.
  const outRot = new Float32Array(rot), outRoot = new Float32Array(root.subarray(0, F * 3)); // copies (not .from: slow in V8)
  const leg = twoBoneLeg();
  const gf = new Float64Array(4), v = new Float64Array(3), t = new Float64Array(3);
  for (let f = 0; f < F; f++) {
    const h = drop[f], i = f * 3, r = f * J * 4;
    outRoot[i + 1] = root[i + 1] - h;
    for (let side = 0; side < 2; side++) {
      const g = legs[side];
      const { L, U, K, A, T, target, toe, toeGoal } = g;
      const moved = len(target[i] - A[i], target[i + 1] - A[i + 1], target[i + 2] - A[i + 2]);
      const toeMoved = toe.weight[f] > 0 && len(toe.delta[i], toe.delta[i + 1], toe.delta[i + 2]) > SAME;
      if (h === 0 && moved <= SAME && !toeMoved && T[i + 1] >= floorT) continue;
      for (let c = 0; c < 3; c++) {
        const dy = c === 1 ? h : 0;
        leg.hip[c] = U[i + c] - dy; leg.knee[c] = K[i + c] - dy; leg.ankle[c] = A[i + c] - dy;
      }
      for (let c = 0; c < 4; c++) { leg.thigh[c] = g.Gt[f * 4 + c]; leg.shin[c] = g.Gk[f * 4 + c]; gf[c] = g.Gf[f * 4 + c]; }
      addRotated(leg.hinge, 0, ZERO3, 0, leg.thigh, 0, g.hinge, 0); // the hinge reference in world space
      solveTwoBone(leg, target[i], target[i + 1], target[i + 2]);
      // The foot keeps its world rotation, turned towards a pinned toe and lifted off the floor if needed.
      v[0] = T[i] - A[i]; v[1] = T[i + 1] - A[i + 1]; v[2] = T[i + 2] - A[i + 2];
      const wt = toe.weight[f];
      if (wt > 0) {
        for (let c = 0; c < 3; c++) t[c] = (1 - wt) * (leg.ankle[c] + v[c]) + wt * toeGoal[i + c] - leg.ankle[c];
        turnTowards(gf, v[0], v[1], v[2], t[0], t[1], t[2]);
      }
      addRotated(t, 0, ZERO3, 0, gf, 0, off, L.toe * 3); // ankle -> toe now
      const below = floorT - (leg.ankle[1] + t[1]);
      if (below > 0) {
        const tl = len(t[0], t[1], t[2]), wy = Math.max(-tl, floorT - leg.ankle[1]);
        const hz = len(t[0], t[2]), s = hz > 1e-9 ? Math.sqrt(tl * tl - wy * wy) / hz : 0;
        turnTowards(gf, t[0], t[1], t[2], t[0] * s, wy, t[2] * s);
      }
      // Locals: thigh under the (unchanged) hips, shin under the thigh, foot under the shin.
      mulInto(outRot, r + L.up * 4, rot, r, leg.thigh, 0, true);
      mulInto(outRot, r + L.knee * 4, leg.thigh, 0, leg.shin, 0, true);
      mulInto(outRot, r + L.foot * 4, leg.shin, 0, gf, 0, true);
    }
  }
  return { ...motion, rotations: outRot, rootPositions: outRoot };
}
