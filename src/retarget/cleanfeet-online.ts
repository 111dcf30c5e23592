/**
 * The foot clean-up of src/retarget/cleanfeet.ts as a per-frame filter for the stream retargeter
 * (docs/ARCHITECTURE.md, "Streaming", online foot clean-up): fed each source frame as it is pushed and each
 * target frame as the stream makes it, it returns the cleaned target frame `hold` frames later. The same pins,
 * floor lift, hip drop and two-bone IK as the offline clean-up (the per-frame pieces are cleanfeet.ts's own
 * functions); what the offline one takes from the whole clip comes from what has arrived:
 *  - Contacts: the metrics' rule ({@link isContact}) on the source's foot joints, decided once per source frame
 *    when the next one arrives (central difference of the speed, as the metric) or, with no future at all
 *    (hold + lead = 0), at once from the backward difference; each joint's floor is its running 5th percentile.
 *  - Floor: the running 5th percentile ({@link RunningQuantile}) of the source's lowest foot joint over every
 *    source frame so far, times the hip-height ratio k: at the first frame its lowest foot joint, then the
 *    metric's floor of the frames so far (to 0.05 cm), so it converges to the evaluation's floor of the clip.
 *  - Pins: a contact's pin starts where the output joint is at the contact's first frame and follows the
 *    source's path as offline; the path's smoothing window is the offline one where the contacts it needs are
 *    decided, else cut at the newest decided frame (lagging, not shortened, on the past side). A pin fades in
 *    before its contact only over the frames the filter holds (the contact's first target frame must have
 *    arrived), and out after it as offline.
 *  - Lift and hip drop: the offline envelopes, their windows cut at the newest target frame held; the drops
 *    of past frames are the ones used when they were emitted.
 *  - Knee hinge reference: the running sum of the leg plane's normal over the target frames so far.
 * With `hold` >= {@link onlineCleanFeetUsefulHold} frames of target future (and contacts decided ahead) every
 * window is whole and the filter differs from the offline clean-up only by the running floor, contacts and hinge.
 *
 * Memory is fixed (ring buffers sized from the options, the hold and the lead at creation); the work per frame
 * is bounded by the same sizes, whatever the number of frames.
 */
import { isContact } from '../metrics/index.js';
import { FLOOR_PERCENTILE } from '../contract.js';
import { RunningQuantile } from '../math/running-quantile.js';
import { height, hipHeight } from '../skeleton/height.js';
import { CANONICAL_JOINTS } from '../skeleton/canonical.js';
import type { Skeleton } from '../types.js';
import {
  LEGS, ankleTarget, addHingeNormal, checkCleanFeetOptions, cleanFeetFrames, dropNeeded, envelope, fadeWeight, floorDeficit, hingeAxis,
  legFk, legLengths, legPaths, legSolveScratch, pathMean, pinCorrection, solveLegFrame, type CleanFeetOptions,
} from './cleanfeet.js';

const J = CANONICAL_JOINTS.length;

/** One canonical frame: local rotations `[22 * 4]` (the root's global), the root `[3]` cm, and its index. */
export interface FeetFrame {
  rotations: Float32Array;
  root: Float32Array;
  index: number;
}

/** Options of the stream's clean-up: {@link CleanFeetOptions} and the frames it may hold. */
export interface OnlineCleanFeetOptions extends CleanFeetOptions {
  /**
   * Frames the clean-up holds each target frame (its look into the output's future). The stream takes them out
   * of its lookahead (the network gets `lookahead - holdFrames`), so the latency does not grow; more than the
   * lookahead adds the difference to `latencyFrames`. Default min(lookahead, {@link onlineCleanFeetUsefulHold}).
   */
  holdFrames?: number;
}

/** Frames of target future the online clean-up can use at most: a pin's fade-in plus both envelopes' radii (18 at 30 fps with the defaults). */
export function onlineCleanFeetUsefulHold(fps: number, options: CleanFeetOptions = {}): number {
  const { blend, smooth } = cleanFeetFrames(checkCleanFeetOptions(options, 'onlineCleanFeetUsefulHold'), fps);
  return blend + 2 * smooth;
}

