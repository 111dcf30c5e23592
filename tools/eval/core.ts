/**
 * The evaluation protocol (docs/ARCHITECTURE.md, "Evaluation protocol") on canonical clips, without three.js or I/O:
 * what `npm run evaluate` (tools/eval/evaluate.ts) computes for every (clip, target, method).
 *
 * Every method's output is compared as world positions `[F, 22, 3]` in cm of the canonical joints:
 * - MSE_h short and long against the copy reference on the same target (src/metrics, docs/ARCHITECTURE.md);
 * - foot skate of the output over the source's contact frames, and the source's own skate;
 * - smoothness (mean acceleration of the output / the source's, height-normalised);
 * - contact metrics against the target floor (foot penetration, below-floor fraction, contact height error) and
 *   knee pop (largest frame-to-frame knee-angle change) next to the source's;
 * - self-contact: limb-body penetration of the capsule model (next to the source's own) and how well the source's
 *   hand contacts are kept (src/metrics/self-contact.ts);
 * - cycle error A -> B -> A (when the method can go back);
 * - uniform-scale error on targets that are the source scaled by s (exact answer known);
 * - per-joint MSE_h (for the per-joint error figure).
 * Positions of the source are the canonical FK of the canonical clip (which equals the file's own world positions
 * of every mapped joint, docs/ARCHITECTURE.md "Canonicalisation").
 */
import {
  BELOW_FLOOR_TOLERANCE_CM, CANONICAL_JOINTS, CONTACT_HEIGHT, CONTACT_SPEED, FLOOR_PERCENTILE, SHORT_MIN_TAIL, SHORT_WINDOW,
  UNIFORM_SCALES, HAND_CONTACT, contactMetrics, copyRetarget, footContacts, footSkate, handContactMetrics, height, hipHeight,
  kneePop, motionPositions, mseHLong, mseHShort, penetrationMetrics, rmsError, smoothnessRatio, type Motion, type Skeleton,
  CANONICAL_PARENTS, boneDirectionAngles,
} from '../../src/index.js';

export const J = CANONICAL_JOINTS.length;
/** A canonical skeleton scaled uniformly by s (all offsets times s). */
export function scaledSkeleton(s: Skeleton, k: number): Skeleton {
  return { names: s.names, parents: s.parents, offsets: s.offsets.map((v) => v * k), endSites: s.endSites?.map((e) => (e ? e.map((v) => v * k) : null)) };
}

/**
 * The exact answer of the uniform-scale test: the source rotations on `target` (= source skeleton x s) with the
 * root scaled by s, horizontally about the first frame's root (as the copy does) and vertically from y = 0.
 */
export function uniformExact(source: Motion, target: Skeleton, s: number): Motion {
  const F = source.frameCount, r = source.rootPositions;
  const root = new Float32Array(F * 3);
  const x0 = F ? r[0] : 0, z0 = F ? r[2] : 0;
  for (let f = 0; f < F; f++) {
    root[f * 3] = x0 + (r[f * 3] - x0) * s;
    root[f * 3 + 1] = r[f * 3 + 1] * s;
    root[f * 3 + 2] = z0 + (r[f * 3 + 2] - z0) * s;
  }
  return { skeleton: target, fps: source.fps, frameCount: F, rotations: source.rotations, rootPositions: root };
}

/** What every method of one (source, target) pair is compared with. */
export interface PairContext {
  fps: number;
  frames: number;
  sourcePositions: Float32Array;
  sourceHeight: number;
  /** Source foot contacts `[F, 4]` (LeftFoot, LeftToeBase, RightFoot, RightToeBase). */
  contacts: Uint8Array;
  /** The copy reference on the target (the MSE_h reference). */
  copy: Motion;
  refPositions: Float32Array;
  targetHeight: number;
  targetHipHeight: number;
  sourceHipHeight: number;
  /** Limb-body penetration of the source itself (mean over frames, cm). */
  sourcePenetrationCm: number;
  /** hipHeight(target) / hipHeight(source): the target floor is the source's floor times this. */
  hipRatio: number;
  /** Knee pop of the source itself, degrees. */
  sourceKneePopDeg: number;
  /** Foot skate of the source itself over its own contacts, cm/s. */
  sourceSkateCmPerS: number;
  contactFrames: number;
  /** The exact answer (uniform-scale targets only). */
  exactPositions?: Float32Array;
}

