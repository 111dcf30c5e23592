/**
 * A skinned glTF / GLB / VRM character -> a target rig the retargeters take (no three.js, no DOM).
 *
 * The skeleton is the union of the skins' joints (the tree with most joints when they form several), in
 * parent-before-child order. Its rest pose is the file's node pose (node TRS), expressed like a BVH rig:
 * offsets are the world-space rest vectors in cm (glTF is in metres), zero rotation = the rest pose. The
 * inverse bind matrices are read (meshopt-decoded when compressed) to check that the node pose is the pose
 * the mesh was bound in; a mismatch is reported in `rig.character.warnings`. The mapping onto the 22 canonical
 * joints is the library's (names, hierarchy, same rest-pose rule for T- and A-poses), or, for a VRM file, its
 * humanoid bone map (VRM 0.x `extensions.VRM.humanoid.humanBones`, VRM 1.0 `VRMC_vrm.humanoid.humanBones`).
 */
import { bvhTemplateOf } from '../bvh/template.js';
import type { CanonicalRig, GltfCharacter, Motion, Skeleton } from '../types.js';

export type { GltfCharacter } from '../types.js';
import type { MappingOverride } from '../skeleton/mapping.js';
import { buildCanonicalRig } from '../skeleton/canonicalise.js';
import type { Vec3 } from '../math/quat.js';
import {
  mat4FromTrs, mat4Identity, mat4InvertAffine, mat4Multiply, mat4Rotation, mat4Scale, mat4TransformPoint, type Mat4,
} from '../math/mat4.js';
import { GltfError, readAccessor, readGltf, type GltfDocument, type GltfJson, type GltfNode } from './container.js';

/** Centimetres per glTF scene unit (glTF lengths are metres). */
export const GLTF_UNIT_CM = 100;


/** Options of {@link rigFromGltf}. */
export interface GltfRigOptions {
  /** Named in every error. */
  fileName?: string;
  /** Manual joint mapping (canonical -> file joint name, or null for virtual), applied last. */
  mappingOverride?: MappingOverride;
  /** The separate files a .gltf names by relative URI (name -> bytes). */
  resources?: Record<string, Uint8Array>;
}

/** VRM humanoid bone -> canonical joint (VRM 0.x and 1.0 use the same bone names). */
export const VRM_BONES: Record<string, string> = {
  hips: 'Hips', spine: 'Spine', neck: 'Neck', head: 'Head',
  leftShoulder: 'LeftShoulder', leftUpperArm: 'LeftArm', leftLowerArm: 'LeftForeArm', leftHand: 'LeftHand',
  rightShoulder: 'RightShoulder', rightUpperArm: 'RightArm', rightLowerArm: 'RightForeArm', rightHand: 'RightHand',
  leftUpperLeg: 'LeftUpLeg', leftLowerLeg: 'LeftLeg', leftFoot: 'LeftFoot', leftToes: 'LeftToeBase',
  rightUpperLeg: 'RightUpLeg', rightLowerLeg: 'RightLeg', rightFoot: 'RightFoot', rightToes: 'RightToeBase',
};

/** The VRM humanoid bone map as node indices per VRM bone name, and which VRM version declared it. */
export function vrmHumanBones(json: GltfJson): { version: 'vrm0' | 'vrm1'; bones: Record<string, number> } | null {
  const v1 = json.extensions?.VRMC_vrm?.humanoid?.humanBones;
  if (v1 && typeof v1 === 'object') {
    const bones: Record<string, number> = {};
    for (const [bone, v] of Object.entries(v1 as Record<string, { node?: number }>)) {
      if (typeof v?.node === 'number') bones[bone] = v.node;
    }
    return { version: 'vrm1', bones };
  }
  const v0 = json.extensions?.VRM?.humanoid?.humanBones;
  if (Array.isArray(v0)) {
    const bones: Record<string, number> = {};
    for (const b of v0 as { bone?: string; node?: number }[]) {
      if (typeof b?.bone === 'string' && typeof b.node === 'number' && b.node >= 0) bones[b.bone] = b.node;
    }
    return { version: 'vrm0', bones };
  }
  return null;
}

/**
 * The canonical mapping a VRM bone map gives (chest is Spine2 unless upperChest exists, then Spine1).
 * @param bones VRM bone name -> node index
 * @param names joint names of the skeleton `[J]`; `jointOfNode` node index -> joint index
 * @returns canonical joint -> joint name; `fail` is called for a bone whose node is not a joint
 */
export function vrmToCanonical(bones: Record<string, number>, names: string[], jointOfNode: Map<number, number>,
  fail: (r: string) => never): Record<string, string> {
  const out: Record<string, string> = {};
  const put = (canon: string, bone: string) => {
    const node = bones[bone];
    if (node === undefined) return;
    const j = jointOfNode.get(node);
    if (j === undefined) fail(`VRM humanoid bone '${bone}' is node ${node}, which is not a joint of the skin`);
    out[canon] = names[j!];
  };
  for (const [bone, canon] of Object.entries(VRM_BONES)) put(canon, bone);
  if (bones.upperChest !== undefined) { put('Spine1', 'chest'); put('Spine2', 'upperChest'); } else put('Spine2', 'chest');
  return out;
}

