/**
 * One glTF animation on a chosen set of skeleton nodes -> a {@link Motion} in the library's conventions (cm,
 * Y up, local rotations in world-aligned rest frames, the root's global). Used by the glTF and VRMA readers.
 *
 * Steps ({@link readNodeMotion}):
 * 1. Rest skeleton: the node pose (`restSkeleton`: offsets = world rest vectors in cm, W = world rest rotations).
 * 2. Channels ({@link selectChannels}): rotation and translation channels of the skeleton's nodes; channels on
 *    other nodes, non-transform channels and scale channels are ignored, with warnings.
 * 3. Frame grid (`frameGrid`): the keys' own rate where their times are regular, else 30 fps (a warning).
 * 4. Sampling ({@link sampleNodeTransforms}): node-local rotations and translations per frame (LINEAR slerp /
 *    lerp, STEP, CUBICSPLINE Hermite), the node's rest transform where a node has no channel.
 * 5. Conversion ({@link toLibraryMotion}): a joint's local rotation is `W_parent * R_node(t) * inv(W_j)`
 *    (identity in the node pose); the root's uses its parent node's world rotation for W_parent, its position
 *    is its translation through the parent node's world matrix; metres -> cm. Translation channels of other
 *    joints that leave their rest become `Motion.translations` (through the parent's rest world matrix).
 */
import type { Motion, Skeleton } from '../types.js';
import { MAX_BVH_FRAMES } from '../bvh/parse.js';
import { qmulAt } from '../math/quat.js';
import { mat4InvertAffine, mat4Multiply, mat4Rotation, mat4TransformPoint, type Mat4 } from '../math/mat4.js';
import { GltfError, type GltfDocument, type GltfNode } from './container.js';
import { GLTF_UNIT_CM, nodeWorldMatrices, restSkeleton } from './rig.js';
import { readNodeChannels, type NodeChannel } from './channels.js';
import { frameGrid, gridTimes, sampleAt } from './sampler.js';

/** The frame limit when the caller gives none (the BVH reader's). */
export const DEFAULT_MAX_FRAMES = MAX_BVH_FRAMES;

/** How far (cm) a non-root joint's translation channel must leave its rest vector to be kept as motion. */
const TRANSLATION_EPS_CM = 1e-3;

/** Options of {@link readNodeMotion}. */
export interface NodeMotionOptions {
  fileName: string;
  /** Skeleton nodes, parent before child (the first is the root). */
  order: number[];
  /** Animation index and its display name. */
  animation: number;
  name: string;
  /** Largest frame count accepted (default {@link DEFAULT_MAX_FRAMES}). */
  maxFrames?: number;
  /** Whether translation channels of non-root joints are read (VRMA: only hips translate). Default true. */
  jointTranslations?: boolean;
  /** Nodes whose channels are ignored without a warning of their own (the caller warns, e.g. VRMA expressions). */
  quietNodes?: Set<number>;
}

/**
 * One animation on the skeleton nodes `options.order` as a {@link Motion} in cm (module notes).
 * @returns the motion (`rotations` `[F, J, 4]`, `rootPositions` `[F, 3]`, optional `translations` `[F, J, 3]`)
 *   and the warnings (rate chosen, ignored channels, scales, non-uniform scale on the skeleton)
 * @throws GltfError for an animation that moves none of the nodes, a zero-length clip, too many frames, a bad sampler
 */
export async function readNodeMotion(doc: GltfDocument, options: NodeMotionOptions): Promise<{ motion: Motion; warnings: string[] }> {
  const { fileName, order, name } = options;
  const fail = (reason: string): never => { throw new GltfError(fileName, reason); };
  const nodes = doc.json.nodes ?? [];
  // 1. Rest skeleton.
  const { world, parent } = nodeWorldMatrices(doc);
  const rest = restSkeleton(nodes, order, world, parent);
  const warnings = [...rest.warnings];
  // 2. Channels.
  const { channels, skipped } = await readNodeChannels(doc, options.animation, name);
  if (skipped.length) warnings.push(`animation '${name}': ${skipped.join(', ')} channels are ignored (not node transforms)`);
  const used = selectChannels(channels, nodes, order, options, warnings);
  if (!used.length) fail(`animation '${name}' moves none of the skeleton's nodes (it targets no rotation or translation of them)`);
  // 3. Frame grid.
  const grid = frameGrid(used.map((c) => c.times));
  if (grid.frameCount < 2) fail(`animation '${name}' has zero length (every key is at ${grid.start} s)`);
  const maxFrames = options.maxFrames ?? DEFAULT_MAX_FRAMES;
  if (grid.frameCount > maxFrames) {
    fail(`animation '${name}' resamples to ${grid.frameCount} frames at ${+grid.fps.toFixed(4)} fps, more than the limit of ${maxFrames}`);
  }
  if (!grid.regular) warnings.push(`animation '${name}': keys at uneven times, resampled at ${grid.fps} fps`);
  // 4. Sampling.
  const rests = order.map((n) => restLocal(nodes[n], world, parent, n));
  const local = sampleNodeTransforms(used, order, rests, gridTimes(grid));
  // 5. Conversion.
  const motion = toLibraryMotion(rest.skeleton, rest.restWorld, order, world, parent, local, grid.fps);
  return { motion, warnings };
}

