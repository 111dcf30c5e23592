/**
 * Network input features and output decoding (docs/ARCHITECTURE.md, "Network features").
 *
 * Per frame t, 223 channels for 22 joints, in this order:
 *  - p (66): `inv(G_root) * (pos_j - pos_root)`, FK of the source rotations on the source skeleton, cm;
 *  - q (88): local unit quaternions (w, x, y, z), the root's global, sign chosen with w >= 0;
 *  - r (3):  `(x - x0, y, z - z0) / L(source)`, (x0, z0) the first frame's horizontal root position;
 *  - s (66): the target's canonical offsets, root row zero, cm (the same for every frame).
 * Output per frame (91): q (88, raw, normalised here per joint) then r (3, root in L(target)).
 * L is the model's root length scale (model.json `rootNormalisation`): the rest hip height (`'hip'`) or the
 * body height H (`'height'`, the paper's).
 */
import { JOINT_COUNT } from '../contract.js';
import { forwardKinematics, type FkResult } from '../math/fk.js';
import { qnormalizeAll } from '../math/quat.js';
import { height, hipHeight } from '../skeleton/height.js';
import type { Motion, Skeleton } from '../types.js';

/** The root length scale L(s) in cm: hip height for `'hip'`, body height H for `'height'`. */
export function rootScale(skeleton: Skeleton, rootNormalisation: 'hip' | 'height' = 'height'): number {
  return rootNormalisation === 'hip' ? hipHeight(skeleton) : height(skeleton);
}

/** Number of canonical joints the features are built for (the contract's joint count). */
export const FEATURE_JOINTS = JOINT_COUNT;
/** Input channels per frame: 3J + 4J + 3 + 3J. */
export const INPUT_CHANNELS = 3 * FEATURE_JOINTS + 4 * FEATURE_JOINTS + 3 + 3 * FEATURE_JOINTS;
/** Output channels per frame: 4J + 3. */
export const OUTPUT_CHANNELS = 4 * FEATURE_JOINTS + 3;

/** Frames per FK chunk, so temporaries stay small for long clips. */
const FK_CHUNK = 4096;
const IDENTITY = new Float32Array([1, 0, 0, 0]);

/** Input features of a clip plus the horizontal origin needed to decode the output. */
export interface InputFeatures {
  /** `[T, 223]` float32, frame-major. */
  features: Float32Array;
  /** First frame's horizontal root position `[x0, z0]` in cm. */
  origin: [number, number];
}

function checkMotion(m: Motion, what: string): void {
  const J = m.skeleton.parents.length;
  if (J !== FEATURE_JOINTS) throw new Error(`${what}: expected a canonical ${FEATURE_JOINTS}-joint skeleton, got ${J} joints`);
  const F = m.frameCount;
  if (!Number.isInteger(F) || F < 1) throw new Error(`${what}: frameCount must be a positive integer, got ${F}`);
  if (m.rotations.length !== F * J * 4) throw new Error(`${what}: rotations must be [${F}, ${J}, 4], got length ${m.rotations.length}`);
  if (m.rootPositions.length !== F * 3) throw new Error(`${what}: rootPositions must be [${F}, 3], got length ${m.rootPositions.length}`);
}

/**
 * Build the network input of a canonical clip for a target skeleton.
 * @param source canonical 22-joint motion (rotations `[T, 22, 4]`, rootPositions `[T, 3]`).
 * @param targetOffsets the target's canonical offsets `[22 * 3]` in cm (its root row is ignored and written as 0).
 * @param rootNormalisation the model's root length scale (model.json `rootNormalisation`).
 * @returns features `[T, 223]` (not normalised) and the origin `[x0, z0]`.
 */
