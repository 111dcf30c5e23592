/**
 * A self-referenced model's output as a correction to the copy, carried to the source's frame rate
 * (docs/ARCHITECTURE.md, "Self reference").
 *
 * The network runs at its own fps. Resampling its output back to a source of another rate (120 fps CMU) would
 * lose the source's detail between model frames even where the network adds nothing (onto the source's own
 * proportions: 1 % of the height RMS on a 120 fps kick). For a self-referenced model the library resamples the
 * correction instead: per frame at the model fps, `c_j = q_out_j * conj(q_src_j)` (local rotations) and
 * `d = root_out - root_copy` (cm); both resampled to the source fps (slerp, lerp) and applied to the source
 * there: `q = c_j * q_src_j`, `root = root_copy + d`. Where the correction is zero the result is the copy of the
 * source at its own rate, exactly; where it is not, the network's output at model frames is reproduced.
 * `root_copy` is the copy the network's input skip implies: `(x - x0, y, z - z0) * L(target) / L(source) +
 * (x0, 0, z0)` with L the model's root length scale.
 */
import { qmulAt } from '../math/quat.js';
import { resampleMotion } from '../retarget/resample.js';
import type { Motion, Skeleton } from '../types.js';
import { rootScale } from './features.js';

/** The copy's root (the network's input skip) of `m` onto `target`: `[F, 3]` cm. */
function copyRoot(m: Motion, target: Skeleton, rootNormalisation: 'hip' | 'height'): Float32Array {
  const k = rootScale(target, rootNormalisation) / rootScale(m.skeleton, rootNormalisation);
  const r = m.rootPositions, x0 = r[0], z0 = r[2];
  const out = new Float32Array(r.length);
  for (let f = 0; f < m.frameCount; f++) {
    out[f * 3] = (r[f * 3] - x0) * k + x0;
    out[f * 3 + 1] = r[f * 3 + 1] * k;
    out[f * 3 + 2] = (r[f * 3 + 2] - z0) * k + z0;
  }
  return out;
}

/**
 * The network output `decoded` (on `target`, at the model fps, for `atModelFps`, the source resampled) carried to
 * the source's own rate and frame count as a correction of the copy (module comment).
 * @returns motion on `target` at `source.fps`, `source.frameCount` frames.
 */
export function correctionAtSourceRate(
  source: Motion, atModelFps: Motion, decoded: Motion, target: Skeleton, rootNormalisation: 'hip' | 'height',
): Motion {
  const J = target.parents.length;
  const T = decoded.frameCount;
  if (atModelFps.frameCount !== T) throw new Error(`correctionAtSourceRate: ${atModelFps.frameCount} source frames, ${T} output frames`);
  const c = new Float32Array(T * J * 4);
  const conj = new Float32Array(4);
  const q = atModelFps.rotations, qo = decoded.rotations;
  for (let i = 0; i < T * J; i++) {
    conj[0] = q[i * 4]; conj[1] = -q[i * 4 + 1]; conj[2] = -q[i * 4 + 2]; conj[3] = -q[i * 4 + 3];
    qmulAt(c, i * 4, qo, i * 4, conj, 0);
    if (c[i * 4] < 0) for (let k = 0; k < 4; k++) c[i * 4 + k] = -c[i * 4 + k]; // near the identity: w >= 0
  }
  const rc = copyRoot(atModelFps, target, rootNormalisation);
  const d = new Float32Array(T * 3);
  for (let i = 0; i < T * 3; i++) d[i] = decoded.rootPositions[i] - rc[i];
  const corr = resampleMotion({ skeleton: target, fps: decoded.fps, frameCount: T, rotations: c, rootPositions: d }, source.fps, source.frameCount);
  const rotations = new Float32Array(source.frameCount * J * 4);
  for (let i = 0; i < source.frameCount * J; i++) qmulAt(rotations, i * 4, corr.rotations, i * 4, source.rotations, i * 4);
  const root = copyRoot(source, target, rootNormalisation);
  for (let i = 0; i < root.length; i++) root[i] += corr.rootPositions[i];
  return { skeleton: target, fps: source.fps, frameCount: source.frameCount, rotations, rootPositions: root };
}