/**
 * The channels the motion uses (rotation and translation of skeleton nodes; non-root translations only when
 * `jointTranslations`), with warnings for channels on other nodes and for scale channels that leave the rest scale.
 */
export function selectChannels(channels: NodeChannel[], nodes: GltfNode[], order: number[],
  options: Pick<NodeMotionOptions, 'name' | 'jointTranslations' | 'quietNodes'>, warnings: string[]): NodeChannel[] {
  const jointOfNode = new Map(order.map((n, j) => [n, j]));
  const used: NodeChannel[] = [];
  const outside = new Set<string>();
  let badScale = 0;
  for (const ch of channels) {
    const j = jointOfNode.get(ch.node);
    if (j === undefined) {
      if (!options.quietNodes?.has(ch.node)) outside.add(nodes[ch.node].name ?? `node${ch.node}`);
      continue;
    }
    if (ch.path === 'scale') {
      // Compared with the node's rest scale, which is what the motion keeps (CUBICSPLINE: values, not tangents).
      const restScale = nodes[ch.node].scale ?? [1, 1, 1];
      const cubic = ch.interpolation === 'CUBICSPLINE';
      for (let v = 0; v < ch.values.length; v++) {
        if (!cubic || Math.floor(v / 3) % 3 === 1) badScale = Math.max(badScale, Math.abs(ch.values[v] - restScale[v % 3]));
      }
      continue;
    }
    if (ch.path === 'translation' && j > 0 && options.jointTranslations === false) continue;
    used.push(ch);
  }
  const name = options.name;
  if (outside.size) {
    const list = [...outside];
    warnings.push(`animation '${name}' moves ${list.length} node(s) outside the skeleton, ignored: ${list.slice(0, 8).join(', ')}${list.length > 8 ? ', ...' : ''}`);
  }
  if (badScale > 1e-4) warnings.push(`animation '${name}': scale channels are ignored (they leave the rest scale by up to ${badScale.toPrecision(3)})`);
  return used;
}

/** A node's rest local rotation `[4]` (w, x, y, z) and translation `[3]` (scene units), from `matrix` when it has one. */
export interface RestLocal { r: Float64Array; t: Float64Array }

function restLocal(node: GltfNode, world: Mat4[], parent: Int32Array, n: number): RestLocal {
  const local = parent[n] >= 0 ? mat4Multiply(mat4InvertAffine(world[parent[n]]), world[n]) : world[n];
  const r = node.rotation ?? null;
  const q = r ? Float64Array.of(r[3], r[0], r[1], r[2]) : Float64Array.from(mat4Rotation(local));
  const nq = Math.hypot(q[0], q[1], q[2], q[3]) || 1;
  for (let k = 0; k < 4; k++) q[k] /= nq;
  return { r: q, t: Float64Array.of(local[12], local[13], local[14]) };
}

/** Node-local transforms per frame: `rot` `[F, J, 4]` (w, x, y, z), `pos` `[F, J, 3]` (scene units); `moved[j]` when a non-root joint's translation is animated. */
export interface LocalTransforms { rot: Float64Array; pos: Float64Array; moved: Uint8Array; frameCount: number }