export function buildInputFeatures(
  source: Motion, targetOffsets: Float32Array, rootNormalisation: 'hip' | 'height' = 'height',
): InputFeatures {
  checkMotion(source, 'buildInputFeatures');
  const J = FEATURE_JOINTS;
  if (targetOffsets.length !== J * 3) throw new Error(`buildInputFeatures: targetOffsets must be [${J}, 3], got length ${targetOffsets.length}`);
  const T = source.frameCount;
  const C = INPUT_CHANNELS;
  const H = rootScale(source.skeleton, rootNormalisation); // L(source), cm
  if (!(H > 0)) throw new Error(`buildInputFeatures: source ${rootNormalisation === 'hip' ? 'hip height' : 'height'} must be > 0, got ${H}`);
  const { parents, offsets } = source.skeleton;
  const rot = source.rotations, root = source.rootPositions, tr = source.translations;
  const x0 = root[0], z0 = root[2];
  const features = new Float32Array(T * C);
  const oP = 0, oQ = 3 * J, oR = 7 * J, oS = 7 * J + 3;

  // s: the same for every frame.
  const s = new Float32Array(3 * J);
  s.set(targetOffsets.subarray(3), 3);

  // p is computed by FK with the root at the origin and an identity root rotation, which gives
  // inv(G_root) * (pos_j - pos_root) directly (no cancellation against large world positions).
  const chunk = Math.min(T, FK_CHUNK);
  const fk: FkResult = { positions: new Float32Array(chunk * J * 3), globals: new Float32Array(chunk * J * 4) };
  const localRot = new Float32Array(chunk * J * 4); // [chunk, J, 4]
  const zeroRoot = new Float32Array(chunk * 3); // [chunk, 3]
  for (let f0 = 0; f0 < T; f0 += chunk) {
    const n = Math.min(chunk, T - f0);
    const out: FkResult = n === chunk ? fk
      : { positions: fk.positions.subarray(0, n * J * 3), globals: fk.globals.subarray(0, n * J * 4) };
    const lr = localRot.subarray(0, n * J * 4);
    lr.set(rot.subarray(f0 * J * 4, (f0 + n) * J * 4));
    for (let i = 0; i < n; i++) lr.set(IDENTITY, i * J * 4);
    forwardKinematics(
      parents, offsets, lr, zeroRoot.subarray(0, n * 3),
      tr ? tr.subarray(f0 * J * 3, (f0 + n) * J * 3) : undefined,
      out,
    );
    const pos = out.positions;
    for (let i = 0; i < n; i++) {
      const f = f0 + i;
      const base = f * C;
      features.set(pos.subarray(i * J * 3, (i + 1) * J * 3), base + oP);
      // q: local quaternions with w >= 0.
      const qb = f * J * 4;
      for (let k = 0; k < J * 4; k += 4) {
        const sign = rot[qb + k] < 0 ? -1 : 1;
        const o = base + oQ + k;
        features[o] = sign * rot[qb + k];
        features[o + 1] = sign * rot[qb + k + 1];
        features[o + 2] = sign * rot[qb + k + 2];
        features[o + 3] = sign * rot[qb + k + 3];
      }
      // r: root position relative to the first frame's horizontal position, in L(source).
      features[base + oR] = (root[f * 3] - x0) / H;
      features[base + oR + 1] = root[f * 3 + 1] / H;
      features[base + oR + 2] = (root[f * 3 + 2] - z0) / H;
      features.set(s, base + oS);
    }
  }
  return { features, origin: [x0, z0] };
}

/**
 * Normalise features in place: `x = (x - mean) / std` per channel, then clamped to `[-clip, clip]` per channel
 * where `clip` is given (the bundle's limits, Infinity for channels it does not clip). Python's
 * `training.features.normalise` computes the same.
 * @param features `[T, C]` float32.
 * @param mean `[C]`.
 * @param std `[C]` (all non-zero).
 * @param clip optional `[C]` limits (> 0, Infinity for none).
 * @returns `features`.
 */
