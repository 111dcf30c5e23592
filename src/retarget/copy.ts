/**
 * The classical reference retarget ("copy", docs/ARCHITECTURE.md, "Evaluation protocol"):
 * canonical local rotations copied from source to target, root position scaled by the ratio of the target's
 * to the source's hip height (horizontal motion about the first frame's root, vertical from the floor y = 0).
 */
import type { Motion, Skeleton } from '../types.js';
import { hipHeight } from '../skeleton/height.js';

/**
 * The classical copy retarget of a canonical clip onto a canonical target skeleton.
 * @param source canonical 22-joint motion (any fps)
 * @param target canonical 22-joint skeleton (offsets `[22, 3]`, cm)
 * @returns the motion on `target`: the source's local rotations, the root path scaled by the hip-height ratio
 * @throws Error when a skeleton has no positive hip height
 */
export function copyRetarget(source: Motion, target: Skeleton): Motion {
  const k = hipHeight(target) / hipHeight(source.skeleton);
  if (!Number.isFinite(k) || k <= 0) throw new Error('copyRetarget: a skeleton has no positive hip height');
  const F = source.frameCount;
  const root = new Float32Array(F * 3);
  const r = source.rootPositions;
  const x0 = F ? r[0] : 0, z0 = F ? r[2] : 0;
  for (let f = 0; f < F; f++) {
    root[f * 3] = x0 + (r[f * 3] - x0) * k;
    root[f * 3 + 1] = r[f * 3 + 1] * k;
    root[f * 3 + 2] = z0 + (r[f * 3 + 2] - z0) * k;
  }
  return { skeleton: target, fps: source.fps, frameCount: F, rotations: Float32Array.from(source.rotations), rootPositions: root };
}
