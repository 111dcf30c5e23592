/**
 * Batched forward kinematics over all frames at once.
 *
 * global_j = global_parent * local_j;  pos_j = pos_parent + rotate(global_parent, translation_j).
 * Quaternions (w, x, y, z); parents[j] < j; joint 0 is the root.
 */
import type { Motion } from '../skeleton/types.js';
import { qmulAt, qrotAt } from './quat.js';

/** The result of {@link forwardKinematics}. */
export interface FkResult {
  /** World positions `[F, J, 3]`. */
  positions: Float32Array;
  /** World rotations `[F, J, 4]`. */
  globals: Float32Array;
}

/**
 * @param parents  `[J]` parent indices, -1 for the root.
 * @param offsets  `[J, 3]` rest offsets (used for every non-root joint unless `translations` is given).
 * @param rotations `[F, J, 4]` local rotations (root: global).
 * @param rootPositions `[F, 3]` root world positions.
 * @param translations optional `[F, J, 3]` per-frame local translations replacing `offsets` (index 0 ignored).
 */
export function forwardKinematics(
  parents: ArrayLike<number>,
  offsets: ArrayLike<number>,
  rotations: ArrayLike<number>,
  rootPositions: ArrayLike<number>,
  translations?: ArrayLike<number>,
  out?: FkResult,
): FkResult {
  const J = parents.length;
  const F = Math.floor(rotations.length / (J * 4));
  if (rotations.length !== F * J * 4) throw new Error(`rotations length ${rotations.length} is not F*${J}*4`);
  if (rootPositions.length < F * 3) throw new Error(`rootPositions has ${rootPositions.length / 3} frames, expected ${F}`);
  const positions = out?.positions ?? new Float32Array(F * J * 3);
  const globals = out?.globals ?? new Float32Array(F * J * 4);
  const tmp = new Float64Array(3);
  for (let f = 0; f < F; f++) {
    const qb = f * J * 4, pb = f * J * 3;
    for (let j = 0; j < J; j++) {
      const p = parents[j];
      const gq = qb + j * 4, gp = pb + j * 3;
      if (p < 0) {
        globals[gq] = rotations[gq]; globals[gq + 1] = rotations[gq + 1];
        globals[gq + 2] = rotations[gq + 2]; globals[gq + 3] = rotations[gq + 3];
        positions[gp] = rootPositions[f * 3];
        positions[gp + 1] = rootPositions[f * 3 + 1];
        positions[gp + 2] = rootPositions[f * 3 + 2];
        continue;
      }
      const pq = qb + p * 4, pp = pb + p * 3;
      qmulAt(globals, gq, globals, pq, rotations, gq);
      if (translations) qrotAt(tmp, 0, globals, pq, translations, gp);
      else qrotAt(tmp, 0, globals, pq, offsets, j * 3);
      positions[gp] = positions[pp] + tmp[0];
      positions[gp + 1] = positions[pp + 1] + tmp[1];
      positions[gp + 2] = positions[pp + 2] + tmp[2];
    }
  }
  return { positions, globals };
}

/** Rest-pose world positions `[J, 3]` (identity rotations, root at the origin). */
export function restPositions(parents: ArrayLike<number>, offsets: ArrayLike<number>): Float32Array {
  const J = parents.length;
  const pos = new Float32Array(J * 3);
  for (let j = 1; j < J; j++) {
    const p = parents[j];
    for (let k = 0; k < 3; k++) pos[j * 3 + k] = pos[p * 3 + k] + offsets[j * 3 + k];
  }
  return pos;
}

/** World positions `[F, J, 3]` of a motion (its skeleton, rotations, root path and translations, if any). */
export function motionPositions(m: Motion): Float32Array {
  const s = m.skeleton;
  return forwardKinematics(s.parents, s.offsets, m.rotations, m.rootPositions, m.translations).positions;
}
