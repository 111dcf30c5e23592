/**
 * A glTF 2.0 animation as a motion source ({@link readGltfMotion}, format `'gltf'`): a GLB or a .gltf JSON
 * with its `resources`, holding one or more animations. A character file with animations is both a source
 * (here) and a target (`rigFromGltf`).
 *
 * Steps:
 * 1. Choose the animation (`clip`: name or 0-based index, the first by default; unnamed ones are `animation N`).
 * 2. Skeleton nodes: the skin's joints when the file has a skin (as `rigFromGltf` takes them), else the tree of
 *    nodes the animation targets, from their lowest common ancestor. Names are node names, made unique.
 * 3. Rest pose: the node pose, as for targets (offsets = world rest vectors in cm, zero rotation = node pose),
 *    checked against the inverse bind matrices when there is a skin (a warning when they differ by > 1 cm).
 * 4. Resample to a fixed rate ({@link frameGrid}: the keys' own rate when their spacing is regular, e.g. 30, 60,
 *    24 fps, else 30 fps, said in a warning): LINEAR (slerp / lerp), STEP, CUBICSPLINE (Hermite, quaternions
 *    normalised).
 * 5. Node transforms -> the library's motion: with W the world rest rotations, a joint's local rotation is
 *    `W_parent * R_node(t) * inv(W_j)` (identity in the node pose); the root's is the same with its parent
 *    node's world rotation for W_parent, its position the root node's translation through its parent node's
 *    world matrix. Metres -> cm. Translation channels on other joints that leave their rest go to
 *    `Motion.translations` (rest vector through the parent's rest world matrix). Scale channels are ignored
 *    (a warning when they are not 1).
 */
import type { Motion, Skeleton, UnitsChoice } from '../types.js';
import type { MotionRead, MotionReader, ReadOptions } from '../source/reader.js';
import { mat4InvertAffine, mat4Multiply, mat4Rotation, mat4TransformPoint, type Mat4 } from '../math/mat4.js';
import { GltfError, readGltf, type GltfDocument } from './container.js';
import { bindPoseError, GLTF_UNIT_CM, nodeWorldMatrices, restSkeleton, skeletonNodes } from './rig.js';
import { animationNames, chooseAnimation, readNodeChannels, type NodeChannel } from './channels.js';
import { frameGrid, gridTimes, sampleAt } from './sampler.js';

/** The units of every glTF file: the format says metres. */
export const GLTF_UNITS: UnitsChoice = { units: 'm', scale: GLTF_UNIT_CM, detected: false, reason: 'glTF lengths are metres' };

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
  maxFrames?: number;
  /** Whether translation channels of non-root joints are read (VRMA: only hips translate). Default true. */
  jointTranslations?: boolean;
  /** Nodes whose channels are ignored without a warning of their own (the caller warns, e.g. VRMA expressions). */
  quietNodes?: Set<number>;
}

/** The rest local rotation (w, x, y, z) and translation of a node (decomposed from `matrix` when it has one). */
function restLocal(doc: GltfDocument, world: Mat4[], parent: Int32Array, n: number): { r: Float64Array; t: Float64Array } {
  const node = doc.json.nodes![n];
  const local = parent[n] >= 0 ? mat4Multiply(mat4InvertAffine(world[parent[n]]), world[n]) : world[n];
  const r = node.rotation ?? null;
  const q = r ? Float64Array.of(r[3], r[0], r[1], r[2]) : Float64Array.from(mat4Rotation(local));
  const nq = Math.hypot(q[0], q[1], q[2], q[3]) || 1;
  for (let k = 0; k < 4; k++) q[k] /= nq;
  return { r: q, t: Float64Array.of(local[12], local[13], local[14]) };
}

/** Hamilton product a * b of (w, x, y, z) quaternions into out[o]. */
function qmul(out: Float64Array | Float32Array, o: number, a: ArrayLike<number>, ia: number, b: ArrayLike<number>, ib: number): void {
  const aw = a[ia], ax = a[ia + 1], ay = a[ia + 2], az = a[ia + 3];
  const bw = b[ib], bx = b[ib + 1], by = b[ib + 2], bz = b[ib + 3];
  out[o] = aw * bw - ax * bx - ay * by - az * bz;
  out[o + 1] = aw * bx + ax * bw + ay * bz - az * by;
  out[o + 2] = aw * by - ax * bz + ay * bw + az * bx;
  out[o + 3] = aw * bz + ax * by - ay * bx + az * bw;
}