/** Build the comparison context of a source clip and a target skeleton (the copy reference is computed here). */
export function pairContext(source: Motion, target: Skeleton, options: { uniformScale?: number; sourcePositions?: Float32Array; contacts?: Uint8Array } = {}): PairContext {
  const sourcePositions = options.sourcePositions ?? motionPositions(source);
  const sourceHeight = height(source.skeleton);
  const contacts = options.contacts ?? footContacts(sourcePositions, sourceHeight, source.fps);
  const copy = copyRetarget(source, target);
  const refPositions = motionPositions(copy);
  const skate = footSkate(sourcePositions, contacts, source.fps);
  const ctx: PairContext = {
    fps: source.fps, frames: source.frameCount, sourcePositions, sourceHeight, contacts, copy, refPositions,
    targetHeight: height(target), targetHipHeight: hipHeight(target), sourceHipHeight: hipHeight(source.skeleton),
    sourcePenetrationCm: penetrationMetrics(sourcePositions, sourceHeight).meanCm,
    hipRatio: hipHeight(target) / hipHeight(source.skeleton), sourceKneePopDeg: kneePop(sourcePositions),
    sourceSkateCmPerS: skate.cmPerS, contactFrames: skate.contactFrames,
  };
  if (options.uniformScale !== undefined) ctx.exactPositions = motionPositions(uniformExact(source, target, options.uniformScale));
  return ctx;
}

/** The metrics of one method on one pair (the `clips[]` rows of report.json, without the row's labels). */
export interface PairMetrics {
  mse_h_short: number;
  mse_h_long: number;
  foot_skate_cm_s: number;
  foot_skate_h_s: number;
  foot_skate_source_cm_s: number;
  contact_frames: number;
  uniform_scale_err: number | null;
  cycle_err: number | null;
  smoothness: number;
  /** Mean and max over frames of how far the lowest foot or toe joint is below the target floor, cm. */
  foot_penetration_cm: number;
  foot_penetration_max_cm: number;
  /** Fraction of the source's contacts with the output's joint more than 1 cm below the target floor. */
  foot_below_floor_frac: number;
  /** Mean distance of the contacting joints from the target floor minus the source's (scaled), cm. */
  contact_height_err_cm: number;
  /** Largest frame-to-frame knee-angle change of the output and of the source (degrees), and their ratio. */
  knee_pop_deg: number;
  knee_pop_source_deg: number;
  knee_pop_ratio: number | null;
  /** Limb-body penetration of the capsule model: mean and max over frames of the deepest overlap (cm), fraction of frames with any. */
  self_penetration_cm: number;
  self_penetration_max_cm: number;
  self_penetration_frac: number;
  /** The source's own mean penetration (cm, on the source skeleton). */
  self_penetration_source_cm: number;
  /** The capsule pair (`name-name`) of the deepest frame, null when nothing overlaps. */
  self_penetration_pair: string | null;
  /** Hand-contact error (hip heights) over the source's hand contacts; null when the source has none. */
  hand_contact_err: number | null;
  /** Frames with a source hand contact. */
  hand_contact_frames: number;
  /** MSE_h of the pose alone (every frame's root moved onto the reference's; see {@link perJointPoseMseH}). */
  mse_h_pose: number;
  /**
   * Side bias (src/metrics/bone-direction.ts): angle between the output's and the source's global limb bone
   * directions, degrees, mean (and _max) over frames and the limb's bones; the copy gives 0.
   */
  bone_dir_left_arm_deg: number;
  bone_dir_left_arm_max_deg: number;
  bone_dir_right_arm_deg: number;
  bone_dir_right_arm_max_deg: number;
  bone_dir_left_leg_deg: number;
  bone_dir_left_leg_max_deg: number;
  bone_dir_right_leg_deg: number;
  bone_dir_right_leg_max_deg: number;
  /** Per-joint MSE_h (long) in canonical joint order. */
  per_joint_mse_h: number[];
  /** Per-joint pose error (root removed per frame), canonical order. */
  per_joint_pose_mse_h: number[];
}

