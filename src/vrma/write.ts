/**
 * A motion on a rig's canonical skeleton -> a VRM Animation file (VRMC_vrm_animation 1.0, a GLB).
 *
 * The file holds no mesh: its nodes are the humanoid bones themselves, one node per canonical joint, in the
 * canonical hierarchy, named by their VRM bone names. The rest pose of those nodes is the VRM T-pose the
 * extension asks for: every node rotation is identity and every node translation is the joint's canonical rest
 * offset in metres. That is the canonical skeleton's rest as it is (docs/ARCHITECTURE.md, "Canonicalisation":
 * Y up, the figure faces +Z with its left on +X, arms along +-X, legs straight down, toes forward, identity
 * rotations), which is VRM's T-pose convention; the one thing that differs is the root: the canonical Hips sit
 * at the origin, a VRM T-pose stands on the ground (y = 0), so the hips node rests at `[0, h, 0]` m with h the
 * rest hip height ({@link restHipsHeight}). Players scale the hips translation by the ratio of the model's rest
 * hip height to this one (three-vrm's createVRMAnimationClip does), so it must be the real one.
 *
 * With identity rest rotations, a node's animated rotation is the joint's local rotation in world-aligned
 * frames, which is exactly the library's canonical local rotation: the motion's rotations go out unchanged
 * (root: global = local, the hips node being a scene root). The hips translation track is the root's world
 * position in metres.
 *
 * One animation: a rotation track on every bone (22), a translation track on the hips only, no scale tracks,
 * LINEAR, one key per frame at `f / fps` seconds.
 *
 * Bones: all 22 canonical joints are written, including joints the rig reports as virtual (`rig.report.virtual`):
 * the canonical skeleton has them all with their lengths, and a retargeted motion rotates them (a copy from a
 * source that has a real Spine1 turns the target's virtual Spine1), so leaving one out would move every bone
 * below it. VRM's required bones (hips, spine, head, upper/lower legs, feet, upper/lower arms, hands) are
 * therefore always present; the optional chest, upperChest, neck, shoulders and toes are present too. A model
 * that lacks an optional bone drops that bone's rotation when it plays the file (the player's limit, not the
 * file's).
 *
 * Limits. VRMA rotations are deltas from the T-pose, applied by a player on each model's own T-pose; a model
 * whose rest differs from the canonical T-pose in what VRM leaves free places those bones by its own rest: the
 * canonical toes point 26.6 degrees below the horizontal (contract/canonical.json), a model's may not (a model
 * with toes at 23 degrees puts them 0.75 cm elsewhere, tests/vrma-write.test.ts), and a curved rest spine bends
 * the motion's spine accordingly. The hands' roll (VRM: palms down) is not fixed by the joint positions: it is
 * whatever the canonicalisation gave the source's hand frames. No fingers, eyes, jaw, expressions or lookAt.
 */
import type { CanonicalRig, Motion } from '../types.js';
import { CANONICAL_CHILDREN, CANONICAL_JOINTS, CANONICAL_PARENTS, JOINT_COUNT } from '../skeleton/canonical.js';
import { hipHeight } from '../skeleton/height.js';
import { NonFiniteError } from '../io.js';
import { GltfError, writeGlb, type GltfJson, type GltfNode } from '../gltf/container.js';
import { GLTF_UNIT_CM } from '../gltf/rig.js';

/** Canonical joint (index order of `CANONICAL_JOINTS`) -> VRM 1.0 humanoid bone name. */
export const VRMA_BONES: Readonly<Record<string, string>> = {
  Hips: 'hips', Spine: 'spine', Spine1: 'chest', Spine2: 'upperChest', Neck: 'neck', Head: 'head',
  LeftUpLeg: 'leftUpperLeg', LeftLeg: 'leftLowerLeg', LeftFoot: 'leftFoot', LeftToeBase: 'leftToes',
  RightUpLeg: 'rightUpperLeg', RightLeg: 'rightLowerLeg', RightFoot: 'rightFoot', RightToeBase: 'rightToes',
  LeftShoulder: 'leftShoulder', LeftArm: 'leftUpperArm', LeftForeArm: 'leftLowerArm', LeftHand: 'leftHand',
  RightShoulder: 'rightShoulder', RightArm: 'rightUpperArm', RightForeArm: 'rightLowerArm', RightHand: 'rightHand',
};

/** The bones VRM 1.0 requires of a humanoid (VRMC_vrm humanoid spec); {@link writeVrma} writes all of them. */
export const VRM_REQUIRED_BONES: readonly string[] = [
  'hips', 'spine', 'head', 'leftUpperLeg', 'leftLowerLeg', 'leftFoot', 'rightUpperLeg', 'rightLowerLeg', 'rightFoot',
  'leftUpperArm', 'leftLowerArm', 'leftHand', 'rightUpperArm', 'rightLowerArm', 'rightHand',
];

/** Options of {@link writeVrma}. */
export interface WriteVrmaOptions {
  /** The animation's name (default `'retargeted'`). */
  name?: string;
  /** Named in errors (default: the rig's name). */
  fileName?: string;
}