function localMatrix(node: GltfNode): Mat4 {
  if (node.matrix) return Float64Array.from(node.matrix);
  const t = (node.translation ?? [0, 0, 0]) as Vec3;
  const r = node.rotation ?? [0, 0, 0, 1];
  const s = (node.scale ?? [1, 1, 1]) as Vec3;
  const n = Math.hypot(r[0], r[1], r[2], r[3]) || 1;
  return mat4FromTrs(t, [r[3] / n, r[0] / n, r[1] / n, r[2] / n], s);
}

/** World matrices (scene units) of every node, and each node's parent (-1 for a root). */
export function nodeWorldMatrices(doc: GltfDocument): { world: Mat4[]; parent: Int32Array } {
  const nodes = doc.json.nodes ?? [];
  const parent = new Int32Array(nodes.length).fill(-1);
  nodes.forEach((n, i) => {
    for (const c of n.children ?? []) {
      if (!(c >= 0 && c < nodes.length)) throw new GltfError(doc.fileName, `node ${i} has a child ${c} that does not exist`);
      if (parent[c] >= 0) throw new GltfError(doc.fileName, `node ${c} has two parents (${parent[c]} and ${i})`);
      parent[c] = i;
    }
  });
  const world: Mat4[] = new Array(nodes.length);
  const visit = (i: number, depth: number): Mat4 => {
    if (world[i]) return world[i];
    if (depth > nodes.length) throw new GltfError(doc.fileName, `the node hierarchy has a cycle through node ${i}`);
    const local = localMatrix(nodes[i]);
    world[i] = parent[i] < 0 ? local : mat4Multiply(visit(parent[i], depth + 1), local);
    return world[i];
  };
  for (let i = 0; i < nodes.length; i++) visit(i, 0);
  return { world, parent };
}

/** The skeleton's nodes in parent-before-child order, from the skins' joints. */
export function skeletonNodes(doc: GltfDocument, parent: Int32Array): number[] {
  const skins = doc.json.skins ?? [];
  const nodeCount = doc.json.nodes?.length ?? 0;
  const set = new Set<number>();
  skins.forEach((s, i) => {
    for (const j of s.joints ?? []) {
      if (!(j >= 0 && j < nodeCount)) throw new GltfError(doc.fileName, `skin ${i} names joint node ${j}, which does not exist`);
      set.add(j);
    }
  });
  // Group the joints into trees by their topmost joint ancestor; keep the largest tree.
  const topOf = (j: number) => {
    let t = j;
    for (let p = parent[j]; p >= 0; p = parent[p]) if (set.has(p)) t = p;
    return t;
  };
  const trees = new Map<number, number[]>();
  for (const j of set) {
    const t = topOf(j);
    if (!trees.has(t)) trees.set(t, []);
    trees.get(t)!.push(j);
  }
  const [root] = [...trees.entries()].sort((a, b) => b[1].length - a[1].length)[0];
  const keep = new Set(trees.get(root));
  // Include in-between nodes that are not joints of any skin but sit between two joints.
  for (const j of [...keep]) {
    const path: number[] = [];
    for (let p = parent[j]; p >= 0 && !keep.has(p); p = parent[p]) path.push(p);
    if (path.length && parent[path[path.length - 1]] >= 0 && keep.has(parent[path[path.length - 1]])) path.forEach((p) => keep.add(p));
  }
  const order: number[] = [];
  const nodes = doc.json.nodes!;
  const walk = (i: number) => {
    order.push(i);
    for (const c of nodes[i].children ?? []) if (keep.has(c)) walk(c);
  };
  walk(root);
  return order;
}

/** Joint names `[J]` of skeleton nodes: node names (or `node<i>`), a repeated name suffixed with its node index. */
export function jointNames(nodes: GltfNode[], order: readonly number[]): string[] {
  const seen = new Map<string, number>();
  return order.map((n) => {
    const base = nodes[n].name?.trim() || `node${n}`;
    const k = seen.get(base) ?? 0;
    seen.set(base, k + 1);
    return k ? `${base}_${n}` : base;
  });
}

/**
 * The rest skeleton of nodes `order` (parent before child) in the node pose, as a BVH-like rig: offsets `[J, 3]`
 * are world-space rest vectors in cm (zero rotation = the node pose), `restWorld` `[J, 4]` (w, x, y, z) the
 * nodes' world rest rotations; a warning when the nodes carry a non-uniform scale.
 * @param world node world matrices (scene units) and `parent` node parents, from {@link nodeWorldMatrices}
 */
