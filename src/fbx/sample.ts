/**
 * An FBXLoader clip sampled at the file's frame rate, and the world poses turned into the library's motion.
 *
 * Sampling: every track of the clip (bones, Nulls, the armature node alike) is evaluated with its own
 * interpolant at t_f = t_start + f / fps, f = 0..F-1 (F = round(keys span * fps) + 1), written into its node,
 * and the scene's world matrices are updated; a joint's world matrix then holds everything above it
 * (armature node, unit-scale nodes, pre/post rotations, pivots, the loader's Z-up correction).
 *
 * Motion (library conventions, zero rotation = the rest pose with world-aligned frames, as in BVH):
 *   W_j rest world rotation, G_j(t) world rotation, P_j world position (cm = file units * scale);
 *   Q_j = G_j W_j^-1 (global), rotation_j = Q_parent^-1 Q_j (root: Q_0), rootPosition = P_0,
 *   offset_j = P_j^rest - P_parent^rest, and when some joint's distance from its parent changes over the clip,
 *   translations_j(t) = Q_parent^-1 (P_j - P_parent), so FK gives the file's world positions in every frame.
 */
import { Matrix4, PropertyBinding, type Interpolant, Quaternion, Vector3, type AnimationClip, type Object3D } from 'three';
import { MAX_BVH_FRAMES } from '../bvh/parse.js';
import type { Motion } from '../types.js';
import { FbxError } from './error.js';
import type { FbxJoints } from './joints.js';

/** The frames to sample. */
export interface FrameGrid { start: number; frameCount: number; fps: number }

/**
 * Frames covering the clip's keys.
 * @param maxFrames largest frame count accepted (default: BVH's limit, MAX_BVH_FRAMES)
 * @throws {FbxError} zero-length clip, non-finite keys, more frames than the limit
 */
export function frameGrid(clip: AnimationClip, fps: number, fileName: string, maxFrames?: number): FrameGrid {
  let t0 = Infinity, t1 = -Infinity;
  for (const track of clip.tracks) {
    for (let i = 0; i < track.values.length; i++) {
      if (!Number.isFinite(track.values[i])) throw new FbxError(fileName, `animation "${clip.name}" has a non-numeric key (NaN or infinite) in track ${track.name}`);
    }
    const n = track.times.length;
    if (n === 0) continue;
    if (!Number.isFinite(track.times[0]) || !Number.isFinite(track.times[n - 1])) throw new FbxError(fileName, `animation "${clip.name}" has a non-numeric key time in track ${track.name}`);
    t0 = Math.min(t0, track.times[0]); t1 = Math.max(t1, track.times[n - 1]);
  }
  if (!(t1 > t0)) throw new FbxError(fileName, `animation "${clip.name}" has zero length (${clip.tracks.length ? 'all keys at one time' : 'no keys'})`);
  const frameCount = Math.round((t1 - t0) * fps) + 1;
  const limit = maxFrames ?? MAX_BVH_FRAMES;
  if (!(frameCount <= limit)) {
    throw new FbxError(fileName, `animation "${clip.name}" spans ${frameCount} frames (${(t1 - t0).toFixed(3)} s at ${+fps.toFixed(3)} fps), above the limit of ${limit} frames per clip${maxFrames === undefined ? ' (the library takes a larger maxFrames)' : ''}`);
  }
  return { start: t0, frameCount, fps };
}

/** Per-track evaluation bound to its node's property. */
function bindTracks(root: Object3D, clip: AnimationClip): ((t: number) => void)[] {
  const out: ((t: number) => void)[] = [];
  for (const track of clip.tracks) {
    const { nodeName, propertyName } = PropertyBinding.parseTrackName(track.name);
    const node = PropertyBinding.findNode(root, nodeName) as Object3D | null;
    if (!node || !(propertyName === 'position' || propertyName === 'quaternion' || propertyName === 'scale')) continue;
    // createInterpolant is set by setInterpolation at run time (three's types omit it)
    const interp = (track as unknown as { createInterpolant(): Interpolant }).createInterpolant();
    const target = node[propertyName];
    out.push((t) => { const v = interp.evaluate(t); target.fromArray(v as unknown as number[]); });
  }
  return out;
}

