/**
 * Evaluation metrics of the project's protocol (docs/ARCHITECTURE.md, "Evaluation protocol"), defined once in docs/ARCHITECTURE.md ("Metric definitions");
 * training/metrics.py computes the same numbers. Positions are `[F, J, 3]` world positions in cm.
 */
import {
  BELOW_FLOOR_TOLERANCE_CM, CANONICAL_JOINTS, CONTACT_HEIGHT, CONTACT_SPEED, FLOOR_PERCENTILE, FOOT_JOINT_INDEX, FOOT_JOINT_NAMES,
  SHORT_MIN_TAIL, SHORT_WINDOW,
} from '../contract.js';

function checkSame(a: Float32Array, b: Float32Array, what: string): void {
  if (a.length !== b.length) throw new Error(`${what}: arrays differ in length (${a.length} vs ${b.length})`);
}

/** MSE_h over frames [start, end): pred aligned so its root at `start` matches ref's. */
function mseRange(pred: Float32Array, ref: Float32Array, J: number, H: number, start: number, end: number): number {
  const dx = ref[start * J * 3] - pred[start * J * 3];
  const dy = ref[start * J * 3 + 1] - pred[start * J * 3 + 1];
  const dz = ref[start * J * 3 + 2] - pred[start * J * 3 + 2];
  let s = 0;
  for (let f = start; f < end; f++) {
    for (let j = 0; j < J; j++) {
      const o = (f * J + j) * 3;
      s += (pred[o] + dx - ref[o]) ** 2 + (pred[o + 1] + dy - ref[o + 1]) ** 2 + (pred[o + 2] + dz - ref[o + 2]) ** 2;
    }
  }
  return s / ((end - start) * J * H);
}

/** The paper's MSE_h on the whole clip ("long"). */
export function mseHLong(pred: Float32Array, ref: Float32Array, J: number, H: number): number {
  checkSame(pred, ref, 'mseHLong');
  const F = pred.length / (J * 3);
  return mseRange(pred, ref, J, H, 0, F);
}

/** Window bounds of the "short" protocol. */
export function shortWindows(F: number, size = SHORT_WINDOW): [number, number][] {
  if (F <= size) return [[0, F]];
  const out: [number, number][] = [];
  for (let s = 0; s < F; s += size) {
    const e = Math.min(F, s + size);
    if (e - s === size || e - s >= SHORT_MIN_TAIL) out.push([s, e]);
  }
  return out;
}

/** The paper's MSE_h on SHORT_WINDOW-frame windows ("short"), each aligned at its first frame; mean over windows. */
export function mseHShort(pred: Float32Array, ref: Float32Array, J: number, H: number, size = SHORT_WINDOW): number {
  checkSame(pred, ref, 'mseHShort');
  const wins = shortWindows(pred.length / (J * 3), size);
  return wins.reduce((s, [a, b]) => s + mseRange(pred, ref, J, H, a, b), 0) / wins.length;
}

function speedAt(p: Float32Array, J: number, F: number, j: number, f: number, fps: number, horizontal: boolean): number {
  if (F < 2) return 0;
  const a = Math.max(0, f - 1), b = Math.min(F - 1, f + 1);
  const oa = (a * J + j) * 3, ob = (b * J + j) * 3;
  const dx = p[ob] - p[oa], dy = horizontal ? 0 : p[ob + 1] - p[oa + 1], dz = p[ob + 2] - p[oa + 2];
  return (Math.sqrt(dx * dx + dy * dy + dz * dz) * fps) / (b - a); // not Math.hypot: slow in V8 loops
}

/**
 * The q-quantile of `values` as the element of rank floor(q (n - 1)) of the sorted values (the same element a
 * sort gives), by quickselect in O(n); `values` is reordered (pass a scratch copy).
 */
function selectRank(values: Float32Array | Float64Array, q: number): number {
  const n = values.length;
  const k = Math.min(n - 1, Math.max(0, Math.floor(q * (n - 1))));
  let lo = 0, hi = n - 1;
  while (hi > lo) {
    // Median of three as the pivot; Hoare partition.
    const mid = (lo + hi) >> 1;
    const a = values[lo], b = values[mid], c = values[hi];
    const pivot = a < b ? (b < c ? b : a < c ? c : a) : a < c ? a : b < c ? c : b;
    let i = lo, j = hi;
    while (i <= j) {
      while (values[i] < pivot) i++;
      while (values[j] > pivot) j--;
      if (i <= j) { const t = values[i]; values[i] = values[j]; values[j] = t; i++; j--; }
    }
    if (k <= j) hi = j;
    else if (k >= i) lo = i;
    else return values[k];
  }
  return values[k];
}

/**
 * The contact rule of one joint at one frame: its speed (cm/s, 3D) below {@link CONTACT_SPEED} heights per second
 * and its height above its floor (cm) below {@link CONTACT_HEIGHT} heights; `H` the character's height (cm).
 */
export function isContact(speedCmPerS: number, aboveFloorCm: number, H: number): boolean {
  return speedCmPerS / H < CONTACT_SPEED && aboveFloorCm < CONTACT_HEIGHT * H;
}