/** Sample every used channel at the frame times `at` `[F]` (s) over the nodes' rest transforms. */
export function sampleNodeTransforms(used: NodeChannel[], order: number[], rests: RestLocal[], at: Float64Array): LocalTransforms {
  const J = order.length, F = at.length;
  const jointOfNode = new Map(order.map((n, j) => [n, j]));
  const rot = new Float64Array(F * J * 4);
  const pos = new Float64Array(F * J * 3);
  rests.forEach(({ r, t }, j) => {
    for (let f = 0; f < F; f++) { rot.set(r, (f * J + j) * 4); pos.set(t, (f * J + j) * 3); }
  });
  const moved = new Uint8Array(J);
  for (const ch of used) {
    const j = jointOfNode.get(ch.node)!;
    const s = sampleAt(ch.times, ch.values, ch.components, ch.interpolation, at, ch.path === 'rotation');
    if (ch.path === 'rotation') {
      for (let f = 0; f < F; f++) {
        const o = (f * J + j) * 4, i = f * 4;
        const n = Math.hypot(s[i], s[i + 1], s[i + 2], s[i + 3]) || 1;
        rot[o] = s[i + 3] / n; rot[o + 1] = s[i] / n; rot[o + 2] = s[i + 1] / n; rot[o + 3] = s[i + 2] / n;
      }
    } else {
      for (let f = 0; f < F; f++) for (let k = 0; k < 3; k++) pos[(f * J + j) * 3 + k] = s[f * 3 + k];
      if (j > 0) moved[j] = 1;
    }
  }
  return { rot, pos, moved, frameCount: F };
}

/** Node-local transforms -> the library's motion (module notes, step 5), cm. */
export function toLibraryMotion(skeleton: Skeleton, restWorld: Float64Array, order: number[], world: Mat4[], parent: Int32Array,
  local: LocalTransforms, fps: number): Motion {
  const J = order.length, F = local.frameCount;
  const rootParent = parent[order[0]];
  const parentWorld = rootParent >= 0 ? world[rootParent] : null;
  const parentRot = parentWorld ? Float64Array.from(mat4Rotation(parentWorld)) : Float64Array.of(1, 0, 0, 0);
  const W = restWorld;
  const invW = new Float64Array(J * 4);
  for (let j = 0; j < J; j++) { invW[j * 4] = W[j * 4]; for (let k = 1; k < 4; k++) invW[j * 4 + k] = -W[j * 4 + k]; }
  const rotations = new Float32Array(F * J * 4);
  const rootPositions = new Float32Array(F * 3);
  const tmp = new Float64Array(4), q = new Float64Array(4);
  for (let f = 0; f < F; f++) {
    for (let j = 0; j < J; j++) {
      const p = skeleton.parents[j];
      qmulAt(tmp, 0, p >= 0 ? W : parentRot, p >= 0 ? p * 4 : 0, local.rot, (f * J + j) * 4);
      qmulAt(q, 0, tmp, 0, invW, j * 4);
      // Keep each joint on one hemisphere from frame to frame.
      const o = (f * J + j) * 4, prev = o - J * 4;
      const flip = f > 0 && rotations[prev] * q[0] + rotations[prev + 1] * q[1] + rotations[prev + 2] * q[2] + rotations[prev + 3] * q[3] < 0;
      for (let k = 0; k < 4; k++) rotations[o + k] = flip ? -q[k] : q[k];
    }
    const t = local.pos.subarray(f * J * 3, f * J * 3 + 3);
    const w = parentWorld ? mat4TransformPoint(parentWorld, t) : [t[0], t[1], t[2]];
    for (let k = 0; k < 3; k++) rootPositions[f * 3 + k] = w[k] * GLTF_UNIT_CM;
  }
  const motion: Motion = { skeleton, fps, frameCount: F, rotations, rootPositions };
  const translations = jointTranslations(skeleton, order, world, local);
  if (translations) motion.translations = translations;
  return motion;
}

/**
 * Per-frame translations `[F, J, 3]` (cm, world-aligned rest frame of the parent) when a non-root joint's
 * translation channel leaves its rest vector, else undefined. Row j = parent's rest world linear part * t_j(t);
 * rows of joints without a translation channel (and row 0) hold the rest offsets.
 */
function jointTranslations(skeleton: Skeleton, order: number[], world: Mat4[], local: LocalTransforms): Float32Array | undefined {
  const J = order.length, F = local.frameCount;
  if (!local.moved.some((m) => m)) return undefined;
  const out = new Float32Array(F * J * 3);
  let leaves = false;
  for (let f = 0; f < F; f++) {
    for (let j = 0; j < J; j++) {
      const o = (f * J + j) * 3;
      if (j === 0 || !local.moved[j]) { for (let k = 0; k < 3; k++) out[o + k] = skeleton.offsets[j * 3 + k]; continue; }
      const m = world[order[skeleton.parents[j]]];
      const x = local.pos[o], y = local.pos[o + 1], z = local.pos[o + 2];
      for (let k = 0; k < 3; k++) {
        out[o + k] = (m[k] * x + m[4 + k] * y + m[8 + k] * z) * GLTF_UNIT_CM;
        if (Math.abs(out[o + k] - skeleton.offsets[j * 3 + k]) > TRANSLATION_EPS_CM) leaves = true;
      }
    }
  }
  return leaves ? out : undefined;
}
