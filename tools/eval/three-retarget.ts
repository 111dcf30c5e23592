/**
 * The peer most web users would pick: three.js `SkeletonUtils.retargetClip`, set up as a careful user would.
 *
 * - The source is the BVH text read by three's own `BVHLoader` (its bones, its clip, in file units).
 * - The target is a three.js skeleton built from the target rig's file joints (names, parents, rest offsets in
 *   cm), held by an Object3D with a `skeleton` property (what `retargetClip` expects of a SkinnedMesh).
 * - `names`: target file joint -> source file joint for every canonical joint both rigs map (the library's
 *   mapping report: canonical name -> file joint on each side); `hip`: the source's hips joint.
 * - `scale`: the hip-height (leg-length) ratio target / source, times the source's unit scale to cm (the target
 *   is built in cm), so the root moves like the copy reference's; `hipPosition`: the constant that puts the
 *   hips at frame 0 where the copy puts them (the clip's start, at the scaled hip height). A user places the
 *   character there; it also cancels BVHLoader adding the root's position channels to its OFFSET (LAFAN1 files
 *   write the first frame's position into the OFFSET, so three.js would lift those hips to twice their height).
 * - `restAlign` (the `three-aligned` method): `localOffsets` that turn the source's rest orientation of every
 *   mapped joint into the target's (`A_src * inv(A_tgt)` from the canonical rest alignment of both rigs).
 *   `retargetClip` copies world rotations, so without it two rigs whose zero poses differ (LAFAN1's bones lie
 *   along x, CMU's form a T-pose) get the source's world rotations on differently oriented bones. three.js has
 *   no way to find this correction itself; the library's rest alignment supplies it.
 *
 * The retargeted clip is then played with an AnimationMixer on the target (LoopOnce, clampWhenFinished, so the
 * last frame does not wrap to the first) and sampled at every source frame; the world positions of the mapped
 * joints come from three's own bone matrices. Canonical joints the target rig lacks (virtual joints) are placed
 * by the library's canonicalisation of the sampled local rotations (docs/ARCHITECTURE.md), so the result is
 * compared in the canonical 22-joint order like every other method.
 *
 * Names: three.js binds animation tracks by node name and cannot bind names holding `[ ] : . /` or spaces
 * (`mixamorig:Hips`, Rigify's `thigh.L`, `Bip01 L Thigh`): every "No target node found" leaves a joint still. So
 * both skeletons' bones get `PropertyBinding.sanitizeNodeName` names (made unique), the source clip's tracks are
 * renamed with them, and the `names` map is built from the library's mapping through those names.
 *
 * Honest results: a run during which three.js prints any warning or error, or whose output does not move while
 * the source does, throws with the reason (tools/eval/evaluate.ts lists it under `skipped`), so it never counts
 * as a result.
 *
 * three.js stays out of src/: this file is only used by tools/eval/evaluate.ts and the tests.
 */
import * as THREE from 'three';
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';
import * as SkeletonUtils from 'three/addons/utils/SkeletonUtils.js';
import {
  CANONICAL_JOINTS, forwardKinematics, height, hipHeight, motionToCanonical, type CanonicalRig, type Motion,
} from '../../src/index.js';

const J = CANONICAL_JOINTS.length;

/** A source clip read by three's BVHLoader, reusable for several targets. */
export interface ThreeSource {
  skeleton: THREE.Skeleton;
  clip: THREE.AnimationClip;
  frames: number;
  frameTime: number;
  /** The library's rig of the same file (for the mapping and rest alignment). */
  rig: CanonicalRig;
  /** File units -> cm. */
  scale: number;
  /** The source's root (hips) world position at frame 0 in cm, as the library reads the file. */
  firstRoot: [number, number, number];
  /** File joint name -> the name of its bone in `skeleton` (bindable by three.js). */
  boneName: Map<string, string>;
  /** Whether any track of the source clip changes over time. */
  moves: boolean;
}