/**
 * One animation on the skeleton nodes `order` as a {@link Motion} in cm (module notes, steps 3-5).
 * @returns the motion `[F, J, ...]` and the warnings (rate chosen, ignored channels, scales)
 * @throws GltfError for an animation that moves none of the nodes, a zero-length clip, too many frames
 */
export async function readNodeMotion(doc: GltfDocument, options: NodeMotionOptions): Promise<{ motion: Motion; warnings: string[] }> {
  const { fileName, order, name } = options;
  const fail = (reason: string): never => { throw new GltfError(fileName, reason); };
  const nodes = doc.json.nodes ?? [];
  const { world, parent } = nodeWorldMatrices(doc);
  const rest = restSkeleton(nodes, order, world, parent);
  const skeleton: Skeleton = rest.skeleton;
  const warnings = [...rest.warnings];
  const J = order.length;
  const jointOfNode = new Map(order.map((n, j) => [n, j]));

  // Channels: the skeleton's, the others noted.
  const { channels, skipped } = await readNodeChannels(doc, options.animation, name);
  if (skipped.length) warnings.push(`animation '${name}': ${skipped.join(', ')} channels are ignored (not node transforms)`);
  const used: NodeChannel[] = [];
  const outside = new Set<string>();
  let badScale = 0;
  const readTranslations = options.jointTranslations ?? true;
  for (const ch of channels) {
    const j = jointOfNode.get(ch.node);
    if (j === undefined) { if (!options.quietNodes?.has(ch.node)) outside.add(nodes[ch.node].name ?? `node${ch.node}`); continue; }
    if (ch.path === 'scale') {
      for (let v = 0; v < ch.values.length; v++) badScale = Math.max(badScale, Math.abs(ch.values[v] - 1));
      continue;
    }
    if (ch.path === 'translation' && j > 0 && !readTranslations) continue;
    used.push(ch);
  }
  if (outside.size) {
    const list = [...outside];
    warnings.push(`animation '${name}' moves ${list.length} node(s) outside the skeleton, ignored: ${list.slice(0, 8).join(', ')}${list.length > 8 ? ', ...' : ''}`);
  }
  if (badScale > 1e-4) warnings.push(`animation '${name}': scale channels are ignored (they differ from 1 by up to ${badScale.toPrecision(3)})`);
  if (!used.length) fail(`animation '${name}' moves none of the skeleton's nodes (it targets no rotation or translation of them)`);

  // Frame grid.
  const grid = frameGrid(used.map((c) => c.times));
  if (grid.frameCount < 2) fail(`animation '${name}' has zero length (every key is at ${grid.start} s)`);
  if (options.maxFrames !== undefined && grid.frameCount > options.maxFrames) {
    fail(`animation '${name}' resamples to ${grid.frameCount} frames at ${+grid.fps.toFixed(4)} fps, more than the limit of ${options.maxFrames}`);
  }
  if (!grid.regular) warnings.push(`animation '${name}': keys at uneven times, resampled at ${grid.fps} fps`);
  const F = grid.frameCount;
  const at = gridTimes(grid);

  // Node-local rotations (w, x, y, z) and translations per frame, rest where not animated.
  const localRot = new Float64Array(F * J * 4);
  const localPos = new Float64Array(F * J * 3);
  order.forEach((n, j) => {
    const { r, t } = restLocal(doc, world, parent, n);
    for (let f = 0; f < F; f++) { localRot.set(r, (f * J + j) * 4); localPos.set(t, (f * J + j) * 3); }
  });
  const moved = new Uint8Array(J);
  for (const ch of used) {
    const j = jointOfNode.get(ch.node)!;
    const s = sampleAt(ch.times, ch.values, ch.components, ch.interpolation, at, ch.path === 'rotation');
    for (let f = 0; f < F; f++) {
      if (ch.path === 'rotation') {
        const o = (f * J + j) * 4, i = f * 4;
        const n = Math.hypot(s[i], s[i + 1], s[i + 2], s[i + 3]) || 1;
        localRot[o] = s[i + 3] / n; localRot[o + 1] = s[i] / n; localRot[o + 2] = s[i + 1] / n; localRot[o + 3] = s[i + 2] / n;
      } else {
        localPos[(f * J + j) * 3] = s[f * 3]; localPos[(f * J + j) * 3 + 1] = s[f * 3 + 1]; localPos[(f * J + j) * 3 + 2] = s[f * 3 + 2];
        if (j > 0) moved[j] = 1;
      }
    }
  }

  // Node transforms -> local rotations in world-aligned rest frames, root path and joint translations (cm).
  const rootParent = parent[order[0]];
  const parentWorld = rootParent >= 0 ? world[rootParent] : null;
  const parentRot = parentWorld ? Float64Array.from(mat4Rotation(parentWorld)) : Float64Array.of(1, 0, 0, 0);
  const W = rest.restWorld;
  const invW = new Float64Array(J * 4);
  for (let j = 0; j < J; j++) { invW[j * 4] = W[j * 4]; for (let k = 1; k < 4; k++) invW[j * 4 + k] = -W[j * 4 + k]; }
  const rotations = new Float32Array(F * J * 4);
  const rootPositions = new Float32Array(F * 3);
  const tmp = new Float64Array(4), q = new Float64Array(4);
  for (let f = 0; f < F; f++) {
    for (let j = 0; j < J; j++) {
      const p = skeleton.parents[j];
      qmul(tmp, 0, p >= 0 ? W : parentRot, p >= 0 ? p * 4 : 0, localRot, (f * J + j) * 4);
      qmul(q, 0, tmp, 0, invW, j * 4);
      // Keep each joint on one hemisphere from frame to frame.
      const o = (f * J + j) * 4;
      const prev = f > 0 ? o - J * 4 : -1;
      const s = prev >= 0 && rotations[prev] * q[0] + rotations[prev + 1] * q[1] + rotations[prev + 2] * q[2] + rotations[prev + 3] * q[3] < 0 ? -1 : 1;
      for (let k = 0; k < 4; k++) rotations[o + k] = s * q[k];
    }
    const t = localPos.subarray(f * J * 3, f * J * 3 + 3);
    const w = parentWorld ? mat4TransformPoint(parentWorld, t) : [t[0], t[1], t[2]];
    for (let k = 0; k < 3; k++) rootPositions[f * 3 + k] = w[k] * GLTF_UNIT_CM;
  }
  const motion: Motion = { skeleton, fps: grid.fps, frameCount: F, rotations, rootPositions };
  const translations = jointTranslations(skeleton, order, world, localPos, moved, F);
  if (translations) motion.translations = translations;
  return { motion, warnings };
}