/**
 * Per-joint MSE_h: pred aligned at frame 0's root like {@link mseHLong}, then per joint the mean over frames of
 * |p - p_ref|^2 / H. The mean over joints equals mseHLong.
 */
export function perJointMseH(pred: Float32Array, ref: Float32Array, H: number, nJ = J): number[] {
  const F = pred.length / (nJ * 3);
  const out = new Array<number>(nJ).fill(0);
  if (F === 0) return out;
  const dx = ref[0] - pred[0], dy = ref[1] - pred[1], dz = ref[2] - pred[2];
  for (let f = 0; f < F; f++) {
    for (let j = 0; j < nJ; j++) {
      const o = (f * nJ + j) * 3;
      out[j] += (pred[o] + dx - ref[o]) ** 2 + (pred[o + 1] + dy - ref[o + 1]) ** 2 + (pred[o + 2] + dz - ref[o + 2]) ** 2;
    }
  }
  return out.map((s) => s / (F * H));
}

/**
 * Per-joint pose error: positions relative to the root of the same frame, per joint the mean over frames of
 * |(p - p_root) - (p_ref - p_ref_root)|^2 / H. It leaves out where the root is (drift of the trajectory), so it
 * shows the pose alone; the root's own entry is 0.
 */
export function perJointPoseMseH(pred: Float32Array, ref: Float32Array, H: number, nJ = J): number[] {
  const F = pred.length / (nJ * 3);
  const out = new Array<number>(nJ).fill(0);
  if (F === 0) return out;
  for (let f = 0; f < F; f++) {
    const r = f * nJ * 3;
    for (let j = 0; j < nJ; j++) {
      const o = r + j * 3;
      out[j] += (pred[o] - pred[r] - ref[o] + ref[r]) ** 2 + (pred[o + 1] - pred[r + 1] - ref[o + 1] + ref[r + 1]) ** 2
        + (pred[o + 2] - pred[r + 2] - ref[o + 2] + ref[r + 2]) ** 2;
    }
  }
  return out.map((x) => x / (F * H));
}

/**
 * All metrics of a method's output positions on a pair.
 * @param out world positions `[F, 22, 3]` of the method's result on the target (cm)
 * @param cyclePositions world positions of A -> B -> A on the source skeleton, or null when not measured
 */
