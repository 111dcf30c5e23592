/**
 * Batched forward kinematics over all frames at once.
 *
 * global_j = global_parent * local_j;  pos_j = pos_parent + rotate(global_parent, translation_j).
 * Quaternions (w, x, y, z); parents[j] < j; joint 0 is the root.
 */
import type { Motion } from '../types.js';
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
  // qmulAt and qrotAt written out (same expressions, same order, so the same float32 results): the shared
  // helpers see every array type of the library and their element loads go polymorphic; here they are not.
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
      // global_j = global_p * local_j
      const aw = globals[pq], ax = globals[pq + 1], ay = globals[pq + 2], az = globals[pq + 3];
      const bw = rotations[gq], bx = rotations[gq + 1], by = rotations[gq + 2], bz = rotations[gq + 3];
      globals[gq] = aw * bw - ax * bx - ay * by - az * bz;
      globals[gq + 1] = aw * bx + ax * bw + ay * bz - az * by;
      globals[gq + 2] = aw * by - ax * bz + ay * bw + az * bx;
      globals[gq + 3] = aw * bz + ax * by - ay * bx + az * bw;
      // pos_j = pos_p + rotate(global_p, t_j)
      let vx: number, vy: number, vz: number;
      if (translations) { vx = translations[gp]; vy = translations[gp + 1]; vz = translations[gp + 2]; }
      else { vx = offsets[j * 3]; vy = offsets[j * 3 + 1]; vz = offsets[j * 3 + 2]; }
      const tx = 2 * (ay * vz - az * vy);
      const ty = 2 * (az * vx - ax * vz);
      const tz = 2 * (ax * vy - ay * vx);
      positions[gp] = positions[pp] + (vx + aw * tx + (ay * tz - az * ty));
      positions[gp + 1] = positions[pp + 1] + (vy + aw * ty + (az * tx - ax * tz));
      positions[gp + 2] = positions[pp + 2] + (vz + aw * tz + (ax * ty - ay * tx));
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

/**
 * World positions `[F, n, 3]` of the joints `which` only, by forward kinematics over just their ancestors: the
 * same numbers as {@link motionPositions} gives at those joints (same operations, float32 storage), for the
 * steps that need a few joints of a long clip (the foot clean-up needs 4 of 22).
 */
export function jointPositions(m: Motion, which: readonly number[]): Float32Array {
  const { parents, offsets } = m.skeleton;
  const J = parents.length, F = m.frameCount, n = which.length;
  const rot = m.rotations, root = m.rootPositions, tr = m.translations;
  const chain: number[] = []; // every joint on a path from the root to one of `which`, in index order
  const on = new Uint8Array(J);
  for (const w of which) {
    if (!(w >= 0 && w < J)) throw new Error(`jointPositions: joint index ${w} is outside 0..${J - 1}`);
    for (let j = w; j >= 0 && !on[j]; j = parents[j]) on[j] = 1;
  }
  for (let j = 0; j < J; j++) if (on[j]) chain.push(j);
  const g = new Float32Array(J * 4), p = new Float32Array(J * 3), tmp = new Float64Array(3);
  const out = new Float32Array(F * n * 3);
  for (let f = 0; f < F; f++) {
    const qb = f * J * 4;
    for (const j of chain) {
      const pj = parents[j];
      if (pj < 0) {
        g[j * 4] = rot[qb + j * 4]; g[j * 4 + 1] = rot[qb + j * 4 + 1]; g[j * 4 + 2] = rot[qb + j * 4 + 2]; g[j * 4 + 3] = rot[qb + j * 4 + 3];
        p[j * 3] = root[f * 3]; p[j * 3 + 1] = root[f * 3 + 1]; p[j * 3 + 2] = root[f * 3 + 2];
        continue;
      }
      qmulAt(g, j * 4, g, pj * 4, rot, qb + j * 4);
      if (tr) qrotAt(tmp, 0, g, pj * 4, tr, (f * J + j) * 3);
      else qrotAt(tmp, 0, g, pj * 4, offsets, j * 3);
      p[j * 3] = p[pj * 3] + tmp[0]; p[j * 3 + 1] = p[pj * 3 + 1] + tmp[1]; p[j * 3 + 2] = p[pj * 3 + 2] + tmp[2];
    }
    for (let k = 0; k < n; k++) {
      const o = (f * n + k) * 3, w = which[k] * 3;
      out[o] = p[w]; out[o + 1] = p[w + 1]; out[o + 2] = p[w + 2];
    }
  }
  return out;
}