/** Largest difference (cm) allowed between the motion's skeleton offsets and the rig's canonical ones. */
const SAME_SKELETON_CM = 1e-3;

/** Check the motion is a canonical motion on the rig's skeleton that a VRMA can carry; returns the bone names. */
function checkMotion(motion: Motion, rig: CanonicalRig, fail: (reason: string) => never): string[] {
  const s = motion.skeleton;
  if (s.names.length !== JOINT_COUNT || s.names.some((n, j) => n !== CANONICAL_JOINTS[j])
    || s.parents.some((p, j) => p !== CANONICAL_PARENTS[j])) {
    fail('the motion is not on a canonical skeleton (retarget it onto rig.skeleton first)');
  }
  const bones = s.names.map((n) => VRMA_BONES[n]);
  const ro = rig.skeleton.offsets;
  for (let i = 0; i < JOINT_COUNT * 3; i++) {
    if (!Number.isFinite(s.offsets[i])) throw new NonFiniteError(bones[Math.floor(i / 3)], 0, `OFFSET = ${s.offsets[i]}`);
    if (!(Math.abs(s.offsets[i] - ro[i]) <= SAME_SKELETON_CM)) fail(`the motion is not on this rig's skeleton (joint ${s.names[Math.floor(i / 3)]}'s offset differs)`);
  }
  if (!(motion.frameCount >= 1)) fail('the motion has no frames');
  if (!(Number.isFinite(motion.fps) && motion.fps > 0)) throw new NonFiniteError(bones[0], 0, `fps = ${motion.fps}`);
  const F = motion.frameCount;
  if (motion.rotations.length < F * JOINT_COUNT * 4 || motion.rootPositions.length < F * 3) {
    fail(`the motion's arrays are shorter than its ${F} frames`);
  }
  const t = motion.translations;
  if (t) {
    // VRMA animates the hips' translation only: per-joint translations that differ from the rest cannot go out.
    for (let f = 0; f < F; f++) {
      for (let j = 1; j < JOINT_COUNT; j++) {
        for (let k = 0; k < 3; k++) {
          const v = t[(f * JOINT_COUNT + j) * 3 + k];
          if (!Number.isFinite(v)) throw new NonFiniteError(bones[j], f + 1, `translation = ${v}`);
          if (Math.abs(v - s.offsets[j * 3 + k]) > SAME_SKELETON_CM) {
            fail(`joint ${s.names[j]} moves away from its rest offset at frame ${f + 1}; VRMA carries a translation on the hips only`);
          }
        }
      }
    }
  }
  return bones;
}

/**
 * Height (cm) of the hips above the ground in the file's rest pose. For a rig read from a glTF/VRM character
 * (`rig.character`), the height of its hips node above the scene's y = 0 (a VRM stands on y = 0 by its spec),
 * so the file played on that same character is not rescaled; the canonical T-pose's feet can sit a few
 * millimetres off that ground, as its toes point along the canonical direction, not the model's. For any other
 * rig (BVH, presets), which has no ground: `hipHeight`, the hips above the lowest foot joint of the canonical
 * T-pose.
 */
export function restHipsHeight(motion: Motion, rig: CanonicalRig): number {
  const h = rig.fileJoint[0];
  if (rig.character && h >= 0) {
    const fs = rig.fileSkeleton;
    let y = 0;
    for (let j = h; j >= 0; j = fs.parents[j]) y += fs.offsets[j * 3 + 1]; // the root's offset is its world position
    if (y > 0) return y;
  }
  return hipHeight(motion.skeleton);
}

/**
 * The animation keys of a canonical motion as VRMA node tracks.
 * @returns `times` `[F]` s, `rotations` `[J][F, 4]` glTF (x, y, z, w), consecutive keys on one hemisphere,
 *   `hips` `[F, 3]` m (the root's world position)
 * @throws NonFiniteError naming the VRM bone and the 1-based frame of the first non-finite value
 */
function vrmaTracks(motion: Motion, bones: string[]): { times: Float32Array; rotations: Float32Array[]; hips: Float32Array } {
  const F = motion.frameCount, J = JOINT_COUNT;
  const times = new Float32Array(F);
  for (let f = 0; f < F; f++) times[f] = f / motion.fps;
  const r = motion.rotations;
  const rotations = bones.map((bone, j) => {
    const out = new Float32Array(F * 4);
    for (let f = 0; f < F; f++) {
      const i = (f * J + j) * 4;
      const w = r[i], x = r[i + 1], y = r[i + 2], z = r[i + 3];
      if (![w, x, y, z].every(Number.isFinite)) throw new NonFiniteError(bone, f + 1, `rotation = (${w}, ${x}, ${y}, ${z})`);
      const o = f * 4;
      const s = f > 0 && out[o - 4] * x + out[o - 3] * y + out[o - 2] * z + out[o - 1] * w < 0 ? -1 : 1;
      out[o] = s * x; out[o + 1] = s * y; out[o + 2] = s * z; out[o + 3] = s * w;
    }
    return out;
  });
  const hips = new Float32Array(F * 3);
  for (let i = 0; i < F * 3; i++) {
    const v = motion.rootPositions[i];
    if (!Number.isFinite(v)) throw new NonFiniteError(bones[0], Math.floor(i / 3) + 1, `position = ${v}`);
    hips[i] = v / GLTF_UNIT_CM;
  }
  return { times, rotations, hips };
}