export function pairMetrics(ctx: PairContext, out: Float32Array, cyclePositions: Float32Array | null = null): PairMetrics {
  if (out.length !== ctx.refPositions.length) {
    throw new Error(`method output has ${out.length / (J * 3)} frames, the reference ${ctx.frames}`);
  }
  const H = ctx.targetHeight;
  const skate = footSkate(out, ctx.contacts, ctx.fps);
  const pose = perJointPoseMseH(out, ctx.refPositions, H);
  const contact = contactMetrics(out, ctx.sourcePositions, ctx.contacts, ctx.hipRatio);
  const pop = kneePop(out);
  const pen = penetrationMetrics(out, H);
  const hand = handContactMetrics(out, H, ctx.targetHipHeight, ctx.sourcePositions, ctx.sourceHeight, ctx.sourceHipHeight);
  const dir = boneDirectionAngles(out, ctx.sourcePositions, CANONICAL_PARENTS);
  return {
    mse_h_short: mseHShort(out, ctx.refPositions, J, H),
    mse_h_long: mseHLong(out, ctx.refPositions, J, H),
    foot_skate_cm_s: skate.cmPerS,
    foot_skate_h_s: skate.cmPerS / H,
    foot_skate_source_cm_s: ctx.sourceSkateCmPerS,
    contact_frames: skate.contactFrames,
    uniform_scale_err: ctx.exactPositions ? rmsError(out, ctx.exactPositions, H) : null,
    cycle_err: cyclePositions ? rmsError(cyclePositions, ctx.sourcePositions, ctx.sourceHeight) : null,
    smoothness: smoothnessRatio(out, H, ctx.sourcePositions, ctx.sourceHeight, ctx.fps),
    foot_penetration_cm: contact.footPenetrationCm,
    foot_penetration_max_cm: contact.footPenetrationMaxCm,
    foot_below_floor_frac: contact.footBelowFloorFrac,
    contact_height_err_cm: contact.contactHeightErrCm,
    knee_pop_deg: pop,
    knee_pop_source_deg: ctx.sourceKneePopDeg,
    knee_pop_ratio: ctx.sourceKneePopDeg > 0 ? pop / ctx.sourceKneePopDeg : null,
    self_penetration_cm: pen.meanCm,
    self_penetration_max_cm: pen.maxCm,
    self_penetration_frac: pen.frameFrac,
    self_penetration_source_cm: ctx.sourcePenetrationCm,
    self_penetration_pair: pen.worstPair,
    hand_contact_err: hand.error,
    hand_contact_frames: hand.contactFrames,
    mse_h_pose: pose.reduce((a, b) => a + b, 0) / pose.length,
    bone_dir_left_arm_deg: dir.leftArm.meanDeg,
    bone_dir_left_arm_max_deg: dir.leftArm.maxDeg,
    bone_dir_right_arm_deg: dir.rightArm.meanDeg,
    bone_dir_right_arm_max_deg: dir.rightArm.maxDeg,
    bone_dir_left_leg_deg: dir.leftLeg.meanDeg,
    bone_dir_left_leg_max_deg: dir.leftLeg.maxDeg,
    bone_dir_right_leg_deg: dir.rightLeg.meanDeg,
    bone_dir_right_leg_max_deg: dir.rightLeg.maxDeg,
    per_joint_mse_h: perJointMseH(out, ctx.refPositions, H),
    per_joint_pose_mse_h: pose,
  };
}

// ------------------------------------------------------------------------------------------------ the report

/** One row of report.json's `clips`. */
export interface ClipRow extends Omit<PairMetrics, 'per_joint_mse_h' | 'per_joint_pose_mse_h'> {
  file: string;
  frames: number;
  fps: number;
  target: string;
  /** `target`: a preset, another clip's skeleton or a target file; `uniform`: the source scaled by `scale`. */
  kind: 'target' | 'uniform';
  scale?: number;
  method: string;
  /** Wall-clock milliseconds of the method's retarget (cycle excluded). */
  ms: number;
  per_joint_mse_h?: number[];
  per_joint_pose_mse_h?: number[];
}