export function restSkeleton(nodes: GltfNode[], order: readonly number[], world: Mat4[], parent: Int32Array):
  { skeleton: Skeleton; restWorld: Float64Array; warnings: string[] } {
  const J = order.length;
  const jointOfNode = new Map(order.map((n, j) => [n, j]));
  const names = jointNames(nodes, order);
  const parents = Int32Array.from(order, (n) => jointOfNode.get(parent[n]) ?? -1);
  const offsets = new Float32Array(J * 3);
  const restWorld = new Float64Array(J * 4);
  const warnings: string[] = [];
  let worstShear = 0;
  order.forEach((n, j) => {
    const w = world[n];
    const p = parents[j] >= 0 ? world[order[parents[j]]] : null;
    for (let k = 0; k < 3; k++) offsets[j * 3 + k] = (w[12 + k] - (p ? p[12 + k] : 0)) * GLTF_UNIT_CM;
    restWorld.set(mat4Rotation(w), j * 4);
    const s = mat4Scale(w);
    worstShear = Math.max(worstShear, (Math.max(...s) - Math.min(...s)) / Math.max(...s));
  });
  if (worstShear > 1e-3) {
    warnings.push(`non-uniform scale on the skeleton (up to ${(worstShear * 100).toFixed(2)} %): animated joints may shear`);
  }
  return { skeleton: { names, parents, offsets, endSites: names.map(() => null) }, restWorld, warnings };
}

/**
 * How far the node pose is from the bind pose, in cm: with the node pose, skinning moves a vertex bound to
 * joint j by `world_j * IBM_j`; in the bind pose that transform is the same for every joint (the mesh as
 * modelled). So for each joint, the point at the joint is mapped with its own transform and with the skin
 * root's, and the largest distance is returned (0 when the node pose is the bind pose, whatever convention
 * the file uses for the mesh node's own transform). Null when no skin has inverse bind matrices.
 */
export async function bindPoseError(doc: GltfDocument, world: Mat4[]): Promise<number | null> {
  let worst: number | null = null;
  for (const skin of doc.json.skins ?? []) {
    if (skin.inverseBindMatrices === undefined || !skin.joints.length) continue;
    const { values, components } = await readAccessor(doc, skin.inverseBindMatrices);
    if (components !== 16 || values.length < skin.joints.length * 16) {
      throw new GltfError(doc.fileName, 'inverse bind matrices are not one MAT4 per joint');
    }
    const skinning = skin.joints.map((node, k) => mat4Multiply(world[node], values.subarray(k * 16, k * 16 + 16)));
    const invRef = mat4InvertAffine(skinning[0]);
    skin.joints.forEach((node, k) => {
      const q = mat4TransformPoint(invRef, [world[node][12], world[node][13], world[node][14]]); // mesh space
      const a = mat4TransformPoint(skinning[k], q), b = mat4TransformPoint(skinning[0], q);
      worst = Math.max(worst ?? 0, Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) * GLTF_UNIT_CM);
    });
  }
  return worst;
}

/**
 * Read a skinned glTF 2.0 character (GLB, glTF JSON with its buffers, or VRM 0.x / 1.0) as a target rig.
 *
 * @param bytes the file (GLB or glTF JSON text)
 * @param options `fileName` for errors, `mappingOverride`, `resources` for a .gltf's separate buffer files
 * @returns a {@link CanonicalRig} with `character` (what {@link addAnimationToGltf} needs) and `source` (a BVH
 *   template of the character's skeleton in cm, so `exportBvh` writes BVH on it)
 * @throws GltfError for a broken file or one without a skin; MappingError when the skeleton is not humanoid
 */
export async function rigFromGltf(bytes: Uint8Array, options: GltfRigOptions = {}): Promise<CanonicalRig> {
  const fileName = options.fileName ?? '<input>';
  const doc = readGltf(bytes, { fileName, resources: options.resources });
  const fail = (reason: string): never => { throw new GltfError(fileName, reason); };
  if (!doc.json.skins?.length) fail('has no skin: a character needs a skinned mesh with a skeleton (glTF "skins")');
  const { world, parent } = nodeWorldMatrices(doc);
  const order = skeletonNodes(doc, parent);
  const J = order.length;
  const jointOfNode = new Map(order.map((n, j) => [n, j]));
  const nodes = doc.json.nodes!;
  const { skeleton, restWorld, warnings } = restSkeleton(nodes, order, world, parent);
  const { names, offsets } = skeleton;
  const rest: Motion = {
    skeleton, fps: 30, frameCount: 1,
    rotations: new Float32Array(J * 4).map((_, i) => (i % 4 === 0 ? 1 : 0)),
    rootPositions: offsets.slice(0, 3),
  };
  const vrm = vrmHumanBones(doc.json);
  const humanoid = vrm ? vrmToCanonical(vrm.bones, names, jointOfNode, fail) : undefined;
  const rig = buildCanonicalRig(rest, { name: fileName, mappingOverride: options.mappingOverride, humanoid });
  const bindErr = await bindPoseError(doc, world);
  if (bindErr !== null && bindErr > 1) {
    warnings.push(`the node pose is not the bind pose (joints up to ${bindErr.toFixed(1)} cm apart); the node pose is used as the rest pose`);
  }
  const rootParent = parent[order[0]];
  rig.character = {
    nodes: Int32Array.from(order),
    restWorld,
    rootParentWorld: rootParent >= 0 ? world[rootParent] : mat4Identity(),
    humanoid: vrm ? vrm.version : 'names',
    bindPoseErrorCm: bindErr,
    warnings,
  };
  rig.source = { bvh: bvhTemplateOf(skeleton), units: 'cm', scale: 1 };
  return rig;
}

