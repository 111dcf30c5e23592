/**
 * VRM 1.0 models and VRM Animation playback with three.js and pixiv's three-vrm under Node (independent of the
 * library's writer): a VRM 1.0 GLB built from a canonical skeleton in its T-pose (GLTFExporter plus a
 * `VRMC_vrm` humanoid extension), loaded with `VRMLoaderPlugin`; a VRMA loaded with `VRMAnimationLoaderPlugin`,
 * made into a clip for that model with `createVRMAnimationClip` and played with AnimationMixer.
 */
import {
  AnimationMixer, Bone, LoopOnce, MeshStandardMaterial, Quaternion, Scene, Skeleton as ThreeSkeleton, Vector3,
} from 'three';
import { GLTFExporter } from 'three/examples/jsm/exporters/GLTFExporter.js';
import { GLTFLoader, type GLTF } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { VRMLoaderPlugin, type VRM } from '@pixiv/three-vrm';
import { createVRMAnimationClip, VRMAnimationLoaderPlugin, type VRMAnimation } from '@pixiv/three-vrm-animation';
import type { Skeleton } from '../../src/types.js';
import { boxSkinnedMesh, installFileReader } from './characters.js';

/** VRM bone names in canonical joint order (written here, not taken from the library). */
export const VRM_BONE_ORDER = ['hips', 'spine', 'chest', 'upperChest', 'neck', 'head', 'leftUpperLeg', 'leftLowerLeg',
  'leftFoot', 'leftToes', 'rightUpperLeg', 'rightLowerLeg', 'rightFoot', 'rightToes', 'leftShoulder', 'leftUpperArm',
  'leftLowerArm', 'leftHand', 'rightShoulder', 'rightUpperArm', 'rightLowerArm', 'rightHand'];

/** Options of {@link makeVrm1Glb}. */
export interface Vrm1Options {
  /** Give every bone a rest rotation (as Blender exports do); world rest positions stay the same. */
  rotatedFrames?: boolean;
}

/**
 * A VRM 1.0 GLB whose humanoid is `skeleton` (a canonical skeleton, cm) in its T-pose: identity-rotation rest
 * with the offsets as they are, the hips at `[0, hipsHeightCm, 0]` (feet on the ground), one box per bone
 * skinned to it. Bone node names are `Bone_<vrm bone>`.
 */
export async function makeVrm1Glb(skeleton: Skeleton, hipsHeightCm: number, options: Vrm1Options = {}): Promise<Uint8Array> {
  installFileReader();
  const J = skeleton.names.length;
  const bones: Bone[] = [];
  const worldRot: Quaternion[] = [];
  for (let j = 0; j < J; j++) {
    const b = new Bone();
    b.name = `Bone_${VRM_BONE_ORDER[j]}`;
    const r = options.rotatedFrames ? new Quaternion().setFromAxisAngle(new Vector3(3 - j, 1, 2).normalize(), 0.4 + 0.15 * j) : new Quaternion();
    worldRot[j] = r;
    const p = skeleton.parents[j];
    const t = j === 0 ? new Vector3(0, hipsHeightCm / 100, 0)
      : new Vector3(skeleton.offsets[j * 3], skeleton.offsets[j * 3 + 1], skeleton.offsets[j * 3 + 2]).multiplyScalar(0.01);
    if (p >= 0) {
      const inv = worldRot[p].clone().invert();
      t.applyQuaternion(inv);
      b.quaternion.copy(inv.multiply(r));
      bones[p].add(b);
    } else b.quaternion.copy(r);
    b.position.copy(t);
    bones.push(b);
  }
  const scene = new Scene();
  scene.add(bones[0]);
  scene.updateMatrixWorld(true);
  const mesh = boxSkinnedMesh(bones, 0.03, new MeshStandardMaterial());
  mesh.name = 'Body';
  scene.add(mesh);
  scene.updateMatrixWorld(true);
  mesh.bind(new ThreeSkeleton(bones));
  const glb = new Uint8Array(await new GLTFExporter().parseAsync(scene, { binary: true }) as ArrayBuffer);
  return withVrm1(glb, bones.map((b) => b.name));
}