/** One method's averages (report.json `methods.<method>`). */
export interface MethodSummary {
  /** Means over the `target` rows (uniform-scale rows excluded), NaN-free; null where no row had the metric. */
  mse_h_short: number | null;
  mse_h_long: number | null;
  foot_skate_cm_s: number | null;
  foot_skate_source_cm_s: number | null;
  /** Mean over the `uniform` rows (s in 0.5, 0.8, 1.25, 1.5). */
  uniform_scale_err: number | null;
  cycle_err: number | null;
  smoothness: number | null;
  /** Contact metrics, means over the target rows (below-floor fraction and contact height error: rows with contacts). */
  foot_penetration_cm: number | null;
  /** The largest per-row maximum penetration (cm). */
  foot_penetration_max_cm: number | null;
  foot_below_floor_frac: number | null;
  /** The largest per-row below-floor fraction. */
  foot_below_floor_frac_max: number | null;
  contact_height_err_cm: number | null;
  /** Knee pop (degrees) of the output and of the source, means; the ratio output / source, mean and largest. */
  knee_pop_deg: number | null;
  knee_pop_source_deg: number | null;
  knee_pop_ratio: number | null;
  knee_pop_ratio_max: number | null;
  /** Self-penetration (cm), means over the target rows; _max_cm the largest per-row maximum; _frac the mean fraction of frames. */
  self_penetration_cm: number | null;
  self_penetration_max_cm: number | null;
  self_penetration_frac: number | null;
  self_penetration_source_cm: number | null;
  /** Hand-contact error (hip heights), mean over the target rows with source hand contacts; those rows' contact frames, summed. */
  hand_contact_err: number | null;
  hand_contact_frames: number;
  /** MSE_h of the pose alone (root removed per frame), mean over the target rows. */
  mse_h_pose: number | null;
  /**
   * Side bias: bone-direction angles (degrees) per limb and side, onto the source's own proportions (`uniform`, the
   * uniform-scale rows) and onto the other targets (`targets`); means of the rows' means, largest of their maxima.
   */
  bone_direction: Record<'uniform' | 'targets', BoneDirectionSummary>;
  /** Rows (pairs) averaged, and the per-joint errors averaged over them (by joint name). */
  pairs: number;
  uniform_pairs: number;
  per_joint_mse_h: Record<string, number>;
  per_joint_pose_mse_h: Record<string, number>;
  /** Total retarget time over all rows, ms, and frames retargeted. */
  ms: number;
  frames: number;
}

/** {@link MethodSummary.bone_direction} of one group of rows. */
export type BoneDirectionSummary = Record<'left_arm' | 'right_arm' | 'left_leg' | 'right_leg', { mean_deg: number | null; max_deg: number | null }>;

function boneDirectionSummary(rows: ClipRow[]): BoneDirectionSummary {
  const limb = (k: 'left_arm' | 'right_arm' | 'left_leg' | 'right_leg') => ({
    mean_deg: meanOf(rows.map((r) => r[`bone_dir_${k}_deg`])),
    max_deg: maxOf(rows.map((r) => r[`bone_dir_${k}_max_deg`])),
  });
  return { left_arm: limb('left_arm'), right_arm: limb('right_arm'), left_leg: limb('left_leg'), right_leg: limb('right_leg') };
}

/** Mean of the finite numbers (null when none). */
export function meanOf(values: (number | null | undefined)[]): number | null {
  const v = values.filter((x): x is number => typeof x === 'number' && Number.isFinite(x));
  return v.length ? v.reduce((a, b) => a + b, 0) / v.length : null;
}

/** Largest of the finite numbers (null when none). */
export function maxOf(values: (number | null | undefined)[]): number | null {
  const v = values.filter((x): x is number => typeof x === 'number' && Number.isFinite(x));
  return v.length ? Math.max(...v) : null;
}

