/**
 * Mirroring canonical motion across the body's sagittal plane (x -> -x in the canonical frame), with the
 * contract's left/right map (`MIRROR_JOINTS`, contract/canonical.json `mirror`). The Python twin is
 * training/mirror.py; tests/fixtures/shared_vectors.json pins both.
 *
 * With the reflection M = diag(-1, 1, 1) the mirror image has world positions p'[m(j)] = M p[j]; FK gives it
 * when each joint takes its mirror joint's local rotation conjugated by M (quaternion (w, x, y, z) ->
 * (w, x, -y, -z)), the offsets are swapped and reflected (o'[m(j)] = M o[j]) and the root's x is negated.
 * Mirroring twice is the identity.
 */
import { CANONICAL_JOINTS, JOINT_COUNT, MIRROR_JOINTS } from '../contract.js';
import type { Motion, Skeleton } from '../types.js';

function checkCanonical(skeleton: Skeleton, what: string): void {
  const n = skeleton.names.length;
  if (n !== JOINT_COUNT || skeleton.offsets.length !== JOINT_COUNT * 3) {
    throw new Error(`${what}: expected the canonical ${JOINT_COUNT}-joint skeleton, got ${n} joints and ${skeleton.offsets.length / 3} offsets`);
  }
  const j = skeleton.names.findIndex((name, i) => name !== CANONICAL_JOINTS[i]);
  if (j >= 0) throw new Error(`${what}: joint ${j} is '${skeleton.names[j]}', the canonical skeleton's is '${CANONICAL_JOINTS[j]}'`);
}

/** Per-joint vectors `[..., J, 3]` swapped left/right with x negated. */
function mirrorJointVectors(v: Float32Array): Float32Array {
  const out = new Float32Array(v.length);
  for (let base = 0; base < v.length; base += JOINT_COUNT * 3) {
    for (let j = 0; j < JOINT_COUNT; j++) {
      const s = base + MIRROR_JOINTS[j] * 3, d = base + j * 3;
      out[d] = 0 - v[s]; // 0 - x: no -0 in the output
      out[d + 1] = v[s + 1];
      out[d + 2] = v[s + 2];
    }
  }
  return out;
}

/**
 * The mirror image of a canonical skeleton: offsets swapped left/right and x negated (end sites too).
 * @throws Error when the skeleton is not the canonical 22-joint one
 */
export function mirrorSkeleton(skeleton: Skeleton): Skeleton {
  checkCanonical(skeleton, 'mirrorSkeleton');
  const out: Skeleton = { names: [...skeleton.names], parents: Int32Array.from(skeleton.parents), offsets: mirrorJointVectors(skeleton.offsets) };
  if (skeleton.endSites) {
    out.endSites = CANONICAL_JOINTS.map((_, j) => {
      const e = skeleton.endSites![MIRROR_JOINTS[j]];
      return e ? Float32Array.from([0 - e[0], e[1], e[2]]) : null;
    });
  }
  return out;
}

/**
 * A canonical motion mirrored across the body's sagittal plane: joint j takes joint `MIRROR_JOINTS[j]`'s local
 * rotation with (w, x, y, z) -> (w, x, -y, -z), the root's x is negated, the skeleton is `mirrorSkeleton`'s
 * (per-frame translations, when present, are mirrored like offsets).
 * @throws Error when the motion is not on the canonical 22-joint skeleton
 */
export function mirrorMotion(motion: Motion): Motion {
  checkCanonical(motion.skeleton, 'mirrorMotion');
  const F = motion.frameCount;
  if (motion.rotations.length !== F * JOINT_COUNT * 4 || motion.rootPositions.length !== F * 3) {
    throw new Error(`mirrorMotion: rotations (${motion.rotations.length}) or rootPositions (${motion.rootPositions.length}) do not hold ${F} frames`);
  }
  const rot = new Float32Array(motion.rotations.length);
  for (let f = 0; f < F; f++) {
    for (let j = 0; j < JOINT_COUNT; j++) {
      const s = (f * JOINT_COUNT + MIRROR_JOINTS[j]) * 4, d = (f * JOINT_COUNT + j) * 4;
      rot[d] = motion.rotations[s];
      rot[d + 1] = motion.rotations[s + 1];
      rot[d + 2] = 0 - motion.rotations[s + 2];
      rot[d + 3] = 0 - motion.rotations[s + 3];
    }
  }
  const root = Float32Array.from(motion.rootPositions);
  for (let f = 0; f < F; f++) root[f * 3] = 0 - root[f * 3];
  const out: Motion = { skeleton: mirrorSkeleton(motion.skeleton), fps: motion.fps, frameCount: F, rotations: rot, rootPositions: root };
  if (motion.translations) out.translations = mirrorJointVectors(motion.translations);
  return out;
}
