/**
 * The shared contract of the TypeScript library and the Python package, read from `contract/canonical.json`
 * (the canonical skeleton) and `contract/protocol.json` (feature blocks, evaluation protocol). This is the only
 * TypeScript module that reads them; training/contract.py is the only Python one. Every other module imports
 * these names from here.
 */
import canonical from '../contract/canonical.json' with { type: 'json' };
import protocol from '../contract/protocol.json' with { type: 'json' };

/** One named block of channels in the network's per-frame input or output vector. */
export interface FeatureBlock {
  /** Block name (`p`, `q`, `r`, `s`). */
  name: string;
  /** Channels per frame. */
  size: number;
}

/** The 22 canonical joint names, in index order. */
export const CANONICAL_JOINTS: readonly string[] = canonical.joints;
/** Parent index of each canonical joint `[J]` (-1 for the root, Hips). */
export const CANONICAL_PARENTS: Int32Array = Int32Array.from(canonical.parents);
/** Number of canonical joints (22). */
export const JOINT_COUNT: number = CANONICAL_JOINTS.length;
if (JOINT_COUNT !== protocol.jointCount) {
  throw new Error(`contract: canonical.json has ${JOINT_COUNT} joints, protocol.json's jointCount is ${protocol.jointCount}`);
}

/** Unit direction of each joint's offset in the canonical T-pose (null for the root). */
export const BONE_DIRECTIONS: readonly ([number, number, number] | null)[] =
  canonical.boneDirections as unknown as ([number, number, number] | null)[];
/** Direction a leaf joint's own segment points in the canonical T-pose. */
export const LEAF_DIRECTIONS: Readonly<Record<string, [number, number, number]>> =
  canonical.leafDirections as unknown as Record<string, [number, number, number]>;

/** Joint names whose rest offset lengths add up to the height H(s). */
export const HEIGHT_JOINTS: readonly string[] = canonical.heightJoints;
/** The foot and toe joints of each side. */
export const FOOT_JOINTS: Readonly<{ left: readonly string[]; right: readonly string[] }> = canonical.footJoints;
/** The four foot and toe joints in the order of contact arrays `[F, 4]`: LeftFoot, LeftToeBase, RightFoot, RightToeBase. */
export const FOOT_JOINT_NAMES: readonly string[] = [...canonical.footJoints.left, ...canonical.footJoints.right];
/** Their canonical joint indices, in the same order (the columns of every `[F, 4]` contact array). */
export const FOOT_JOINT_INDEX: readonly number[] = FOOT_JOINT_NAMES.map((n) => CANONICAL_JOINTS.indexOf(n));

/** The network's input blocks per frame, in order: p (3J), q (4J), r (3), s (3J). */
export const INPUT_BLOCKS: readonly FeatureBlock[] = protocol.features.inputBlocks;
/** The network's output blocks per frame, in order: q (4J), r (3). */
export const OUTPUT_BLOCKS: readonly FeatureBlock[] = protocol.features.outputBlocks;

const E = protocol.evaluation;
/** Frames per window of MSE_h "short". */
export const SHORT_WINDOW: number = E.shortWindow;
/** The shortest tail window MSE_h "short" keeps (frames); a shorter tail is dropped. */
export const SHORT_MIN_TAIL: number = E.shortMinTail;
/** The floor of a clip: this percentile (sorted, index floor(q (F - 1))) of a foot joint's y over the clip. */
export const FLOOR_PERCENTILE: number = E.floorPercentile;
/** Foot contact: joint speed below this many heights per second ... */
export const CONTACT_SPEED: number = E.contactSpeed;
/** ... and its height above the joint's floor below this many heights. */
export const CONTACT_HEIGHT: number = E.contactHeight;
/** A contacting joint further than this below the target floor counts in `foot_below_floor_frac` (cm). */
export const BELOW_FLOOR_TOLERANCE_CM: number = E.belowFloorToleranceCm;
/** The scales s of the uniform-scale error (target = source skeleton x s). */
export const UNIFORM_SCALES: readonly number[] = E.uniformScales;

/** One capsule of the self-contact model (docs/ARCHITECTURE.md, "Metric definitions"). */
export interface CapsuleSpec {
  /** Capsule name (`chest`, `leftForearm`, ...). */
  name: string;
  /** `body` (torso and head) or the side of a limb (`left`, `right`). */
  group: 'body' | 'left' | 'right';
  /** The canonical joint the segment starts at. */
  from: string;
  /** The canonical joint the segment ends at, before `extend`. */
  to: string;
  /** The end is moved on past `to` by this many heights H along `to - parent(to)` (the head and hands: leaves). */
  extend: number;
  /** Radius in heights H. */
  radius: number;
}

const SC = E.selfContact;
/** The capsules on the canonical bones, in contract order; lengths and radii are fractions of the height H. */
export const CAPSULES: readonly CapsuleSpec[] = SC.capsules as CapsuleSpec[];
/** Two capsules whose joints are this many bones apart or fewer in the skeleton tree are neighbours: never tested. */
export const CAPSULE_NEIGHBOUR_HOPS: number = SC.neighbourHops;
/** The names of the two hand capsules (left, right) of the hand-contact metric. */
export const HAND_CAPSULES: readonly string[] = SC.hands;
/** A source hand is in contact when its capsule's surface is within this many heights H of the other's. */
export const HAND_CONTACT: number = SC.handContact;

/**
 * The left/right map of the canonical skeleton (canonical.json `mirror.pairs`): `MIRROR_JOINTS[j]` is the joint
 * j becomes in a motion mirrored across the body's sagittal plane (x -> -x); midline joints map to themselves.
 * Checked here as training/contract.py checks it: a joint in at most one pair, the map keeps the parents, and
 * paired bone directions are mirror images.
 */
export const MIRROR_JOINTS: Int32Array = (() => {
  const where = 'contract/canonical.json mirror.pairs';
  const m = Int32Array.from(CANONICAL_JOINTS, (_, j) => j);
  const seen = new Set<string>();
  canonical.mirror.pairs.forEach((pair: string[], k: number) => {
    if (pair.length !== 2) throw new Error(`${where}[${k}]: expected two joint names, got ${JSON.stringify(pair)}`);
    for (const n of pair) {
      if (!CANONICAL_JOINTS.includes(n)) throw new Error(`${where}[${k}]: unknown joint '${n}'`);
      if (seen.has(n)) throw new Error(`${where}[${k}]: joint '${n}' is in two pairs`);
      seen.add(n);
    }
    const a = CANONICAL_JOINTS.indexOf(pair[0]), b = CANONICAL_JOINTS.indexOf(pair[1]);
    m[a] = b;
    m[b] = a;
  });
  for (let j = 0; j < JOINT_COUNT; j++) {
    const p = CANONICAL_PARENTS[j], pm = CANONICAL_PARENTS[m[j]];
    if ((p < 0) !== (pm < 0) || (p >= 0 && m[p] !== pm)) {
      throw new Error(`${where}: ${CANONICAL_JOINTS[j]} -> ${CANONICAL_JOINTS[m[j]]} does not preserve the parents`);
    }
    const d = BONE_DIRECTIONS[j], e = BONE_DIRECTIONS[m[j]];
    if (d && e && Math.max(Math.abs(d[0] + e[0]), Math.abs(d[1] - e[1]), Math.abs(d[2] - e[2])) > 1e-6) {
      throw new Error(`${where}: ${CANONICAL_JOINTS[j]} -> ${CANONICAL_JOINTS[m[j]]}: bone directions are not mirror images`);
    }
  }
  return m;
})();