/** What {@link createOnlineCleanFeet} needs. */
export interface OnlineCleanFeetConfig {
  /** The source's canonical skeleton (the frames given to `push` as `source`). */
  source: Skeleton;
  /** The target's canonical skeleton (the frames given as `target`). */
  target: Skeleton;
  /** Frames per second of both. */
  fps: number;
  /** Frames each target frame is held before it is cleaned and returned. */
  hold: number;
  /** Source frames pushed before the target frame of the same index (the network's lookahead): source frame m comes with target frame m - lead. */
  lead: number;
  options?: CleanFeetOptions;
}

/** The filter (module comment). */
export interface OnlineCleanFeet {
  /** Source frame m and the target frame m - lead (null while the lead fills); returns cleaned frame m - lead - hold, or null. */
  push(source: { rotations: Float32Array; root: Float32Array }, target: FeetFrame | null): FeetFrame | null;
  /** End of input: the remaining target frames (the stream's own flush), then the frames held; all cleaned, in order. */
  flush(targets: FeetFrame[]): FeetFrame[];
  /** Forget the clip. */
  reset(): void;
  readonly hold: number;
}

/** A contact interval of one column: frames a..b (b = -1 while open), where the source and the output were at a. */
interface Interval { a: number; b: number; srcAx: number; srcAz: number; ownAx: number; ownAz: number; owned: boolean }

/**
 * Create the filter.
 * @throws Error for non-canonical skeletons, a hold or lead that is not an integer >= 0, bad options
 */