/**
 * Per-frame translations `[F, J, 3]` (cm, world-aligned rest frames of the parent) when a non-root joint's
 * translation channel leaves its rest vector, else undefined. Row j = parent rest world linear part * t_j.
 */
function jointTranslations(skeleton: Skeleton, order: number[], world: Mat4[], localPos: Float64Array,
  moved: Uint8Array, F: number): Float32Array | undefined {
  const J = order.length;
  if (!moved.some((m) => m)) return undefined;
  const out = new Float32Array(F * J * 3);
  let leaves = false;
  for (let f = 0; f < F; f++) {
    for (let j = 0; j < J; j++) {
      const o = (f * J + j) * 3;
      if (j === 0 || !moved[j]) { for (let k = 0; k < 3; k++) out[o + k] = skeleton.offsets[j * 3 + k]; continue; }
      const m = world[order[skeleton.parents[j]]];
      const x = localPos[o], y = localPos[o + 1], z = localPos[o + 2];
      for (let k = 0; k < 3; k++) {
        out[o + k] = (m[k] * x + m[4 + k] * y + m[8 + k] * z) * GLTF_UNIT_CM;
        if (Math.abs(out[o + k] - skeleton.offsets[j * 3 + k]) > TRANSLATION_EPS_CM) leaves = true;
      }
    }
  }
  return leaves ? out : undefined;
}

/**
 * The nodes an animation's transform channels target, as one tree: from their lowest common ancestor down
 * to every targeted node (parent before child). When they sit in several separate trees, the one with most
 * targeted nodes is kept and a warning says so.
 */