/**
 * Sample the clip and build the motion on the joints.
 * @param scale file units -> cm
 */
export function sampleMotion(root: Object3D, clip: AnimationClip, joints: FbxJoints, grid: FrameGrid, scale: number): Motion {
  const { objects, parents } = joints;
  const J = objects.length, F = grid.frameCount;
  // Step 1: rest world rotations (inverse) and positions.
  const m = new Matrix4(), p = new Vector3(), q = new Quaternion(), s = new Vector3();
  const restInv: Quaternion[] = [], restPos: Vector3[] = [];
  for (let j = 0; j < J; j++) {
    m.fromArray(joints.restWorld, j * 16).decompose(p, q, s);
    restInv.push(q.clone().normalize().invert()); restPos.push(p.clone().multiplyScalar(scale));
  }
  const offsets = new Float32Array(J * 3);
  for (let j = 0; j < J; j++) {
    const d = parents[j] < 0 ? restPos[j] : restPos[j].clone().sub(restPos[parents[j]]);
    offsets.set([d.x, d.y, d.z], j * 3);
  }
  // Step 2: world poses per frame -> global rotations Q and positions.
  const apply = bindTracks(root, clip);
  const rotations = new Float32Array(F * J * 4), rootPositions = new Float32Array(F * 3), translations = new Float32Array(F * J * 3);
  const Q = objects.map(() => new Quaternion()), P = objects.map(() => new Vector3());
  const prev = new Float64Array(J * 4);
  const local = new Quaternion(), inv = new Quaternion(), d = new Vector3();
  let maxShift = 0;
  for (let f = 0; f < F; f++) {
    const t = grid.start + f / grid.fps;
    for (const a of apply) a(t);
    root.updateMatrixWorld(true);
    for (let j = 0; j < J; j++) {
      objects[j].matrixWorld.decompose(P[j], q, s);
      P[j].multiplyScalar(scale);
      Q[j].copy(q.normalize()).multiply(restInv[j]);
    }
    for (let j = 0; j < J; j++) {
      const pj = parents[j];
      if (pj < 0) { local.copy(Q[j]); rootPositions.set([P[j].x, P[j].y, P[j].z], f * 3); }
      else {
        inv.copy(Q[pj]).invert();
        local.copy(inv).multiply(Q[j]);
        d.copy(P[j]).sub(P[pj]).applyQuaternion(inv);
        translations.set([d.x, d.y, d.z], (f * J + j) * 3);
        maxShift = Math.max(maxShift, Math.abs(d.x - offsets[j * 3]), Math.abs(d.y - offsets[j * 3 + 1]), Math.abs(d.z - offsets[j * 3 + 2]));
      }
      // keep each joint's quaternions on one hemisphere from frame to frame
      const sign = f > 0 && local.w * prev[j * 4] + local.x * prev[j * 4 + 1] + local.y * prev[j * 4 + 2] + local.z * prev[j * 4 + 3] < 0 ? -1 : 1;
      const o = (f * J + j) * 4;
      rotations[o] = sign * local.w; rotations[o + 1] = sign * local.x; rotations[o + 2] = sign * local.y; rotations[o + 3] = sign * local.z;
      prev[j * 4] = rotations[o]; prev[j * 4 + 1] = rotations[o + 1]; prev[j * 4 + 2] = rotations[o + 2]; prev[j * 4 + 3] = rotations[o + 3];
    }
  }
  // Step 3: translations only when some bone changes length or direction in its parent's frame.
  const skeleton = { names: joints.names.slice(), parents: Int32Array.from(parents), offsets };
  const motion: Motion = { skeleton, fps: grid.fps, frameCount: F, rotations, rootPositions };
  if (maxShift > TRANSLATION_TOLERANCE_CM) motion.translations = translations;
  return motion;
}

/** Largest change (cm) of a joint's local translation that still counts as "not animated" (float noise). */
export const TRANSLATION_TOLERANCE_CM = 1e-3;