export function createOnlineCleanFeet(cfg: OnlineCleanFeetConfig): OnlineCleanFeet {
  const o = checkCleanFeetOptions(cfg.options ?? {}, 'cleanFeet (stream)');
  const { source, target, hold, lead } = cfg;
  for (const [s, what] of [[source, 'source'], [target, 'target']] as const) {
    if (s.parents.length !== J) throw new Error(`cleanFeet (stream): the ${what} must be on the canonical ${J}-joint skeleton, got ${s.parents.length} joints`);
  }
  for (const [v, what] of [[hold, 'hold'], [lead, 'lead']] as const) {
    if (!Number.isInteger(v) || v < 0) throw new RangeError(`cleanFeet (stream): ${what} must be an integer >= 0, got ${v}`);
  }
  const fps = cfg.fps > 0 ? cfg.fps : 30;
  const { blend, smooth, pathSmooth } = cleanFeetFrames(o, fps);
  const Hs = height(source), k = hipHeight(target) / hipHeight(source);
  if (!(Hs > 0 && k > 0 && Number.isFinite(k))) throw new Error('cleanFeet (stream): a skeleton has no positive height or hip height');
  const central = hold + lead >= 1; // a contact waits for the next source frame (the metric's central difference)
  const g = o.slide * k;
  const sOff = source.offsets, tOff = target.offsets;

  // Rings. Source: feet [RS, 4, 3], contacts [RS, 4]; frames back to the oldest fade-out's smoothed path.
  const RS = lead + hold + blend + pathSmooth + 4;
  const feet = new Float64Array(RS * 12), contact = new Uint8Array(RS * 4);
  // Target: the frames, the legs' paths, the drops used; back to the oldest fade-out and envelope window.
  const RT = hold + Math.max(blend, 2 * smooth) + 3;
  const tRot = new Float32Array(RT * J * 4), tRoot = new Float32Array(RT * 3);
  const paths = LEGS.map(() => legPaths(RT));
  const needRing = new Float64Array(RT);
  const lens = LEGS.map((L) => legLengths(L, tOff));
  // Intervals: at most one per two frames of the window in which they matter, plus the open one.
  const CI = Math.ceil((blend + hold + lead + 4) / 2) + 3;
  const intervals: Interval[][] = [0, 1, 2, 3].map(() => Array.from({ length: CI }, () => ({ a: -1, b: -1, srcAx: 0, srcAz: 0, ownAx: 0, ownAz: 0, owned: false })));
  const nIv = new Int32Array(4); // intervals started per column (the ring's write count)
  // The lowest sample never sets the floor once there are two (one glitched frame, as some captures begin with).
  const floorAll = new RunningQuantile(FLOOR_PERCENTILE, undefined, undefined, 1);
  const floorJoint = [0, 1, 2, 3].map(() => new RunningQuantile(FLOOR_PERCENTILE, undefined, undefined, 1));
  const hingeAcc = LEGS.map(() => new Float64Array(3));
  const srcLeg = legPaths(1);

  let nS = 0; // source frames received
  let nT = 0; // target frames received
  let decided = 0; // source frames whose contacts are decided
  let emitted = 0; // target frames returned
  let ended = false;

  // Scratch for one emit.
  const W = 4 * smooth + 1;
  const win = new Float64Array(W);
  const sm = new Float64Array(3), d = new Float64Array(3);
  const pinW = new Float64Array(4), pinD = new Float64Array(12); // per column: weight, correction
  // per leg (offset side * 3): ankle target, toe goal, the ankle's and the toe's pin corrections
  const tgt = new Float64Array(6), toeGoal = new Float64Array(6), aD = new Float64Array(6), tD = new Float64Array(6);
  const sc = legSolveScratch();

  const fs = (u: number) => u % RS, ts = (u: number) => u % RT;

  function decide(u: number, lo: number, hi: number): void {
    const s = fs(u);
    for (let c = 0; c < 4; c++) {
      const a = (fs(lo) * 4 + c) * 3, b = (fs(hi) * 4 + c) * 3;
      const speed = hi > lo ? (Math.sqrt((feet[b] - feet[a]) ** 2 + (feet[b + 1] - feet[a + 1]) ** 2 + (feet[b + 2] - feet[a + 2]) ** 2) * fps) / (hi - lo) : 0;
      const on = isContact(speed, feet[(s * 4 + c) * 3 + 1] - floorJoint[c].value(), Hs);
      contact[s * 4 + c] = on ? 1 : 0;
      const prev = u > 0 && contact[fs(u - 1) * 4 + c] === 1;
      if (on && !prev) {
        const iv = intervals[c][nIv[c]++ % CI];
        iv.a = u; iv.b = -1; iv.srcAx = feet[(s * 4 + c) * 3]; iv.srcAz = feet[(s * 4 + c) * 3 + 2]; iv.owned = false;
        if (u < nT) own(iv, c);
      } else if (!on && prev) {
        intervals[c][(nIv[c] - 1) % CI].b = u - 1;
      }
    }
    decided = u + 1;
  }

  /** The output joint of column c at frame u (a held target frame): [x, y, z] of the leg's ankle or toe path. */
  const ownPath = (c: number) => (c & 1 ? paths[c >> 1].T : paths[c >> 1].A);
  function own(iv: Interval, c: number): void {
    const P = ownPath(c), i = ts(iv.a) * 3;
    iv.ownAx = P[i]; iv.ownAz = P[i + 2]; iv.owned = true;
  }

  function addSource(f: { rotations: Float32Array; root: Float32Array }): void {
    const u = nS++, s = fs(u);
    let low = Infinity;
    for (const L of LEGS) {
      legFk(L, sOff, f.rotations, 0, f.root, 0, srcLeg, 0);
      for (const [c, P] of [[L.footCol, srcLeg.A], [L.toeCol, srcLeg.T]] as const) {
        feet.set(P.subarray(0, 3), (s * 4 + c) * 3);
        floorJoint[c].add(P[1]);
        low = Math.min(low, P[1]);
      }
    }
    floorAll.add(low);
    if (!central) decide(u, Math.max(0, u - 1), u);
    else if (u >= 1) decide(u - 1, Math.max(0, u - 2), u);
  }

  function addTarget(f: FeetFrame): void {
    const u = nT++, s = ts(u);
    if (f.index !== u) throw new Error(`cleanFeet (stream): target frame ${f.index} arrived where frame ${u} was due`);
    tRot.set(f.rotations, s * J * 4);
    tRoot.set(f.root, s * 3);
    LEGS.forEach((L, side) => {
      legFk(L, tOff, tRot, s * J * 4, tRoot, s * 3, paths[side], s);
      addHingeNormal(paths[side], s, hingeAcc[side]);
    });
    for (let c = 0; c < 4; c++) { // an interval that starts here, decided before its target frame came
      for (let q = Math.max(0, nIv[c] - CI); q < nIv[c]; q++) { const iv = intervals[c][q % CI]; if (iv.a === u && !iv.owned) own(iv, c); }
    }
  }

  /** The pins of every column at frame u (weight pinW[c], correction pinD[c*3..]), given the newest target frame hT. */
  function pinsAt(u: number, hT: number, floorT: number): void {
    const dC = decided - 1; // newest frame with decided contacts
    for (let c = 0; c < 4; c++) {
      const P = ownPath(c), i = ts(u) * 3;
      let sum = 0, dx = 0, dy = 0, dz = 0;
      for (let q = Math.max(0, nIv[c] - CI); q < nIv[c]; q++) {
        const iv = intervals[c][q % CI];
        if (iv.a < 0 || !iv.owned) continue;
        const b = iv.b;
        let w = 0;
        if (iv.a <= u && (b < 0 || u <= b)) { // inside: the pin at u
          let lo: number, hi: number;
          const rb = Math.min(pathSmooth, u - iv.a);
          if (b >= 0 && b <= dC) { const r = Math.min(rb, b - u); lo = u - r; hi = u + r; } // the offline window
          else { const rf = Math.min(rb, Math.max(0, dC - u)); lo = u - rb; hi = u + rf; } // cut at the newest contact known
          pathMean(feet, RS, c, lo, hi, sm);
          pinCorrection(d, iv.ownAx, iv.ownAz, iv.srcAx, iv.srcAz, sm, g, k, floorT, P, i);
          w = 1;
        } else if (b >= 0 && u > b && u - b <= blend) { // after: the correction at b fades out
          const sb = fs(b);
          sm[0] = feet[(sb * 4 + c) * 3]; sm[1] = feet[(sb * 4 + c) * 3 + 1]; sm[2] = feet[(sb * 4 + c) * 3 + 2];
          pinCorrection(d, iv.ownAx, iv.ownAz, iv.srcAx, iv.srcAz, sm, g, k, floorT, P, ts(b) * 3);
          w = fadeWeight(u - b, blend);
        } else if (iv.a > u && iv.a - u <= blend && iv.a <= hT) { // before: the correction at a fades in
          const sa = fs(iv.a);
          sm[0] = iv.srcAx; sm[1] = feet[(sa * 4 + c) * 3 + 1]; sm[2] = iv.srcAz;
          pinCorrection(d, iv.ownAx, iv.ownAz, iv.srcAx, iv.srcAz, sm, g, k, floorT, P, ts(iv.a) * 3);
          w = fadeWeight(iv.a - u, blend);
        }
        if (w > 0) { sum += w; dx += w * d[0]; dy += w * d[1]; dz += w * d[2]; }
      }
      pinW[c] = Math.min(1, sum);
      if (sum > 0) { pinD[c * 3] = dx / sum; pinD[c * 3 + 1] = dy / sum; pinD[c * 3 + 2] = dz / sum; }
      else { pinD[c * 3] = 0; pinD[c * 3 + 1] = 0; pinD[c * 3 + 2] = 0; }
    }
  }

  /** The envelope (radius `smooth`) at u of value(v) over frames [u - 2 smooth, min(u + 2 smooth, hT)] (frame u depends on no others). */
  function envelopeAt(u: number, hT: number, value: (v: number) => number): number {
    const lo = Math.max(0, u - 2 * smooth), hi = Math.min(hT, u + 2 * smooth);
    const n = hi - lo + 1;
    const x = n === W ? win : new Float64Array(n);
    for (let v = lo; v <= hi; v++) x[v - lo] = value(v);
    return envelope(x, smooth)[u - lo];
  }

  /** Ankle targets and toe goals of both legs at frame u (into tgt, toeGoal), and the hips' drop they need. */
  function targetsAt(u: number, hT: number, floorT: number): number {
    pinsAt(u, hT, floorT);
    let need = 0;
    LEGS.forEach((L, side) => {
      const p = paths[side];
      const lift = envelopeAt(u, hT, (v) => floorDeficit(p, ts(v), floorT));
      for (let c = 0; c < 3; c++) { aD[side * 3 + c] = pinD[L.footCol * 3 + c]; tD[side * 3 + c] = pinD[L.toeCol * 3 + c]; }
      ankleTarget(p, ts(u), pinW[L.footCol], aD, lift, pinW[L.toeCol], tD, side * 3, lens[side].footLen, floorT, tgt, toeGoal, side * 3);
      need = Math.max(need, dropNeeded(p, ts(u), tgt, side * 3, lens[side].legLen, o.reach));
    });
    return need;
  }

  function emit(): FeetFrame {
    const t = emitted, hT = nT - 1, s = ts(t);
    const floorT = floorAll.value() * k;
    // the hips' drop: the drops needed by the frames before (as used), at t, and provisionally after
    const needs = new Float64Array(Math.min(hT, t + 2 * smooth) - t + 1);
    for (let u = needs.length - 1; u >= 0; u--) needs[u] = targetsAt(t + u, hT, floorT); // t last: tgt, pins of frame t stay
    needRing[s] = needs[0];
    const h = envelopeAt(t, hT, (v) => (v < t ? needRing[ts(v)] : needs[v - t]));
    const rot = tRot.subarray(s * J * 4, (s + 1) * J * 4);
    const outRot = Float32Array.from(rot), outRoot = Float32Array.from(tRoot.subarray(s * 3, s * 3 + 3));
    outRoot[1] -= h;
    LEGS.forEach((L, side) => {
      solveLegFrame(sc, L, paths[side], s, h, tgt, toeGoal, tD, side * 3, pinW[L.toeCol], hingeAxis(hingeAcc[side]), floorT, tOff, rot, 0, outRot);
    });
    emitted++;
    return { rotations: outRot, root: outRoot, index: t };
  }

  return {
    hold,
    push(src, tg) {
      if (ended) throw new Error('cleanFeet (stream): push after flush; reset first');
      addSource(src);
      if (!tg) return null;
      addTarget(tg);
      return nT - emitted > hold ? emit() : null;
    },
    flush(targets) {
      if (ended) return [];
      ended = true;
      if (central && nS >= 1) decide(nS - 1, Math.max(0, nS - 2), nS - 1);
      for (let c = 0; c < 4; c++) if (nIv[c] > 0) { const iv = intervals[c][(nIv[c] - 1) % CI]; if (iv.b < 0) iv.b = nS - 1; } // the clip's end ends them
      const out: FeetFrame[] = [];
      for (const tg of targets) {
        addTarget(tg);
        if (nT - emitted > hold) out.push(emit());
      }
      while (emitted < nT) out.push(emit());
      return out;
    },
    reset() {
      nS = 0; nT = 0; decided = 0; emitted = 0; ended = false;
      nIv.fill(0);
      for (const col of intervals) for (const iv of col) { iv.a = -1; iv.b = -1; iv.owned = false; }
      floorAll.reset();
      for (const q of floorJoint) q.reset();
      for (const a of hingeAcc) a.fill(0);
      contact.fill(0);
    },
  };
}