/** Averages per method (see {@link MethodSummary}). Foot skate averages only rows with contact frames. */
export function summariseMethods(rows: ClipRow[], methods: readonly string[]): Record<string, MethodSummary> {
  const out: Record<string, MethodSummary> = {};
  for (const m of methods) {
    const mine = rows.filter((r) => r.method === m);
    const tgt = mine.filter((r) => r.kind === 'target');
    const uni = mine.filter((r) => r.kind === 'uniform');
    const skate = tgt.filter((r) => r.contact_frames > 0);
    const pj: Record<string, number> = {}, pp: Record<string, number> = {};
    CANONICAL_JOINTS.forEach((name, j) => {
      const v = meanOf(tgt.map((r) => r.per_joint_mse_h?.[j]));
      if (v !== null) pj[name] = v;
      const w = meanOf(tgt.map((r) => r.per_joint_pose_mse_h?.[j]));
      if (w !== null) pp[name] = w;
    });
    out[m] = {
      mse_h_short: meanOf(tgt.map((r) => r.mse_h_short)),
      mse_h_long: meanOf(tgt.map((r) => r.mse_h_long)),
      foot_skate_cm_s: meanOf(skate.map((r) => r.foot_skate_cm_s)),
      foot_skate_source_cm_s: meanOf(skate.map((r) => r.foot_skate_source_cm_s)),
      uniform_scale_err: meanOf(uni.map((r) => r.uniform_scale_err)),
      cycle_err: meanOf(tgt.map((r) => r.cycle_err)),
      smoothness: meanOf(tgt.map((r) => r.smoothness)),
      foot_penetration_cm: meanOf(tgt.map((r) => r.foot_penetration_cm)),
      foot_penetration_max_cm: maxOf(tgt.map((r) => r.foot_penetration_max_cm)),
      foot_below_floor_frac: meanOf(skate.map((r) => r.foot_below_floor_frac)),
      foot_below_floor_frac_max: maxOf(skate.map((r) => r.foot_below_floor_frac)),
      contact_height_err_cm: meanOf(skate.map((r) => r.contact_height_err_cm)),
      knee_pop_deg: meanOf(tgt.map((r) => r.knee_pop_deg)),
      knee_pop_source_deg: meanOf(tgt.map((r) => r.knee_pop_source_deg)),
      knee_pop_ratio: meanOf(tgt.map((r) => r.knee_pop_ratio)),
      knee_pop_ratio_max: maxOf(tgt.map((r) => r.knee_pop_ratio)),
      self_penetration_cm: meanOf(tgt.map((r) => r.self_penetration_cm)),
      self_penetration_max_cm: maxOf(tgt.map((r) => r.self_penetration_max_cm)),
      self_penetration_frac: meanOf(tgt.map((r) => r.self_penetration_frac)),
      self_penetration_source_cm: meanOf(tgt.map((r) => r.self_penetration_source_cm)),
      hand_contact_err: meanOf(tgt.map((r) => r.hand_contact_err)),
      hand_contact_frames: tgt.reduce((a, r) => a + r.hand_contact_frames, 0),
      mse_h_pose: meanOf(tgt.map((r) => r.mse_h_pose)),
      bone_direction: { uniform: boneDirectionSummary(uni), targets: boneDirectionSummary(tgt) },
      pairs: tgt.length,
      uniform_pairs: uni.length,
      per_joint_mse_h: pj,
      per_joint_pose_mse_h: pp,
      ms: mine.reduce((a, r) => a + r.ms, 0),
      frames: mine.reduce((a, r) => a + r.frames, 0),
    };
  }
  return out;
}

/** Per-target (or per-clip) means of MSE_h long and foot skate for each method. */
export function summariseBy(rows: ClipRow[], key: 'target' | 'file', methods: readonly string[]):
  Record<string, Record<string, {
    mse_h_short: number | null; mse_h_long: number | null; foot_skate_cm_s: number | null; smoothness: number | null;
    self_penetration_cm: number | null; self_penetration_max_cm: number | null; hand_contact_err: number | null; hand_contact_frames: number; pairs: number;
  }>> {
  const out: ReturnType<typeof summariseBy> = {};
  const tgt = rows.filter((r) => r.kind === 'target');
  for (const k of [...new Set(tgt.map((r) => r[key]))]) {
    out[k] = {};
    for (const m of methods) {
      const sel = tgt.filter((r) => r[key] === k && r.method === m);
      if (!sel.length) continue;
      out[k][m] = {
        mse_h_short: meanOf(sel.map((r) => r.mse_h_short)),
        mse_h_long: meanOf(sel.map((r) => r.mse_h_long)),
        foot_skate_cm_s: meanOf(sel.filter((r) => r.contact_frames > 0).map((r) => r.foot_skate_cm_s)),
        smoothness: meanOf(sel.map((r) => r.smoothness)),
        self_penetration_cm: meanOf(sel.map((r) => r.self_penetration_cm)),
        self_penetration_max_cm: maxOf(sel.map((r) => r.self_penetration_max_cm)),
        hand_contact_err: meanOf(sel.map((r) => r.hand_contact_err)),
        hand_contact_frames: sel.reduce((a, r) => a + r.hand_contact_frames, 0),
        pairs: sel.length,
      };
    }
  }
  return out;
}

