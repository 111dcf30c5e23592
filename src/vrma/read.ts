/**
 * A VRM Animation file (`.vrma`: a GLB with the extension `VRMC_vrm_animation`) as a motion source
 * ({@link readVrmaMotion}, format `'vrma'`).
 *
 * Steps:
 * 1. Humanoid bones: `VRMC_vrm_animation.humanoid.humanBones.<vrmBone>.node` (VRM 1.0 bone names).
 * 2. Skeleton: the humanoid bones' nodes as one tree from the hips (in-between nodes included), read through
 *    the glTF reader ({@link readNodeMotion}: the rest is the file's node pose, VRMA's T-pose; resampled to a
 *    fixed rate, metres -> cm). Only the hips translate: translation channels of other bones are ignored.
 * 3. `humanoid`: canonical joint -> joint name from the VRM bone table `rigFromGltf` uses (chest is Spine2
 *    unless upperChest exists, then chest is Spine1 and upperChest Spine2).
 * Expression and lookAt tracks are ignored (a warning says so).
 */
import type { MotionRead, MotionReader, ReadOptions } from '../source/reader.js';
import { GltfError, readGltf, type GltfDocument, type GltfJson } from '../gltf/container.js';
import { jointNames, nodeWorldMatrices, vrmToCanonical } from '../gltf/rig.js';
import { applyGltfUnits, chooseGltfAnimation } from '../gltf/motion.js';
import { readNodeMotion } from '../gltf/node-motion.js';

/** The name of the VRM Animation extension. */
export const VRMA_EXTENSION = 'VRMC_vrm_animation';

/** Whether a parsed glTF JSON is a VRM Animation (declares {@link VRMA_EXTENSION}), for content sniffing. */
export function isVrma(json: GltfJson): boolean {
  return !!json.extensions?.[VRMA_EXTENSION] || (Array.isArray(json.extensionsUsed) && json.extensionsUsed.includes(VRMA_EXTENSION));
}

/** VRMA humanoid bone -> node index; expression and lookAt nodes. */
export function vrmaBones(doc: GltfDocument): { bones: Record<string, number>; extraNodes: Set<number> } {
  const fail = (reason: string): never => { throw new GltfError(doc.fileName, reason); };
  const ext = doc.json.extensions?.[VRMA_EXTENSION] ?? fail(`is not a VRM Animation: it has no ${VRMA_EXTENSION} extension`);
  const human = ext.humanoid?.humanBones;
  const nodeCount = doc.json.nodes?.length ?? 0;
  const bones: Record<string, number> = {};
  if (human && typeof human === 'object') {
    for (const [bone, v] of Object.entries(human as Record<string, { node?: unknown }>)) {
      const n = v?.node;
      if (typeof n !== 'number') continue;
      if (!(Number.isInteger(n) && n >= 0 && n < nodeCount)) fail(`VRMA humanoid bone '${bone}' is node ${n}, which does not exist`);
      bones[bone] = n;
    }
  }
  if (!Object.keys(bones).length) fail('is a VRM Animation without humanoid bones (VRMC_vrm_animation.humanoid.humanBones is empty)');
  if (bones.hips === undefined) fail('is a VRM Animation without a hips bone (VRMC_vrm_animation.humanoid.humanBones.hips)');
  const extraNodes = new Set<number>();
  for (const group of [ext.expressions?.preset, ext.expressions?.custom]) {
    if (group && typeof group === 'object') {
      for (const e of Object.values(group as Record<string, { node?: unknown }>)) if (typeof e?.node === 'number') extraNodes.add(e.node);
    }
  }
  if (typeof ext.lookAt?.node === 'number') extraNodes.add(ext.lookAt.node);
  return { bones, extraNodes };
}

/** The humanoid bones' nodes as one tree from the hips, in-between nodes included, parent before child. */
function humanoidTree(doc: GltfDocument, parent: Int32Array, bones: Record<string, number>): number[] {
  const fail = (reason: string): never => { throw new GltfError(doc.fileName, reason); };
  const hips = bones.hips;
  const keep = new Set<number>([hips]);
  for (const [bone, n] of Object.entries(bones)) {
    const path: number[] = [];
    let p = n;
    while (p >= 0 && p !== hips) { path.push(p); p = parent[p]; }
    if (p !== hips) fail(`VRMA humanoid bone '${bone}' (node ${n}) is not below the hips`);
    path.forEach((x) => keep.add(x));
  }
  const order: number[] = [];
  const nodes = doc.json.nodes!;
  const walk = (i: number) => { order.push(i); for (const c of nodes[i].children ?? []) if (keep.has(c)) walk(c); };
  walk(hips);
  return order;
}

/**
 * Read a VRM Animation (.vrma) as motion on its humanoid skeleton (module notes).
 * @param bytes the GLB
 * @param options `fileName` for messages, `clip` (a VRMA normally holds one animation), `maxFrames`, `units`
 *   (metres unless given)
 * @returns a {@link MotionRead} with format `'vrma'` and `humanoid` (canonical joint -> joint name)
 * @throws GltfError (one line, naming the file) for a malformed file, a file without the extension or without
 *   humanoid bones, no animation, an animation that moves none of the bones, a zero-length clip, non-finite keys
 */
export const readVrmaMotion = (async (bytes: Uint8Array, options: ReadOptions): Promise<MotionRead> => {
  const fileName = options.fileName;
  const doc = readGltf(bytes, { fileName, resources: options.resources });
  const { bones, extraNodes } = vrmaBones(doc);
  const { clips, clipIndex } = chooseGltfAnimation(doc, options.clip);
  const name = clips[clipIndex];
  const { parent } = nodeWorldMatrices(doc);
  const order = humanoidTree(doc, parent, bones);
  const read = await readNodeMotion(doc, {
    fileName, order, animation: clipIndex, name, maxFrames: options.maxFrames, jointTranslations: false, quietNodes: extraNodes,
  });
  const warnings = [...read.warnings];
  const animated = new Set((doc.json.animations![clipIndex].channels ?? []).map((c: { target?: { node?: number } }) => c?.target?.node));
  if ([...extraNodes].some((n) => animated.has(n))) warnings.push(`animation '${name}': expression and lookAt tracks are ignored`);
  const names = jointNames(doc.json.nodes!, order);
  const jointOfNode = new Map(order.map((n, j) => [n, j]));
  const humanoid = vrmToCanonical(bones, names, jointOfNode, (r) => { throw new GltfError(fileName, r); });
  const unitsChoice = applyGltfUnits(read.motion, options.units);
  return { format: 'vrma', motion: read.motion, unitsChoice, warnings, clips, clipIndex, humanoid };
}) satisfies MotionReader;