/** Add a `VRMC_vrm` 1.0 extension (meta, humanoid bone -> node by name) to a GLB by editing its JSON chunk. */
function withVrm1(glb: Uint8Array, names: string[]): Uint8Array {
  const dv = new DataView(glb.buffer, glb.byteOffset, glb.byteLength);
  const jsonLen = dv.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + jsonLen)));
  const nodeOf = (n: string) => json.nodes.findIndex((x: { name?: string }) => x.name === n);
  json.extensionsUsed = [...(json.extensionsUsed ?? []), 'VRMC_vrm'];
  json.extensions = {
    ...(json.extensions ?? {}),
    VRMC_vrm: {
      specVersion: '1.0',
      meta: { name: 'test', version: '1', authors: ['test'], licenseUrl: 'https://vrm.dev/licenses/1.0/' },
      humanoid: { humanBones: Object.fromEntries(VRM_BONE_ORDER.map((bone, j) => [bone, { node: nodeOf(names[j]) }])) },
    },
  };
  let text = JSON.stringify(json);
  while (text.length % 4) text += ' ';
  const jsonBytes = new TextEncoder().encode(text);
  const rest = glb.subarray(20 + jsonLen);
  const out = new Uint8Array(20 + jsonBytes.length + rest.length);
  const o = new DataView(out.buffer);
  o.setUint32(0, 0x46546c67, true); o.setUint32(4, 2, true); o.setUint32(8, out.length, true);
  o.setUint32(12, jsonBytes.length, true); o.setUint32(16, 0x4e4f534a, true);
  out.set(jsonBytes, 20);
  out.set(rest, 20 + jsonBytes.length);
  return out;
}

/** Parse a GLB with GLTFLoader and the given plugin registrations, collecting console warnings and errors. */
async function parseGlb(bytes: Uint8Array, register: (loader: GLTFLoader) => void): Promise<{ gltf: GLTF; warnings: string[] }> {
  const warnings: string[] = [];
  const warn = console.warn, error = console.error;
  console.warn = (...a: unknown[]) => { warnings.push(a.map(String).join(' ')); };
  console.error = (...a: unknown[]) => { warnings.push(a.map(String).join(' ')); };
  try {
    const loader = new GLTFLoader();
    register(loader);
    const buf = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) as ArrayBuffer;
    return { gltf: await loader.parseAsync(buf, ''), warnings };
  } finally {
    console.warn = warn;
    console.error = error;
  }
}

/** Load a VRM with three-vrm's VRMLoaderPlugin. */
export async function loadVrm(bytes: Uint8Array): Promise<{ vrm: VRM; warnings: string[] }> {
  const { gltf, warnings } = await parseGlb(bytes, (l) => l.register((parser) => new VRMLoaderPlugin(parser)));
  const vrm = gltf.userData.vrm as VRM | undefined;
  if (!vrm) throw new Error('three-vrm did not read the file as a VRM');
  return { vrm, warnings };
}

/** Load a VRMA with three-vrm-animation's VRMAnimationLoaderPlugin. */
export async function loadVrma(bytes: Uint8Array): Promise<{ animations: VRMAnimation[]; gltf: GLTF; warnings: string[] }> {
  const { gltf, warnings } = await parseGlb(bytes, (l) => l.register((parser) => new VRMAnimationLoaderPlugin(parser)));
  const animations = (gltf.userData.vrmAnimations ?? []) as VRMAnimation[];
  return { animations, gltf, warnings };
}

/**
 * Play a VRMA on a VRM (createVRMAnimationClip + AnimationMixer, the humanoid's normalized bones copied onto the
 * raw bones by `vrm.humanoid.update()`) and return the raw bones' world positions (cm) `[times, 22, 3]` in
 * canonical order; also the warnings three-vrm printed while making the clip.
 */
export function playVrma(vrm: VRM, animation: VRMAnimation, times: number[]): { positions: Float64Array; warnings: string[]; duration: number } {
  const warnings: string[] = [];
  const warn = console.warn;
  console.warn = (...a: unknown[]) => { warnings.push(a.map(String).join(' ')); };
  let clip;
  try {
    clip = createVRMAnimationClip(animation, vrm);
  } finally {
    console.warn = warn;
  }
  const mixer = new AnimationMixer(vrm.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  const out = new Float64Array(times.length * VRM_BONE_ORDER.length * 3);
  const v = new Vector3();
  times.forEach((t, i) => {
    mixer.setTime(t);
    vrm.humanoid.update();
    vrm.scene.updateMatrixWorld(true);
    VRM_BONE_ORDER.forEach((bone, k) => {
      const node = vrm.humanoid.getRawBoneNode(bone as Parameters<VRM['humanoid']['getRawBoneNode']>[0]);
      if (!node) throw new Error(`the VRM has no ${bone}`);
      node.getWorldPosition(v);
      out.set([v.x * 100, v.y * 100, v.z * 100], (i * VRM_BONE_ORDER.length + k) * 3);
    });
  });
  return { positions: out, warnings, duration: clip.duration };
}
