/**
 * Characters for the glTF tests, made and played with three.js (independent of the library's reader and
 * writer): a skinned humanoid built from Bones and exported with GLTFExporter under Node, optionally with a
 * VRM 0.x / 1.0 humanoid extension; and a GLTFLoader + AnimationMixer harness that plays a written GLB.
 *
 * Node lacks two browser APIs three.js uses here: FileReader (GLTFExporter reads its Blobs with it) and image
 * decoding (GLTFLoader turns images into textures). {@link installFileReader} adds a FileReader over
 * `Blob.arrayBuffer()`; {@link loadGlb} registers a texture plugin that checks each image's bytes (WebP/PNG/JPEG
 * signature) and makes an empty Texture instead of decoding pixels. Everything else is three's own code.
 */
import { existsSync, readdirSync, readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import {
  AnimationMixer, Bone, LoopOnce, BoxGeometry, Float32BufferAttribute, MeshStandardMaterial, Object3D, Quaternion,
  Scene, Skeleton, SkinnedMesh, Texture, Uint16BufferAttribute, Vector3, type AnimationClip, type Material,
} from 'three';
import { GLTFExporter } from 'three/examples/jsm/exporters/GLTFExporter.js';
import { GLTFLoader, type GLTF, type GLTFParser } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

/** `<repo>/../shared/characters/valid`: the four MIT avatars (never copied into the repository). */
export const AVATAR_DIR = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..', '..', 'shared', 'characters', 'valid');

/** The avatar GLB files present, by name. */
export function avatarFiles(): string[] {
  if (!existsSync(AVATAR_DIR)) return [];
  return readdirSync(AVATAR_DIR).filter((f) => f.endsWith('.glb')).sort();
}

export function readAvatar(name: string): Uint8Array {
  return new Uint8Array(readFileSync(join(AVATAR_DIR, name)));
}

/** A minimal FileReader (readAsArrayBuffer, readAsDataURL) on top of Blob, for GLTFExporter under Node. */
export function installFileReader(): void {
  if ((globalThis as { FileReader?: unknown }).FileReader) return;
  class NodeFileReader {
    result: ArrayBuffer | string | null = null;
    onload: (() => void) | null = null;
    onloadend: (() => void) | null = null;
    private done(r: ArrayBuffer | string) {
      this.result = r;
      this.onload?.();
      this.onloadend?.();
    }
    readAsArrayBuffer(blob: Blob) { void blob.arrayBuffer().then((b) => this.done(b)); }
    readAsDataURL(blob: Blob) {
      void blob.arrayBuffer().then((b) => this.done(`data:${blob.type || 'application/octet-stream'};base64,${Buffer.from(b).toString('base64')}`));
    }
  }
  (globalThis as { FileReader?: unknown }).FileReader = NodeFileReader;
}

/** Joint names of the synthetic humanoid per naming family. */
export type Naming = 'mixamo' | 'vrm';
export const CANON = ['Hips', 'Spine', 'Spine1', 'Spine2', 'Neck', 'Head', 'LeftUpLeg', 'LeftLeg', 'LeftFoot', 'LeftToeBase',
  'RightUpLeg', 'RightLeg', 'RightFoot', 'RightToeBase', 'LeftShoulder', 'LeftArm', 'LeftForeArm', 'LeftHand',
  'RightShoulder', 'RightArm', 'RightForeArm', 'RightHand'];
export const PARENT = [-1, 0, 1, 2, 3, 4, 0, 6, 7, 8, 0, 10, 11, 12, 3, 14, 15, 16, 3, 18, 19, 20];
/** VRM-style names (UniVRM's J_Bip_*), which the name mapper does not know; the VRM map has to do it. */
const VRM_NAMES = ['J_Bip_C_Hips', 'J_Bip_C_Spine', 'J_Bip_C_Chest', 'J_Bip_C_UpperChest', 'J_Bip_C_Neck', 'J_Bip_C_Head',
  'J_Bip_L_UpperLeg', 'J_Bip_L_LowerLeg', 'J_Bip_L_Foot', 'J_Bip_L_ToeBase', 'J_Bip_R_UpperLeg', 'J_Bip_R_LowerLeg',
  'J_Bip_R_Foot', 'J_Bip_R_ToeBase', 'J_Bip_L_Shoulder', 'J_Bip_L_UpperArm', 'J_Bip_L_LowerArm', 'J_Bip_L_Hand',
  'J_Bip_R_Shoulder', 'J_Bip_R_UpperArm', 'J_Bip_R_LowerArm', 'J_Bip_R_Hand'];
const VRM_BONE = ['hips', 'spine', 'chest', 'upperChest', 'neck', 'head', 'leftUpperLeg', 'leftLowerLeg', 'leftFoot',
  'leftToes', 'rightUpperLeg', 'rightLowerLeg', 'rightFoot', 'rightToes', 'leftShoulder', 'leftUpperArm',
  'leftLowerArm', 'leftHand', 'rightShoulder', 'rightUpperArm', 'rightLowerArm', 'rightHand'];
/** Rest offsets in metres (a 1.7 m figure facing +Z), arms down 40 degrees (A-pose) when `aPose`. */
export function restOffsets(aPose: boolean): [number, number, number][] {
  const a = aPose ? (40 * Math.PI) / 180 : 0;
  const arm = (s: number, l: number): [number, number, number] => [s * l * Math.cos(a), -l * Math.sin(a), 0];
  return [[0, 0.95, 0], [0, 0.1, 0], [0, 0.1, 0], [0, 0.1, 0], [0, 0.15, 0], [0, 0.1, 0],
    [0.09, -0.05, 0], [0, -0.42, 0], [0, -0.42, 0], [0, -0.06, 0.14], [-0.09, -0.05, 0], [0, -0.42, 0], [0, -0.42, 0], [0, -0.06, 0.14],
    [0.04, 0.12, 0], arm(1, 0.14), arm(1, 0.28), arm(1, 0.26), [-0.04, 0.12, 0], arm(-1, 0.14), arm(-1, 0.28), arm(-1, 0.26)];
}

/** Options of {@link makeHumanoidGlb}. */
export interface HumanoidOptions {
  naming?: Naming;
  /** Prefix for every bone name (e.g. 'mixamorig:'). */
  prefix?: string;
  aPose?: boolean;
  /** Add a VRM humanoid extension of this version (with `naming: 'vrm'`). */
  vrm?: 0 | 1;
  /** Give every bone a rest rotation (as Blender/FBX exports do) instead of identity frames. */
  rotatedFrames?: boolean;
  /** Put the skeleton under an 'Armature' node scaled by 0.01 with centimetre bones (as FBX-born files do). */
  centimetreArmature?: boolean;
}

/**
 * A skinned humanoid (22 bones plus a finger under each hand) with one box per bone skinned to it, exported by
 * three's GLTFExporter as GLB. World rest positions are the same whatever `rotatedFrames` says: the rest
 * rotations are compensated in the children's translations.
 */
export async function makeHumanoidGlb(options: HumanoidOptions = {}): Promise<Uint8Array> {
  installFileReader();
  const names = (options.naming === 'vrm' ? VRM_NAMES : CANON).map((n) => (options.prefix ?? '') + n);
  const offsets = restOffsets(options.aPose ?? false);
  const unit = options.centimetreArmature ? 100 : 1;
  const bones = names.map((n) => { const b = new Bone(); b.name = n; return b; });
  const worldRot: Quaternion[] = [];
  bones.forEach((b, j) => {
    const r = options.rotatedFrames ? new Quaternion().setFromAxisAngle(new Vector3(1, 2, 3 + j).normalize(), 0.3 + j * 0.2) : new Quaternion();
    worldRot[j] = r;
    const p = PARENT[j];
    const t = new Vector3(...offsets[j]).multiplyScalar(unit);
    if (p >= 0) {
      t.applyQuaternion(worldRot[p].clone().invert());
      b.quaternion.copy(worldRot[p].clone().invert().multiply(r));
      bones[p].add(b);
    } else b.quaternion.copy(r);
    b.position.copy(t);
  });
  const fingers = [17, 21].map((h) => {
    const f = new Bone();
    f.name = names[h].replace(/Hand$/, options.naming === 'vrm' ? 'Index1' : 'HandIndex1');
    f.position.copy(new Vector3(h === 17 ? 0.05 * unit : -0.05 * unit, 0, 0).applyQuaternion(worldRot[h].clone().invert()));
    bones[h].add(f);
    return f;
  });
  const all = [...bones, ...fingers];
  const scene = new Scene();
  const root = options.centimetreArmature ? new Object3D() : scene;
  if (options.centimetreArmature) {
    root.name = 'Armature';
    root.scale.setScalar(0.01);
    scene.add(root);
  }
  root.add(bones[0]);
  scene.updateMatrixWorld(true);
  const mesh = boxSkinnedMesh(all, 0.04, new MeshStandardMaterial({ color: 0x8899aa }));
  mesh.name = 'Body';
  scene.add(mesh);
  scene.updateMatrixWorld(true);
  mesh.bind(new Skeleton(all));
  const glb = await new GLTFExporter().parseAsync(scene, { binary: true }) as ArrayBuffer;
  const bytes = new Uint8Array(glb);
  return options.vrm === undefined ? bytes : withVrmExtension(bytes, options.vrm, names);
}

/** Add a VRM humanoid extension (bone -> node by name) to a GLB, by editing its JSON chunk. */
function withVrmExtension(glb: Uint8Array, version: 0 | 1, names: string[]): Uint8Array {
  const dv = new DataView(glb.buffer, glb.byteOffset, glb.byteLength);
  const jsonLen = dv.getUint32(12, true);
  const json = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + jsonLen)));
  const nodeOf = (n: string) => json.nodes.findIndex((x: { name?: string }) => x.name === n);
  json.extensionsUsed = [...(json.extensionsUsed ?? []), version === 0 ? 'VRM' : 'VRMC_vrm'];
  json.extensions = json.extensions ?? {};
  if (version === 0) {
    json.extensions.VRM = { specVersion: '0.0', humanoid: { humanBones: VRM_BONE.map((bone, j) => ({ bone, node: nodeOf(names[j]) })) } };
  } else {
    json.extensions.VRMC_vrm = {
      specVersion: '1.0', meta: { name: 'test', licenseUrl: 'https://vrm.dev/licenses/1.0/' },
      humanoid: { humanBones: Object.fromEntries(VRM_BONE.map((bone, j) => [bone, { node: nodeOf(names[j]) }])) },
    };
  }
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

