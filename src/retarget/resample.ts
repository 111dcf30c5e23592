/**
 * Frame-rate conversion of a motion: slerp for rotations, linear interpolation for the root position and
 * any per-frame translations. Output frame k is sampled at time `k / fps` (frame 0 at time 0); times past
 * the last source frame hold the last frame.
 */
import { qslerpAt } from '../math/quat.js';
import type { Motion } from '../types.js';

/**
 * Number of frames covering a clip's duration at another rate, without extrapolating:
 * `floor((F - 1) * fps / sourceFps) + 1` (with a small tolerance for rounding).
 * @param frameCount source frame count F (>= 1).
 */
export function resampledFrameCount(frameCount: number, sourceFps: number, fps: number): number {
  if (frameCount <= 1) return Math.max(0, frameCount);
  return Math.floor(((frameCount - 1) * fps) / sourceFps + 1e-6) + 1;
}

/**
 * Resample a motion to another frame rate.
 * @param motion source motion (rotations `[F, J, 4]`, rootPositions `[F, 3]`, optional translations `[F, J, 3]`).
 * @param fps the new frame rate (> 0).
 * @param frameCount the number of output frames; default {@link resampledFrameCount} (the same duration).
 *   Frames whose time lies beyond the last source frame repeat the last frame.
 * @returns a new motion with new arrays (the input is not modified), on the same skeleton.
 */
export function resampleMotion(motion: Motion, fps: number, frameCount?: number): Motion {
  if (!(fps > 0) || !Number.isFinite(fps)) throw new Error(`resampleMotion: fps must be a positive number, got ${fps}`);
  const srcFps = motion.fps;
  if (!(srcFps > 0)) throw new Error(`resampleMotion: source fps must be positive, got ${srcFps}`);
  const F = motion.frameCount;
  if (F < 1) throw new Error('resampleMotion: the motion has no frames');
  const J = motion.skeleton.parents.length;
  const K = frameCount ?? resampledFrameCount(F, srcFps, fps);
  if (!Number.isInteger(K) || K < 1) throw new Error(`resampleMotion: frameCount must be a positive integer, got ${K}`);
  const src = motion.rotations, root = motion.rootPositions, tr = motion.translations;
  const rotations = new Float32Array(K * J * 4);
  const rootPositions = new Float32Array(K * 3);
  const translations = tr ? new Float32Array(K * J * 3) : undefined;

  for (let k = 0; k < K; k++) {
    // Source frame position u = time * srcFps = k * srcFps / fps, computed in this order so integer ratios
    // land exactly on source frames.
    let u = (k * srcFps) / fps;
    const ru = Math.round(u);
    if (Math.abs(u - ru) < 1e-9) u = ru;
    let i = Math.floor(u);
    let a = u - i;
    if (i >= F - 1) { i = F - 1; a = 0; }
    const i1 = a > 0 ? i + 1 : i;
    if (a === 0) {
      rotations.set(src.subarray(i * J * 4, (i + 1) * J * 4), k * J * 4);
      rootPositions.set(root.subarray(i * 3, i * 3 + 3), k * 3);
      if (tr && translations) translations.set(tr.subarray(i * J * 3, (i + 1) * J * 3), k * J * 3);
      continue;
    }
    for (let j = 0; j < J; j++) {
      qslerpAt(rotations, (k * J + j) * 4, src, (i * J + j) * 4, src, (i1 * J + j) * 4, a);
    }
    for (let c = 0; c < 3; c++) rootPositions[k * 3 + c] = (1 - a) * root[i * 3 + c] + a * root[i1 * 3 + c];
    if (tr && translations) {
      for (let c = 0; c < J * 3; c++) translations[k * J * 3 + c] = (1 - a) * tr[i * J * 3 + c] + a * tr[i1 * J * 3 + c];
    }
  }
  const out: Motion = { skeleton: motion.skeleton, fps, frameCount: K, rotations, rootPositions };
  if (translations) out.translations = translations;
  return out;
}
