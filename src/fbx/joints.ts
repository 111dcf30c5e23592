/**
 * The skeleton inside FBXLoader's scene graph and its rest pose.
 *
 * Joints: the bones (LimbNode and Root models, and every model a skin cluster links, which the loader makes
 * `Bone`s; the loader's second copy of a bone two skins link is the same joint), plus Null models that sit
 * between bones; in a file without bones, the trees of Null models. When the bones form several trees, the largest is the
 * skeleton (a warning names the others). Order: depth-first from the root, so parents come before children.
 *
 * Rest pose (world matrices in the library's axes, file units): a bone a skin cluster links rests at its
 * cluster's TransformLink (the bind pose: FBXLoader keeps it as the inverse of the skeleton's bone inverse);
 * every other joint at the pose the loader built (the BindPose node's matrix where the file has one, else
 * the node's Lcl values with pre/post rotations and pivots).
 */
import { Matrix4, type Bone, type Group, type Object3D, type SkinnedMesh } from 'three';
import { FbxError } from './error.js';

/** The joints picked from the scene graph. */
export interface FbxJoints {
  objects: Object3D[];
  /** Names as in the file (`mixamorig:Hips`, not the loader's `mixamorigHips`). */
  names: string[];
  /** `[J]` parent indices, -1 for the root. */
  parents: Int32Array;
  /** `[J, 16]` rest world matrices (column-major, scene frame, file units). */
  restWorld: Float64Array;
  /** Whether each joint's rest came from a skin cluster's bind matrix. */
  fromBind: boolean[];
  warnings: string[];
}

const idOf = (o: Object3D | null) => (o as { ID?: number } | null)?.ID;
/**
 * A bone two skins link is made twice by the loader: the second copy is a child of the first with the same
 * model ID (and no transform of its own). Such a copy is the same joint as its parent.
 */
const isCopy = (o: Object3D) => idOf(o) !== undefined && idOf(o.parent) === idOf(o);
const isBone = (o: Object3D) => (o as Bone).isBone === true && !isCopy(o);
const isMesh = (o: Object3D) => (o as { isMesh?: boolean }).isMesh === true;

/** Joint candidates: bones, and Nulls with a bone above and a bone below. */
function candidates(root: Object3D): Set<Object3D> {
  const hasBoneBelow = new Map<Object3D, boolean>();
  const below = (o: Object3D): boolean => {
    let any = false;
    for (const c of o.children) if (below(c) || isBone(c)) any = true;
    hasBoneBelow.set(o, any);
    return any;
  };
  below(root);
  const out = new Set<Object3D>();
  const walk = (o: Object3D, boneAbove: boolean) => {
    if (isBone(o) || (boneAbove && !isMesh(o) && hasBoneBelow.get(o))) out.add(o);
    for (const c of o.children) walk(c, boneAbove || isBone(o));
  };
  walk(root, false);
  return out;
}

/** Null models (FBXLoader makes them Groups) below the scene root that have a Null parent or child. */
function nullModels(root: Object3D): Set<Object3D> {
  const isNull = (o: Object3D) => o !== root && o.type === 'Group' && (o as { ID?: number }).ID !== undefined;
  const out = new Set<Object3D>();
  root.traverse((o) => {
    if (isNull(o) && ((o.parent && isNull(o.parent)) || o.children.some(isNull))) out.add(o);
  });
  return out;
}

/**
 * The skeleton and its rest pose.
 * @param root the scene (scene.ts: the loader's root under a Group holding the axis conversion)
 * @param axes the axis conversion, applied above the file's global frame (where TransformLinks live)
 * @throws {FbxError} when the file has no bones
 */