const SIGNATURES: Record<string, (b: Uint8Array) => boolean> = {
  'image/webp': (b) => String.fromCharCode(...b.subarray(0, 4)) === 'RIFF' && String.fromCharCode(...b.subarray(8, 12)) === 'WEBP',
  'image/png': (b) => b[0] === 0x89 && String.fromCharCode(...b.subarray(1, 4)) === 'PNG',
  'image/jpeg': (b) => b[0] === 0xff && b[1] === 0xd8,
};

/** A GLTFLoader plugin that stands in for image decoding under Node: checks the image bytes, returns a Texture. */
function nodeTexturePlugin(parser: GLTFParser) {
  return {
    name: 'EXT_texture_webp', // replaces three's WebP plugin (which needs the DOM to probe WebP support)
    async loadTexture(textureIndex: number) {
      const json = parser.json;
      const tex = json.textures[textureIndex];
      const source = tex.extensions?.EXT_texture_webp?.source ?? tex.source;
      const img = json.images[source];
      if (img.bufferView === undefined) throw new Error(`image ${source} is not embedded`);
      const bytes = new Uint8Array(await parser.getDependency('bufferView', img.bufferView));
      const check = SIGNATURES[img.mimeType];
      if (!check || !check(bytes)) throw new Error(`image ${source} (${img.mimeType}) does not start like one`);
      const t = new Texture();
      t.flipY = false;
      return t;
    },
  };
}