export interface ThreeOptions {
  /** Correct the rest-pose difference with `localOffsets` (the `three-aligned` method). Default false. */
  restAlign?: boolean;
}

export interface ThreeResult {
  /** World positions `[F, 22, 3]` in cm, canonical order. */
  positions: Float32Array;
  /** The sampled motion on the target's file joints (cm). */
  fileMotion: Motion;
  /** Largest distance (cm) between three's world position of a mapped joint and the library's FK of the same. */
  mappedCheckCm: number;
  /** Target file joints that received a track. */
  mappedJoints: string[];
  ms: number;
}

/** Run `fn` with console.warn/error collected (three.js reports binding problems there); returns both. */
function collectingWarnings<T>(fn: () => T): { value: T; problems: string[] } {
  const warn = console.warn, error = console.error;
  const problems: string[] = [];
  console.warn = (...a: unknown[]) => problems.push(a.map(String).join(' '));
  console.error = (...a: unknown[]) => problems.push(a.map(String).join(' '));
  try {
    return { value: fn(), problems };
  } finally {
    console.warn = warn; console.error = error;
  }
}

/** three.js-bindable, unique node names for `names` (same order). */
export function threeNodeNames(names: readonly string[]): string[] {
  const used = new Set<string>();
  return names.map((n, j) => {
    let s = THREE.PropertyBinding.sanitizeNodeName(n) || `joint${j}`;
    if (used.has(s)) s = `${s}_${j}`;
    used.add(s);
    return s;
  });
}

/** Whether any value of any track changes across its keyframes. */
function clipMoves(clip: THREE.AnimationClip): boolean {
  for (const t of clip.tracks) {
    const n = t.getValueSize();
    for (let i = n; i < t.values.length; i++) if (Math.abs(t.values[i] - t.values[i % n]) > 1e-9) return true;
  }
  return false;
}

/** Read a source BVH with three.js' BVHLoader. Throws when three cannot read it (or warns while reading). */
export function loadThreeSource(text: string, rig: CanonicalRig, scale: number, firstRoot: [number, number, number]): ThreeSource {
  const { value: result, problems } = collectingWarnings(() => new BVHLoader().parse(text));
  if (problems.length) throw new Error(`three.js BVHLoader: ${problems[0]}`);
  const times = result.clip.tracks.reduce((n, t) => Math.max(n, t.times.length), 0);
  if (times < 2) throw new Error('three.js retargetClip needs at least 2 frames');
  const frameTime = result.clip.duration / (times - 1);
  // Rename the bones (and their tracks) to names three.js can bind, from the library's names of the same joints:
  // BVHLoader lists the joints in file order (with End Sites between them) but cuts names at their first space
  // (every `Bip01 ...` joint is `Bip01`), and each joint's two tracks follow it in the same order.
  const joints = result.skeleton.bones.filter((b) => b.name !== 'ENDSITE');
  const fileNames = rig.fileSkeleton.names;
  if (joints.length !== fileNames.length) throw new Error(`three.js BVHLoader read ${joints.length} joints, the library ${fileNames.length}`);
  const renamed = threeNodeNames(fileNames);
  const boneName = new Map(fileNames.map((n, j) => [n, renamed[j]]));
  const tracksPerJoint = result.clip.tracks.length / joints.length;
  if (tracksPerJoint !== 2) throw new Error(`three.js BVHLoader made ${result.clip.tracks.length} tracks for ${joints.length} joints`);
  joints.forEach((b, j) => {
    b.name = renamed[j];
    for (const t of result.clip.tracks.slice(2 * j, 2 * j + 2)) t.name = renamed[j] + t.name.slice(t.name.lastIndexOf('.'));
  });
  return {
    skeleton: result.skeleton, clip: result.clip, frames: times, frameTime, rig, scale, firstRoot, boneName,
    moves: clipMoves(result.clip),
  };
}