export function animatedTree(doc: GltfDocument, parent: Int32Array, targets: Set<number>, warnings: string[]): number[] {
  const chainOf = (n: number) => { const c: number[] = []; for (let p = n; p >= 0; p = parent[p]) c.unshift(p); return c; };
  const byRoot = new Map<number, number[]>();
  for (const n of targets) {
    const r = chainOf(n)[0];
    if (!byRoot.has(r)) byRoot.set(r, []);
    byRoot.get(r)!.push(n);
  }
  const groups = [...byRoot.values()].sort((a, b) => b.length - a.length);
  if (groups.length > 1) warnings.push(`the animation moves ${groups.length} separate node trees; only the one with ${groups[0].length} of its ${targets.size} nodes is read`);
  const group = groups[0];
  let common = chainOf(group[0]);
  for (const n of group.slice(1)) {
    const c = chainOf(n);
    let k = 0;
    while (k < common.length && k < c.length && common[k] === c[k]) k++;
    common = common.slice(0, k);
  }
  const top = common[common.length - 1];
  const keep = new Set<number>([top]);
  for (const n of group) for (let p = n; p !== top && p >= 0; p = parent[p]) keep.add(p);
  const order: number[] = [];
  const nodes = doc.json.nodes!;
  const walk = (i: number) => { order.push(i); for (const c of nodes[i].children ?? []) if (keep.has(c)) walk(c); };
  walk(top);
  return order;
}

/** Transform channels' target nodes of animation `index` (without reading samplers). */
function targetNodes(doc: GltfDocument, index: number): Set<number> {
  const out = new Set<number>();
  const nodeCount = doc.json.nodes?.length ?? 0;
  for (const ch of doc.json.animations![index].channels ?? []) {
    const n = ch?.target?.node, p = ch?.target?.path;
    if ((p === 'rotation' || p === 'translation') && Number.isInteger(n) && n >= 0 && n < nodeCount) out.add(n);
  }
  return out;
}

/**
 * The animations of a parsed glTF file: their names and the chosen one's index.
 * @throws GltfError when the file has no animation ("as a target it is a character") or no such clip
 */
export function chooseGltfAnimation(doc: GltfDocument, clip: string | number | undefined): { clips: string[]; clipIndex: number } {
  const clips = animationNames(doc.json);
  if (!clips.length) {
    const what = doc.json.skins?.length ? 'as a target it is a character' : 'it holds no motion to read';
    throw new GltfError(doc.fileName, `has no animation; ${what}`);
  }
  return { clips, clipIndex: chooseAnimation(doc.fileName, clips, clip) };
}

/**
 * Read one animation of a glTF 2.0 file (GLB, or glTF JSON with `options.resources`) as motion on the file's
 * skeleton (module notes). `unitsChoice` is always metres (`options.units` is ignored: the format fixes it).
 * @param bytes the file
 * @param options `fileName` for messages, `clip` (name or 0-based index), `maxFrames`, `resources`
 * @returns a {@link MotionRead} with format `'gltf'`, every animation's name in `clips`
 * @throws GltfError (one line, naming the file) for a truncated or malformed file, a file without animation,
 *   an unknown clip, an animation that moves no node, a zero-length clip, non-finite keys
 */
export const readGltfMotion = (async (bytes: Uint8Array, options: ReadOptions): Promise<MotionRead> => {
  const fileName = options.fileName;
  const doc = readGltf(bytes, { fileName, resources: options.resources });
  const { clips, clipIndex } = chooseGltfAnimation(doc, options.clip);
  const name = clips[clipIndex];
  const warnings: string[] = [];
  const { world, parent } = nodeWorldMatrices(doc);
  const skinned = !!doc.json.skins?.some((s) => s.joints?.length);
  let order: number[];
  if (skinned) order = skeletonNodes(doc, parent);
  else {
    const targets = targetNodes(doc, clipIndex);
    if (!targets.size) throw new GltfError(fileName, `has no skeleton: animation '${name}' targets no node's rotation or translation`);
    order = animatedTree(doc, parent, targets, warnings);
  }
  const read = await readNodeMotion(doc, { fileName, order, animation: clipIndex, name, maxFrames: options.maxFrames });
  warnings.push(...read.warnings);
  if (skinned) {
    const err = await bindPoseError(doc, world);
    if (err !== null && err > 1) warnings.push(`the node pose is not the bind pose (joints up to ${err.toFixed(1)} cm apart); the node pose is used as the rest pose`);
  }
  return { format: 'gltf', motion: read.motion, unitsChoice: { ...GLTF_UNITS }, warnings, clips, clipIndex };
}) satisfies MotionReader;
