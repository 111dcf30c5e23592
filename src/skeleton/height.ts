/**
 * Height definitions shared by features, metrics and the classical baseline (docs/ARCHITECTURE.md,
 * "Definitions used everywhere").
 *
 * - `height(s)`: the sum of the offset lengths of the contract's `heightJoints` (contract/canonical.json).
 * - `hipHeight(s)`: rest-pose (identity rotations) y(Hips) - min y(LeftFoot, LeftToeBase, RightFoot, RightToeBase).
 */
import { FOOT_JOINT_NAMES, HEIGHT_JOINTS } from '../contract.js';
import { restPositions } from '../math/fk.js';
import type { Skeleton } from '../types.js';

function jointIndex(skeleton: Skeleton, name: string, what: string): number {
  const j = skeleton.names.indexOf(name);
  if (j < 0) throw new Error(`${what}: skeleton has no joint "${name}" (expected a canonical skeleton)`);
  return j;
}

/**
 * Height H(s) in cm: the sum of the rest offset lengths of the canonical height joints
 * (Spine, Spine1, Spine2, Neck, Head, LeftLeg, LeftFoot, LeftToeBase).
 * Joints are looked up by name, so any skeleton carrying the canonical names works.
 * @throws when a height joint is missing.
 */
export function height(skeleton: Skeleton): number {
  let h = 0;
  for (const name of HEIGHT_JOINTS) {
    const j = jointIndex(skeleton, name, 'height');
    const o = skeleton.offsets;
    h += Math.hypot(o[j * 3], o[j * 3 + 1], o[j * 3 + 2]);
  }
  return h;
}

/**
 * Hip height in cm: in the rest pose (identity rotations), y(Hips) minus the lowest y of
 * LeftFoot, LeftToeBase, RightFoot and RightToeBase.
 * @throws when Hips or a foot joint is missing.
 */
export function hipHeight(skeleton: Skeleton): number {
  const rest = restPositions(skeleton.parents, skeleton.offsets); // [J, 3]
  const hips = jointIndex(skeleton, 'Hips', 'hipHeight');
  let minY = Infinity;
  for (const name of FOOT_JOINT_NAMES) minY = Math.min(minY, rest[jointIndex(skeleton, name, 'hipHeight') * 3 + 1]);
  return rest[hips * 3 + 1] - minY;
}
