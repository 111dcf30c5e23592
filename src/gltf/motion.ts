/**
 * A glTF 2.0 animation as a motion source ({@link readGltfMotion}, format `'gltf'`): a GLB or a .gltf JSON
 * with its `resources`, holding one or more animations. A character file with animations is both a source
 * (here) and a target (`rigFromGltf`).
 *
 * Steps:
 * 1. Choose the animation (`clip`: name or 0-based index, the first by default; unnamed ones are `animation N`).
 * 2. Skeleton nodes: the skin's joints when the file has a skin (as `rigFromGltf` takes them), else the tree of
 *    nodes the animation targets, from their lowest common ancestor ({@link animatedTree}). Names are node
 *    names, made unique.
 * 3. The animation on those nodes (`readNodeMotion`, src/gltf/node-motion.ts): rest = the node pose, as for
 *    targets; resampled to the keys' own rate where their times are regular (e.g. 30, 60, 24 fps), else to
 *    30 fps (a warning says so); LINEAR (slerp / lerp), STEP, CUBICSPLINE (Hermite, quaternions normalised);
 *    metres -> cm; translation channels of non-root joints -> `Motion.translations`; scale channels ignored
 *    (a warning when they leave the rest scale).
 * 4. With a skin, the node pose is checked against the inverse bind matrices (a warning when > 1 cm apart);
 *    a VRM character's humanoid bone map becomes `humanoid`.
 */
import type { Motion, Units, UnitsChoice } from '../types.js';
import { UNIT_SCALE } from '../bvh/units.js';
import type { MotionRead, MotionReader, ReadOptions } from '../source/reader.js';
import { GltfError, readGltf, type GltfDocument } from './container.js';
import {
  bindPoseError, GLTF_UNIT_CM, jointNames, nodeWorldMatrices, skeletonNodes, vrmHumanBones, vrmToCanonical,
} from './rig.js';
import { animationNames, chooseAnimation } from './channels.js';
import { readNodeMotion } from './node-motion.js';

/** The units of every glTF file: the format says metres. */
export const GLTF_UNITS: UnitsChoice = { units: 'm', scale: GLTF_UNIT_CM, detected: false, reason: 'glTF lengths are metres' };

/**
 * The units of a glTF or VRMA file: metres ({@link GLTF_UNITS}), or the units the user gives (for a file
 * written with wrong units); then `motion`'s lengths (computed as metres -> cm) are rescaled in place.
 * @throws TypeError for unknown units
 */
export function applyGltfUnits(motion: Motion, units: Units | undefined): UnitsChoice {
  if (units === undefined) return { ...GLTF_UNITS };
  const scale = UNIT_SCALE[units];
  if (scale === undefined) throw new TypeError(`unknown units '${String(units)}' (use ${Object.keys(UNIT_SCALE).join(', ')})`);
  const k = scale / GLTF_UNIT_CM;
  if (k !== 1) {
    for (const a of [motion.skeleton.offsets, motion.rootPositions, motion.translations]) if (a) for (let i = 0; i < a.length; i++) a[i] *= k;
  }
  return { units, scale, detected: false, reason: 'given' };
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

/** A VRM character's humanoid bone map (VRM 0.x or 1.0) over the skeleton, or undefined (a warning when a bone is not in it). */
function vrmHumanoid(doc: GltfDocument, order: number[], warnings: string[]): Record<string, string> | undefined {
  const vrm = vrmHumanBones(doc.json);
  if (!vrm) return undefined;
  try {
    return vrmToCanonical(vrm.bones, jointNames(doc.json.nodes!, order), new Map(order.map((n, j) => [n, j])), (r) => { throw new Error(r); });
  } catch (e) {
    warnings.push(`the VRM humanoid map is not used: ${(e as Error).message}`);
    return undefined;
  }
}

/**
 * Read one animation of a glTF 2.0 file (GLB, or glTF JSON with `options.resources`) as motion on the file's
 * skeleton (module notes). `unitsChoice` is metres, as the format says, unless `options.units` overrides it.
 * @param bytes the file
 * @param options `fileName` for messages, `clip` (name or 0-based index), `maxFrames`, `resources`, `units`
 * @returns a {@link MotionRead} with format `'gltf'`, every animation's name in `clips`, and `humanoid` for a
 *   VRM character (its humanoid bone map)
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
  const humanoid = vrmHumanoid(doc, order, warnings);
  const unitsChoice = applyGltfUnits(read.motion, options.units);
  return { format: 'gltf', motion: read.motion, unitsChoice, warnings, clips, clipIndex, ...(humanoid ? { humanoid } : {}) };
}) satisfies MotionReader;