/** World position (file units) of the source hips at frame 0 as three.js plays the clip. */
function sourceHipAtStart(source: ThreeSource, hip: string): THREE.Vector3 {
  const helper = new THREE.SkeletonHelper(source.skeleton.bones[0]) as THREE.SkeletonHelper & { skeleton: THREE.Skeleton };
  helper.skeleton = source.skeleton;
  const mixer = new THREE.AnimationMixer(helper);
  mixer.clipAction(source.clip).play();
  mixer.update(0);
  source.skeleton.bones[0].updateMatrixWorld(true);
  const bone = source.skeleton.getBoneByName(hip);
  if (!bone) throw new Error(`three.js skeleton has no bone '${hip}'`);
  const v = bone.getWorldPosition(new THREE.Vector3());
  mixer.stopAllAction();
  mixer.uncacheRoot(helper);
  helper.dispose();
  return v;
}

/** A three.js skeleton of a rig's file joints (cm), held by an Object3D with `.skeleton` (like a SkinnedMesh). */
function targetHolder(rig: CanonicalRig): { holder: THREE.Object3D & { skeleton: THREE.Skeleton }; bones: THREE.Bone[] } {
  const fs = rig.fileSkeleton;
  const names = threeNodeNames(fs.names);
  const bones = fs.names.map((_, j) => {
    const b = new THREE.Bone();
    b.name = names[j];
    return b;
  });
  const holder = new THREE.Object3D() as THREE.Object3D & { skeleton: THREE.Skeleton };
  fs.names.forEach((_, j) => {
    bones[j].position.set(fs.offsets[j * 3], fs.offsets[j * 3 + 1], fs.offsets[j * 3 + 2]);
    const p = fs.parents[j];
    (p >= 0 ? bones[p] : holder).add(bones[j]);
  });
  holder.updateMatrixWorld(true);
  holder.skeleton = new THREE.Skeleton(bones); // bone inverses = this rest pose
  return { holder, bones };
}

/** Whether any joint of `[F, J, 3]` positions moves more than `tolCm` from where it is at frame 0. */
function positionsMove(p: Float32Array, tolCm: number): boolean {
  const n = J * 3;
  for (let i = n; i < p.length; i++) if (Math.abs(p[i] - p[i % n]) > tolCm) return true;
  return false;
}

const quat = (q: ArrayLike<number>, o: number) => new THREE.Quaternion(q[o + 1], q[o + 2], q[o + 3], q[o]);

/**
 * Retarget a source clip onto a target rig with `SkeletonUtils.retargetClip` and sample the result.
 * @throws when three.js fails on the pair (the caller lists it under `skipped`).
 */