/** Foot contacts `[F, 4]` (LeftFoot, LeftToeBase, RightFoot, RightToeBase) of a clip of the canonical joints. */
export function footContacts(positions: Float32Array, H: number, fps: number, J = CANONICAL_JOINTS.length): Uint8Array {
  return contactsAt(positions, J, FOOT_JOINT_INDEX, H, fps);
}

/**
 * {@link footContacts} of the joints `joints` (LeftFoot, LeftToeBase, RightFoot, RightToeBase, in that order) of
 * positions `[F, J, 3]`: the library calls it on `[F, 4, 3]` foot paths with joints 0..3.
 */
export function contactsAt(positions: Float32Array, J: number, joints: readonly number[], H: number, fps: number): Uint8Array {
  const F = positions.length / (J * 3);
  const out = new Uint8Array(F * 4);
  const ys = new Float32Array(F), scratch = new Float32Array(F);
  for (let k = 0; k < 4; k++) {
    const j = joints[k];
    for (let f = 0; f < F; f++) ys[f] = positions[(f * J + j) * 3 + 1];
    scratch.set(ys);
    const floor = F ? selectRank(scratch, FLOOR_PERCENTILE) : 0;
    for (let f = 0; f < F; f++) out[f * 4 + k] = isContact(speedAt(positions, J, F, j, f, fps, false), ys[f] - floor, H) ? 1 : 0;
  }
  return out;
}

/** Mean horizontal speed (cm/s) of the target's foot joints over the given contact frames; NaN-free (0 when none). */
export function footSkate(positions: Float32Array, contacts: Uint8Array, fps: number, J = CANONICAL_JOINTS.length): { cmPerS: number; contactFrames: number } {
  const F = positions.length / (J * 3);
  let s = 0, n = 0;
  FOOT_JOINT_NAMES.forEach((name, k) => {
    const j = CANONICAL_JOINTS.indexOf(name);
    for (let f = 0; f < F; f++) {
      if (!contacts[f * 4 + k]) continue;
      s += speedAt(positions, J, F, j, f, fps, true);
      n++;
    }
  });
  return { cmPerS: n ? s / n : 0, contactFrames: n };
}

/** Root-mean-square position error divided by H. */
export function rmsError(a: Float32Array, b: Float32Array, H: number): number {
  checkSame(a, b, 'rmsError');
  let s = 0;
  for (let i = 0; i < a.length; i++) s += (a[i] - b[i]) ** 2;
  return Math.sqrt(s / (a.length / 3)) / H;
}

/** Mean acceleration magnitude of all joints divided by H, in heights per second squared. */
export function meanAcceleration(positions: Float32Array, H: number, fps: number, J = CANONICAL_JOINTS.length): number {
  const F = positions.length / (J * 3);
  if (F < 3) return 0;
  let s = 0;
  for (let f = 1; f < F - 1; f++) {
    for (let j = 0; j < J; j++) {
      const o = (f * J + j) * 3, m = o - J * 3, p = o + J * 3;
      s += Math.hypot(positions[p] - 2 * positions[o] + positions[m], positions[p + 1] - 2 * positions[o + 1] + positions[m + 1],
        positions[p + 2] - 2 * positions[o + 2] + positions[m + 2]);
    }
  }
  return (s * fps * fps) / ((F - 2) * J * H);
}

/** Smoothness: the output's mean acceleration over the source's, each height-normalised (1 = as smooth). */
export function smoothnessRatio(out: Float32Array, outH: number, src: Float32Array, srcH: number, fps: number, J = CANONICAL_JOINTS.length): number {
  const base = meanAcceleration(src, srcH, fps, J);
  return base > 0 ? meanAcceleration(out, outH, fps, J) / base : 0;
}

/** Per frame, the y (cm) of the lowest of the four foot and toe joints: `[F]`. */
function lowestFootY(positions: Float32Array, J: number, joints: readonly number[] = FOOT_JOINT_INDEX): Float64Array {
  const F = positions.length / (J * 3);
  const out = new Float64Array(F);
  const [a, b, c, d] = joints;
  for (let f = 0; f < F; f++) {
    const o = f * J * 3 + 1;
    out[f] = Math.min(positions[o + a * 3], positions[o + b * 3], positions[o + c * 3], positions[o + d * 3]);
  }
  return out;
}

/**
 * The floor of a clip (cm): the {@link FLOOR_PERCENTILE} percentile over frames of the lowest foot or toe joint's
 * y (the same percentile rule {@link footContacts} uses per joint). 0 for an empty clip.
 * @param positions world positions `[F, 22, 3]`, cm
 */
export function floorHeight(positions: Float32Array, J = CANONICAL_JOINTS.length): number {
  return floorAt(positions, J, FOOT_JOINT_INDEX);
}

/** {@link floorHeight} of the four foot joints `joints` of positions `[F, J, 3]` (see {@link contactsAt}). */
export function floorAt(positions: Float32Array, J: number, joints: readonly number[]): number {
  const low = lowestFootY(positions, J, joints);
  return low.length ? selectRank(low, FLOOR_PERCENTILE) : 0;
}