/** Load a GLB with three's GLTFLoader (MeshoptDecoder set), collecting every console warning and error. */
export async function loadGlb(bytes: Uint8Array): Promise<{ gltf: GLTF; warnings: string[]; nodeObject: Map<number, Object3D> }> {
  const warnings: string[] = [];
  const warn = console.warn, error = console.error;
  console.warn = (...a: unknown[]) => { warnings.push(a.map(String).join(' ')); };
  console.error = (...a: unknown[]) => { warnings.push(a.map(String).join(' ')); };
  try {
    const loader = new GLTFLoader();
    loader.setMeshoptDecoder(MeshoptDecoder);
    loader.register(nodeTexturePlugin);
    const buf = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) as ArrayBuffer;
    const gltf = await loader.parseAsync(buf, '');
    const nodeObject = new Map<number, Object3D>();
    gltf.scene.traverse((o) => {
      const a = gltf.parser.associations.get(o);
      if (a && a.nodes !== undefined) nodeObject.set(a.nodes, o);
    });
    return { gltf, warnings, nodeObject };
  } finally {
    console.warn = warn;
    console.error = error;
  }
}

/**
 * Play `clip` with three's AnimationMixer and return the world positions (cm) of `nodes` at each time:
 * `[times, nodes, 3]`.
 */