export function threeRetarget(source: ThreeSource, target: CanonicalRig, options: ThreeOptions = {}): ThreeResult {
  const t0 = performance.now();
  const srcMap = source.rig.report.mapping, tgtMap = target.report.mapping;
  const names: Record<string, string> = {};
  const localOffsets: Record<string, THREE.Matrix4> = {};
  const targetNames = threeNodeNames(target.fileSkeleton.names);
  const targetName = new Map(target.fileSkeleton.names.map((n, j) => [n, targetNames[j]]));
  CANONICAL_JOINTS.forEach((c, ci) => {
    const s = srcMap[c] ? source.boneName.get(srcMap[c]!) : undefined;
    const t = tgtMap[c] ? targetName.get(tgtMap[c]!) : undefined;
    if (!s || !t) return;
    names[t] = s;
    if (options.restAlign) {
      // target world = source world * A_src * inv(A_tgt)  (canonical globals G_file * A are equal in a copy)
      const a = quat(source.rig.restAlign, ci * 4), b = quat(target.restAlign, ci * 4);
      localOffsets[t] = new THREE.Matrix4().makeRotationFromQuaternion(a.multiply(b.invert()));
    }
  });
  const hip = srcMap.Hips ? source.boneName.get(srcMap.Hips) : undefined;
  if (!hip || !names[targetName.get(tgtMap.Hips ?? '') ?? '']) throw new Error('no hips joint on both rigs');
  const k = hipHeight(target.skeleton) / hipHeight(source.rig.skeleton);
  if (!(k > 0 && Number.isFinite(k))) throw new Error('a rig has no positive hip height');

  const { holder, bones } = targetHolder(target);
  const F = source.frames;
  const fs = target.fileSkeleton;
  const nF = fs.names.length;
  const worldMapped = new Float32Array(F * J * 3);
  const rotations = new Float32Array(F * nF * 4);
  const rootPositions = new Float32Array(F * 3);
  const { problems } = collectingWarnings(() => {
    // Where three puts the source hips at frame 0 (BVHLoader adds root channels to the OFFSET, the library's
    // reading replaces it), and where the copy puts the target's: hipPosition moves the one onto the other.
    const scale = k * source.scale;
    const hip0 = sourceHipAtStart(source, hip);
    const r0 = source.firstRoot;
    const want = new THREE.Vector3(r0[0], r0[1] * k, r0[2]);
    const hipPosition = want.sub(hip0.multiplyScalar(scale)).divideScalar(scale);
    const retargetOptions = {
      names, hip, scale, hipPosition,
      ...(options.restAlign ? { localOffsets } : {}),
    } as SkeletonUtils.RetargetClipOptions;
    const clip = SkeletonUtils.retargetClip(holder, source.skeleton, source.clip, retargetOptions);

    // Play it on the target and sample every source frame.
    const mixer = new THREE.AnimationMixer(holder);
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    const v = new THREE.Vector3();
    for (let f = 0; f < F; f++) {
      mixer.setTime(Math.min(f * source.frameTime, clip.duration));
      holder.updateMatrixWorld(true);
      for (let j = 0; j < nF; j++) {
        const q = bones[j].quaternion;
        rotations.set([q.w, q.x, q.y, q.z], (f * nF + j) * 4);
      }
      rootPositions.set([bones[0].position.x, bones[0].position.y, bones[0].position.z], f * 3);
      for (let c = 0; c < J; c++) {
        const fj = target.fileJoint[c];
        if (fj < 0) continue;
        bones[fj].getWorldPosition(v);
        worldMapped.set([v.x, v.y, v.z], (f * J + c) * 3);
      }
    }
    mixer.stopAllAction();
    mixer.uncacheRoot(holder);
  });
  const fileMotion: Motion = { skeleton: fs, fps: 1 / source.frameTime, frameCount: F, rotations, rootPositions };
  const canon = motionToCanonical(fileMotion, target);
  const canonPos = forwardKinematics(canon.skeleton.parents, canon.skeleton.offsets, canon.rotations, canon.rootPositions).positions;
  let check = 0;
  const positions = new Float32Array(F * J * 3);
  for (let f = 0; f < F; f++) {
    for (let c = 0; c < J; c++) {
      const o = (f * J + c) * 3;
      if (target.fileJoint[c] >= 0) {
        check = Math.max(check, Math.hypot(worldMapped[o] - canonPos[o], worldMapped[o + 1] - canonPos[o + 1], worldMapped[o + 2] - canonPos[o + 2]));
        positions.set(worldMapped.subarray(o, o + 3), o);
      } else {
        positions.set(canonPos.subarray(o, o + 3), o);
      }
    }
  }
  const why: string[] = [];
  if (problems.length) why.push(`three.js printed ${problems.length} warning${problems.length > 1 ? 's' : ''} (first: ${problems[0]})`);
  if (source.moves && !positionsMove(positions, 1e-5 * height(target.skeleton))) why.push('three.js output does not move (the source does)');
  if (why.length) throw new Error(why.join('; '));
  return { positions, fileMotion, mappedCheckCm: check, mappedJoints: Object.keys(names), ms: performance.now() - t0 };
}