export function pickJoints(root: Group, axes: Matrix4, fileName: string): FbxJoints {
  const warnings: string[] = [];
  root.updateMatrixWorld(true);
  let joints = candidates(root);
  if (joints.size === 0) {
    joints = nullModels(root);
    if (joints.size < 2) throw new FbxError(fileName, 'has no skeleton (no LimbNode, Root or skinned bone models, nor a tree of Null models)');
    warnings.push(`the file has no LimbNode bones; its Null models were read as the skeleton`);
  }
  // Step 1: the trees (a joint whose parent is not a joint starts one); keep the largest.
  const roots: Object3D[] = [];
  for (const o of joints) if (!o.parent || !joints.has(o.parent)) roots.push(o);
  const size = (o: Object3D): number => o.children.reduce((n, c) => n + (joints.has(c) ? size(c) : 0), 1);
  roots.sort((a, b) => size(b) - size(a));
  if (roots.length > 1) {
    const others = roots.slice(1).map((o) => nameOf(o));
    warnings.push(`the file has ${roots.length} separate skeletons; read the largest (root ${nameOf(roots[0])}), ignored ${others.slice(0, 5).join(', ')}${others.length > 5 ? ', ...' : ''}`);
  }
  // Step 2: depth-first order.
  const objects: Object3D[] = [];
  const parentList: number[] = [];
  const walk = (o: Object3D, parent: number) => {
    const j = objects.length;
    objects.push(o); parentList.push(parent);
    for (const c of o.children) if (joints.has(c)) walk(c, j);
  };
  walk(roots[0], -1);
  // Step 3: rest world matrices: bind matrices of clustered bones, else the loader's pose.
  const bind = new Map<Object3D, Matrix4>();
  root.traverse((o) => {
    const sk = (o as SkinnedMesh).isSkinnedMesh ? (o as SkinnedMesh).skeleton : undefined;
    if (!sk) return;
    sk.bones.forEach((b, i) => {
      const joint = b && isCopy(b) ? b.parent! : b;
      if (joint && sk.boneInverses[i] && !bind.has(joint)) bind.set(joint, axes.clone().multiply(sk.boneInverses[i].clone().invert()));
    });
  });
  const restWorld = new Float64Array(objects.length * 16);
  const fromBind = objects.map((o, j) => {
    const m = bind.get(o);
    restWorld.set((m ?? o.matrixWorld).elements, j * 16);
    return m !== undefined;
  });
  // Step 4: what the loader's animation leaves out (it applies these to the node pose only).
  const pivoted = objects.filter(hasPivots).map(nameOf);
  if (pivoted.length) {
    warnings.push(`joints ${pivoted.slice(0, 5).join(', ')}${pivoted.length > 5 ? ', ...' : ''} have rotation/scaling pivots or offsets, or a non-default InheritType, which three's FBXLoader ignores while animating; positions below them may be off`);
  }
  // Step 5: tracks find their node by the loader's sanitised name, so two joints sharing one animate as one.
  const seen = new Set<string>(), twice = new Set<string>();
  for (const o of objects) (seen.has(o.name) ? twice : seen).add(o.name);
  if (twice.size) warnings.push(`joints share the names ${[...twice].slice(0, 5).join(', ')}; each name's animation drives only the first of them`);
  return { objects, names: objects.map(nameOf), parents: Int32Array.from(parentList), restWorld, fromBind, warnings };
}

/** Whether the loader's transform data of a joint holds a pivot or offset other than zero, or an InheritType other than 1 (RSrs). */
function hasPivots(o: Object3D): boolean {
  const t = o.userData?.transformData as Record<string, unknown> | undefined;
  if (!t) return false;
  if (t.inheritType !== undefined && t.inheritType !== 1) return true;
  return ['rotationOffset', 'rotationPivot', 'scalingOffset', 'scalingPivot'].some((k) => {
    const v = t[k];
    return Array.isArray(v) && v.some((x) => Math.abs(Number(x)) > 1e-9);
  });
}

/** The model's name as in the file (the loader keeps it in userData.originalName). */
function nameOf(o: Object3D): string {
  const n = o.userData?.originalName;
  return typeof n === 'string' && n !== '' ? n : o.name;
}