/**
 * The target's floor (cm): the source's {@link floorHeight} times the hip-height ratio
 * `hipHeight(target) / hipHeight(source)`, which is where the copy retarget puts the source's floor.
 */
export function targetFloor(sourcePositions: Float32Array, hipRatio: number, J = CANONICAL_JOINTS.length): number {
  return floorHeight(sourcePositions, J) * hipRatio;
}

/** The contact metrics of one output (docs/ARCHITECTURE.md, "Metric definitions"). */
export interface ContactMetrics {
  /** Mean over frames of how far (cm) the lowest foot or toe joint is below the target floor (0 when above). */
  footPenetrationCm: number;
  /** The same, the largest over frames (cm). */
  footPenetrationMaxCm: number;
  /** Fraction of the source's (joint, frame) contacts where the output's joint is > 1 cm below the target floor. */
  footBelowFloorFrac: number;
  /**
   * Mean |y - floor| (cm) of the output's contacting joints over the source's contacts, minus the source's own
   * mean |y - floor| over the same contacts times the hip-height ratio (0 = as close to the floor as the source).
   */
  contactHeightErrCm: number;
  /** The source's (joint, frame) contact pairs counted (0: the last two metrics are 0). */
  contactFrames: number;
}

/**
 * Foot penetration, below-floor fraction and contact height error of a retarget's output.
 * @param out the output's world positions `[F, 22, 3]` on the target (cm)
 * @param source the source's world positions `[F, 22, 3]` (cm)
 * @param contacts the source's contacts `[F, 4]` ({@link footContacts})
 * @param hipRatio `hipHeight(target) / hipHeight(source)`
 */
export function contactMetrics(out: Float32Array, source: Float32Array, contacts: Uint8Array, hipRatio: number, J = CANONICAL_JOINTS.length): ContactMetrics {
  checkSame(out, source, 'contactMetrics');
  const F = out.length / (J * 3);
  if (contacts.length !== F * 4) throw new Error(`contactMetrics: contacts has ${contacts.length / 4} frames, the positions ${F}`);
  const floorS = floorHeight(source, J);
  const floorT = floorS * hipRatio;
  const low = lowestFootY(out, J);
  let pen = 0, penMax = 0;
  for (let f = 0; f < F; f++) {
    const d = Math.max(0, floorT - low[f]);
    pen += d;
    penMax = Math.max(penMax, d);
  }
  let n = 0, below = 0, distOut = 0, distSrc = 0;
  FOOT_JOINT_INDEX.forEach((j, k) => {
    for (let f = 0; f < F; f++) {
      if (!contacts[f * 4 + k]) continue;
      const o = (f * J + j) * 3 + 1;
      n++;
      if (out[o] < floorT - BELOW_FLOOR_TOLERANCE_CM) below++;
      distOut += Math.abs(out[o] - floorT);
      distSrc += Math.abs(source[o] - floorS);
    }
  });
  return {
    footPenetrationCm: F ? pen / F : 0,
    footPenetrationMaxCm: penMax,
    footBelowFloorFrac: n ? below / n : 0,
    contactHeightErrCm: n ? (distOut - distSrc * hipRatio) / n : 0,
    contactFrames: n,
  };
}

/** The legs' (hip, knee, ankle) joints: LeftUpLeg, LeftLeg, LeftFoot and RightUpLeg, RightLeg, RightFoot. */
export const LEG_CHAINS = [['LeftUpLeg', 'LeftLeg', 'LeftFoot'], ['RightUpLeg', 'RightLeg', 'RightFoot']] as const;
const LEG_INDEX = LEG_CHAINS.map((c) => c.map((n) => CANONICAL_JOINTS.indexOf(n)));

/**
 * Knee angles `[F, 2]` (left, right) in degrees: the angle at the knee between the thigh (knee -> hip) and the
 * shin (knee -> ankle); 180 = a straight leg.
 */
export function kneeAngles(positions: Float32Array, J = CANONICAL_JOINTS.length): Float64Array {
  const F = positions.length / (J * 3);
  const out = new Float64Array(F * 2);
  for (let f = 0; f < F; f++) {
    LEG_INDEX.forEach(([h, k, a], side) => {
      const oh = (f * J + h) * 3, ok = (f * J + k) * 3, oa = (f * J + a) * 3;
      const ux = positions[oh] - positions[ok], uy = positions[oh + 1] - positions[ok + 1], uz = positions[oh + 2] - positions[ok + 2];
      const vx = positions[oa] - positions[ok], vy = positions[oa + 1] - positions[ok + 1], vz = positions[oa + 2] - positions[ok + 2];
      const cross = Math.hypot(uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx);
      out[f * 2 + side] = (Math.atan2(cross, ux * vx + uy * vy + uz * vz) * 180) / Math.PI;
    });
  }
  return out;
}

/** Knee pop (degrees): the largest frame-to-frame change of either knee's angle ({@link kneeAngles}); 0 below 2 frames. */
export function kneePop(positions: Float32Array, J = CANONICAL_JOINTS.length): number {
  const a = kneeAngles(positions, J);
  let m = 0;
  for (let i = 2; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - a[i - 2]));
  return m;
}