/**
 * Write a motion on a rig's canonical skeleton as a VRM Animation (`.vrma`, VRMC_vrm_animation 1.0).
 *
 * @param motion canonical motion on `rig.skeleton` (what the retargeters return): `rotations` `[F, 22, 4]`
 *   (w, x, y, z) local (root global), `rootPositions` `[F, 3]` cm, `fps` > 0
 * @param rig the target rig (any: a VRM or glTF character, a preset, a BVH rig); its canonical skeleton is the
 *   humanoid the file describes
 * @param options the animation's name, the file name for errors
 * @returns the GLB bytes: 22 bone nodes (T-pose rest, metres), one animation, no mesh
 * @throws GltfError when the motion is not on `rig.skeleton`, has no frames, or carries per-joint translations
 *   a VRMA cannot hold
 * @throws NonFiniteError naming the VRM bone and the 1-based frame (0: the rest pose or the frame rate) of the
 *   first non-finite value; nothing is returned
 */
export function writeVrma(motion: Motion, rig: CanonicalRig, options: WriteVrmaOptions = {}): Uint8Array {
  const fileName = options.fileName ?? rig.name;
  const fail = (reason: string): never => { throw new GltfError(fileName, reason); };
  const bones = checkMotion(motion, rig, fail);
  const hipsY = restHipsHeight(motion, rig);
  if (!Number.isFinite(hipsY)) throw new NonFiniteError(bones[0], 0, `hip height = ${hipsY}`);
  if (!(hipsY > 0)) fail(`the rest hips are not above the feet (hip height ${hipsY} cm); a VRM T-pose stands on the ground`);
  const { times, rotations, hips } = vrmaTracks(motion, bones);
  const F = motion.frameCount, J = JOINT_COUNT;

  const off = motion.skeleton.offsets;
  const nodes: GltfNode[] = bones.map((name, j) => {
    const node: GltfNode = {
      name,
      translation: j === 0 ? [0, hipsY / GLTF_UNIT_CM, 0]
        : [off[j * 3] / GLTF_UNIT_CM, off[j * 3 + 1] / GLTF_UNIT_CM, off[j * 3 + 2] / GLTF_UNIT_CM],
    };
    if (CANONICAL_CHILDREN[j].length) node.children = [...CANONICAL_CHILDREN[j]];
    return node;
  });

  const parts: Uint8Array[] = [];
  let length = 0;
  const json: GltfJson = {
    asset: { version: '2.0', generator: 'tdcn-retarget writeVrma' },
    extensionsUsed: ['VRMC_vrm_animation'],
    extensions: {
      VRMC_vrm_animation: {
        specVersion: '1.0',
        humanoid: { humanBones: Object.fromEntries(bones.map((b, j) => [b, { node: j }])) },
      },
    },
    scene: 0,
    scenes: [{ nodes: [0] }],
    nodes,
    bufferViews: [],
    accessors: [],
    buffers: [{ byteLength: 0 }],
  };
  const addAccessor = (data: Float32Array, type: 'SCALAR' | 'VEC3' | 'VEC4', minMax = false): number => {
    json.bufferViews!.push({ buffer: 0, byteOffset: length, byteLength: data.byteLength });
    parts.push(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    length += data.byteLength; // float32 data: every view stays 4-byte aligned
    const acc: Record<string, unknown> = { bufferView: json.bufferViews!.length - 1, componentType: 5126, count: F, type };
    if (minMax) { acc.min = [data[0]]; acc.max = [data[F - 1]]; }
    json.accessors!.push(acc);
    return json.accessors!.length - 1;
  };
  const input = addAccessor(times, 'SCALAR', true);
  const samplers: { input: number; output: number; interpolation: 'LINEAR' }[] = [];
  const channels: { sampler: number; target: { node: number; path: 'rotation' | 'translation' } }[] = [];
  const track = (node: number, path: 'rotation' | 'translation', values: Float32Array) => {
    samplers.push({ input, output: addAccessor(values, path === 'rotation' ? 'VEC4' : 'VEC3'), interpolation: 'LINEAR' });
    channels.push({ sampler: samplers.length - 1, target: { node, path } });
  };
  track(0, 'translation', hips);
  for (let j = 0; j < J; j++) track(j, 'rotation', rotations[j]);
  json.animations = [{ name: options.name ?? 'retargeted', channels, samplers }];
  json.buffers![0].byteLength = length;
  const bin = new Uint8Array(length);
  let at = 0;
  for (const p of parts) { bin.set(p, at); at += p.length; }
  return writeGlb(json, bin);
}
