/**
 * Side bias (issue 19 item 2): how far the output turns each limb's bones away from the source's, left against
 * right. Per frame and bone (parent -> joint), the angle between the source's and the output's global bone
 * directions, in degrees. Canonical rest offsets of one-child joints lie along the contract's bone directions, so
 * the copy (same local rotations) gives 0 for every limb bone on any target; a network with no side bias gives
 * about the same on the left as on the right, and onto a target of the source's proportions (the uniform-scale
 * targets) nothing at all.
 */
import { CANONICAL_JOINTS } from '../contract.js';

/** The limbs and their bones, named by the joint each bone ends at (its parent is the bone's start). */
export const SIDE_BIAS_LIMBS = {
  arm: ['Arm', 'ForeArm', 'Hand'], // clavicle, upper arm, forearm
  leg: ['Leg', 'Foot', 'ToeBase'], // thigh, shin, foot
} as const;

/** Mean and max over frames and the limb's bones of the bone-direction angle, degrees. */
export interface LimbAngle { meanDeg: number; maxDeg: number }
/** {@link boneDirectionAngles} per limb and side. */
export type BoneDirectionAngles = Record<'leftArm' | 'rightArm' | 'leftLeg' | 'rightLeg', LimbAngle>;

const INDEX_BY_NAME: Record<string, number> = {};
CANONICAL_JOINTS.forEach((n, j) => { INDEX_BY_NAME[n] = j; });

function limbBones(side: 'Left' | 'Right', limb: keyof typeof SIDE_BIAS_LIMBS, parents: ArrayLike<number>): [number, number][] {
  return SIDE_BIAS_LIMBS[limb].map((n) => {
    const j = INDEX_BY_NAME[side + n];
    return [parents[j], j];
  });
}

/**
 * Bone-direction angles between an output and its source, per limb and side.
 * @param out world positions `[F, 22, 3]` of the output (cm; any skeleton of the canonical joints).
 * @param source world positions `[F, 22, 3]` of the source.
 * @param parents canonical parents `[22]` (`CANONICAL_PARENTS`).
 * @returns degrees, mean and max over frames and the limb's three bones.
 */
export function boneDirectionAngles(out: Float32Array, source: Float32Array, parents: ArrayLike<number>): BoneDirectionAngles {
  const J = parents.length;
  if (J !== CANONICAL_JOINTS.length) throw new Error(`boneDirectionAngles: expected the ${CANONICAL_JOINTS.length} canonical joints, got ${J}`);
  if (out.length !== source.length || out.length % (J * 3) !== 0) {
    throw new Error(`boneDirectionAngles: arrays must both be [F, ${J}, 3] (lengths ${out.length} and ${source.length})`);
  }
  const F = out.length / (J * 3);
  const angle = (f: number, p: number, j: number): number => {
    const a = (f * J + j) * 3, b = (f * J + p) * 3;
    const ux = out[a] - out[b], uy = out[a + 1] - out[b + 1], uz = out[a + 2] - out[b + 2];
    const vx = source[a] - source[b], vy = source[a + 1] - source[b + 1], vz = source[a + 2] - source[b + 2];
    // atan2(|u x v|, u . v): accurate at small angles, where acos of the dot product is not
    const cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    return (Math.atan2(Math.hypot(cx, cy, cz), ux * vx + uy * vy + uz * vz) * 180) / Math.PI;
  };
  const stats = (side: 'Left' | 'Right', limb: keyof typeof SIDE_BIAS_LIMBS): LimbAngle => {
    const bones = limbBones(side, limb, parents);
    let sum = 0, max = 0;
    for (let f = 0; f < F; f++) {
      for (const [p, j] of bones) {
        const d = angle(f, p, j);
        sum += d;
        if (d > max) max = d;
      }
    }
    return { meanDeg: F ? sum / (F * bones.length) : 0, maxDeg: max };
  };
  return { leftArm: stats('Left', 'arm'), rightArm: stats('Right', 'arm'), leftLeg: stats('Left', 'leg'), rightLeg: stats('Right', 'leg') };
}