export function mixerPositions(gltf: GLTF, nodeObject: Map<number, Object3D>, clip: AnimationClip,
  nodes: number[], times: number[]): Float64Array {
  const mixer = new AnimationMixer(gltf.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(LoopOnce, 1); // a looping action wraps its last key (t = duration) back to the first
  action.clampWhenFinished = true;
  action.play();
  const out = new Float64Array(times.length * nodes.length * 3);
  const v = new Vector3();
  times.forEach((t, i) => {
    mixer.setTime(t);
    gltf.scene.updateMatrixWorld(true);
    nodes.forEach((n, k) => {
      const o = nodeObject.get(n);
      if (!o) throw new Error(`node ${n} is not in the loaded scene`);
      o.getWorldPosition(v);
      out.set([v.x * 100, v.y * 100, v.z * 100], (i * nodes.length + k) * 3);
    });
  });
  return out;
}

/**
 * A skinned mesh of one small box (edge `size` m) per bone at the bone's rest world position, each box fully
 * weighted to its bone; the caller adds it to the scene (world matrices updated) and binds the skeleton.
 */
export function boxSkinnedMesh(bones: Object3D[], size: number, material: Material): SkinnedMesh {
  const positions: number[] = [], skinIndex: number[] = [], skinWeight: number[] = [], index: number[] = [];
  bones.forEach((b, j) => {
    const box = new BoxGeometry(size, size, size).toNonIndexed();
    const at = b.getWorldPosition(new Vector3());
    const p = box.getAttribute('position');
    const base = positions.length / 3;
    for (let i = 0; i < p.count; i++) {
      positions.push(p.getX(i) + at.x, p.getY(i) + at.y, p.getZ(i) + at.z);
      skinIndex.push(j, 0, 0, 0);
      skinWeight.push(1, 0, 0, 0);
      index.push(base + i);
    }
  });
  const geometry = new BoxGeometry();
  geometry.setIndex(index);
  geometry.setAttribute('position', new Float32BufferAttribute(positions, 3));
  geometry.deleteAttribute('normal');
  geometry.deleteAttribute('uv');
  geometry.setAttribute('skinIndex', new Uint16BufferAttribute(skinIndex, 4));
  geometry.setAttribute('skinWeight', new Float32BufferAttribute(skinWeight, 4));
  return new SkinnedMesh(geometry, material);
}