export function normaliseFeatures(
  features: Float32Array, mean: ArrayLike<number>, std: ArrayLike<number>, clip?: ArrayLike<number>,
): Float32Array {
  const C = mean.length;
  if (std.length !== C) throw new Error(`normaliseFeatures: mean has ${C} channels but std has ${std.length}`);
  if (clip && clip.length !== C) throw new Error(`normaliseFeatures: mean has ${C} channels but clip has ${clip.length}`);
  if (features.length % C !== 0) throw new Error(`normaliseFeatures: features length ${features.length} is not a multiple of ${C}`);
  const inv = new Float64Array(C);
  const hi = new Float64Array(C).fill(Infinity);
  for (let c = 0; c < C; c++) {
    inv[c] = 1 / std[c];
    if (clip) hi[c] = clip[c];
  }
  for (let i = 0; i < features.length; i += C) {
    for (let c = 0; c < C; c++) {
      const z = (features[i + c] - mean[c]) * inv[c];
      features[i + c] = z > hi[c] ? hi[c] : z < -hi[c] ? -hi[c] : z;
    }
  }
  return features;
}

/**
 * Decode the network output into a canonical motion on the target skeleton.
 * @param y `[T, 91]`: q (88, raw) then r (3, root position in target heights).
 * @param target canonical 22-joint target skeleton.
 * @param origin `[x0, z0]` from {@link buildInputFeatures}.
 * @param fps frame rate of `y` (the model fps).
 * @param rootNormalisation the model's root length scale (model.json `rootNormalisation`).
 * @returns motion with rotations `[T, 22, 4]` (each quaternion normalised; a zero one becomes identity)
 *   and rootPositions `[T, 3]` = `r * L(target) + (x0, 0, z0)`.
 */
export function decodeOutput(
  y: Float32Array, target: Skeleton, origin: [number, number], fps: number,
  rootNormalisation: 'hip' | 'height' = 'height',
): Motion {
  const J = FEATURE_JOINTS;
  if (target.parents.length !== J) throw new Error(`decodeOutput: expected a canonical ${J}-joint target, got ${target.parents.length} joints`);
  const C = OUTPUT_CHANNELS;
  if (y.length % C !== 0) throw new Error(`decodeOutput: output length ${y.length} is not a multiple of ${C}`);
  const T = y.length / C;
  const H = rootScale(target, rootNormalisation); // L(target), cm
  const rotations = new Float32Array(T * J * 4);
  const rootPositions = new Float32Array(T * 3);
  for (let t = 0; t < T; t++) {
    rotations.set(y.subarray(t * C, t * C + 4 * J), t * J * 4);
    const r = t * C + 4 * J;
    rootPositions[t * 3] = y[r] * H + origin[0];
    rootPositions[t * 3 + 1] = y[r + 1] * H;
    rootPositions[t * 3 + 2] = y[r + 2] * H + origin[1];
  }
  qnormalizeAll(rotations);
  return { skeleton: target, fps, frameCount: T, rotations, rootPositions };
}

/**
 * The reference target of a self-referenced model (model.json `selfReference`; docs/ARCHITECTURE.md, "Self
 * reference"): the source's canonical offsets scaled to the target's size, `offsets(source) * L(target) /
 * L(source)` with L the model's root length scale (the same L as the r features), root row zero. For a target
 * that is the source scaled uniformly it is the target's own s, so the network's correction cancels.
 * @param source the source's canonical skeleton.
 * @param target the target's canonical skeleton.
 * @param rootNormalisation the model's root length scale (model.json `rootNormalisation`).
 * @returns `[22 * 3]` cm (the graph's `s_ref` input for one clip).
 */
export function referenceOffsets(source: Skeleton, target: Skeleton, rootNormalisation: 'hip' | 'height' = 'height'): Float32Array {
  const J = FEATURE_JOINTS;
  if (source.offsets.length !== 3 * J || target.offsets.length !== 3 * J) {
    throw new Error(`referenceOffsets: expected canonical ${J}-joint skeletons, got ${source.offsets.length / 3} and ${target.offsets.length / 3} joints`);
  }
  const ls = rootScale(source, rootNormalisation), lt = rootScale(target, rootNormalisation);
  if (!(ls > 0) || !(lt > 0)) throw new Error(`referenceOffsets: root scales must be > 0, got source ${ls} and target ${lt} cm`);
  const k = lt / ls;
  const out = new Float32Array(3 * J);
  for (let i = 3; i < 3 * J; i++) out[i] = source.offsets[i] * k;
  return out;
}