/** The definitions the numbers follow, written into report.json. */
export function definitions(): Record<string, string | number> {
  return {
    positions: 'world positions of the 22 canonical joints in cm (canonical FK; equal to the file rig\'s own joints where mapped)',
    reference: 'copy: canonical local rotations copied, root scaled by the hip-height ratio (docs/ARCHITECTURE.md)',
    mse_h: `mean over frames and joints of |p - p_copy|^2 / H(target), cm, first-frame root aligned; short = ${SHORT_WINDOW}-frame windows each aligned at its first frame (tail >= ${SHORT_MIN_TAIL} frames kept), long = whole clip`,
    mse_h_pose: 'the same with every frame\'s root moved onto the reference\'s root (the pose alone, root drift left out); not a protocol metric, a diagnostic',
    foot_skate: `mean horizontal speed (cm/s) of the output's foot and toe joints over the source's contact frames; contact: speed / H_src < ${CONTACT_SPEED} per s and height above the joint's ${FLOOR_PERCENTILE * 100}th-percentile floor < ${CONTACT_HEIGHT} H_src`,
    uniform_scale_err: `target = source skeleton x s, s in ${UNIFORM_SCALES.join(', ')}; RMS world error / H(target) against the exact answer (same rotations, root x s)`,
    cycle_err: 'A -> B -> A with the same method; RMS world error / H(A)',
    smoothness: 'mean joint acceleration / H(target) of the output over the same of the source / H(source) (1 = as smooth as the source)',
    target_floor: `the source's floor (the ${FLOOR_PERCENTILE * 100}th percentile over frames of its lowest foot or toe joint's y) x hipHeight(target) / hipHeight(source)`,
    foot_penetration_cm: 'mean (and _max_cm: max) over frames of how far the output\'s lowest foot or toe joint is below the target floor, cm; methods.*.foot_penetration_max_cm is the largest over rows',
    foot_below_floor_frac: `fraction of the source's (joint, frame) contacts where the output's joint is more than ${BELOW_FLOOR_TOLERANCE_CM} cm below the target floor; _max: the largest over rows`,
    contact_height_err_cm: 'mean |y - target floor| of the output\'s contacting joints over the source\'s contacts minus the source\'s own mean |y - floor| x hipHeight(target) / hipHeight(source), cm',
    knee_pop_deg: 'largest frame-to-frame change of either knee angle (thigh vs shin), degrees; _source_deg: the same of the source; _ratio: output / source (_max: largest over rows)',
    self_penetration_cm: 'capsules on the canonical bones (contract/protocol.json evaluation.selfContact: segment from -> to, radius x H(target)); per frame the deepest max(0, r1 + r2 - segment distance) over the tested pairs (a limb against each body capsule and the other side\'s limbs, never neighbours), mean over frames, cm; _max_cm the largest frame (methods.*: the largest row); _frac the fraction of frames with any overlap; _source_cm the source\'s own on its skeleton; _pair the capsule pair of the deepest frame',
    hand_contact_err: `over the (frame, pair)s where the source's hand capsule is within ${HAND_CONTACT} H(source) of the other hand or a body capsule (surface gap), the mean |g_out / hipHeight(target) - g_src / hipHeight(source)| of the signed surface gaps g = segment distance - r1 - r2 (each character's radii x its own H), hip heights; null when the source has none; _frames: frames with a source hand contact`,
    bone_direction: 'side bias: per frame and limb bone (arm: Shoulder->Arm, Arm->ForeArm, ForeArm->Hand; leg: UpLeg->Leg, Leg->Foot, Foot->ToeBase), the angle between the output\'s and the source\'s global bone directions, degrees; bone_dir_<side>_<limb>_deg the mean over frames and bones, _max_deg the largest; methods.*.bone_direction.uniform over the uniform-scale rows (the source\'s own proportions), .targets over the other targets; the copy gives 0',
    averages: 'methods.*: means over the target rows (uniform rows only for uniform_scale_err); foot skate over rows with contact frames',
    short_window: SHORT_WINDOW,
  };
}
