/**
 * A skinned character as the target: the dropped files -> glTF bytes the library reads (`rigFromGltf`), and
 * the character drawn with three.js, playing the retargeted motion through an AnimationMixer.
 *
 * - `.glb` and `.vrm` are used as they are; a `.gltf` takes the other dropped files as its buffers and images
 *   (by name); meshopt-compressed and quantised files are read with three's MeshoptDecoder.
 * - `.fbx` is read with three's FBXLoader and converted in the page to a GLB with GLTFExporter (FBX lengths
 *   are centimetres, so the converted scene is scaled by 0.01 to glTF's metres); that GLB is then the
 *   character, and what *Export glTF* extends.
 *
 * The node tracks come from the library (`gltfNodeTracks`), the same numbers `addAnimationToGltf` writes, so
 * what plays here is what the exported file plays.
 *
 * ```ts
 * const files = await readCharacterFiles(droppedFiles);          // null when none is a character file
 * const figure = await CharacterFigure.load(files);
 * stage.world.add(figure.object);
 * figure.setMotion(gltfNodeTracks(motion, rig), motion.fps);
 * figure.showFrame(f);
 * ```
 */
import * as THREE from 'three/webgpu';
import { GLTFLoader, type GLTF } from 'three/addons/loaders/GLTFLoader.js';
import { GLTFExporter } from 'three/addons/exporters/GLTFExporter.js';
import { FBXLoader } from 'three/addons/loaders/FBXLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import type { GltfNodeTrack } from '../../src/index.js';

/** Files that are a character (the first one found among the dropped files is used). */
export const CHARACTER_FILE = /\.(glb|gltf|vrm|fbx)$/i;

export interface CharacterFiles {
  /** The character file's name (the .fbx's for a converted FBX). */
  fileName: string;
  /** GLB or glTF JSON bytes. */
  bytes: Uint8Array;
  /** A .gltf's other files by name. */
  resources: Record<string, Uint8Array>;
  /** Set when the bytes were converted in the page. */
  convertedFrom?: 'fbx';
}

const bytesOf = async (f: File) => new Uint8Array(await f.arrayBuffer());

/** The character among dropped files (others become a .gltf's resources), or null when there is none. */
export async function readCharacterFiles(files: File[]): Promise<CharacterFiles | null> {
  const main = files.find((f) => CHARACTER_FILE.test(f.name));
  if (!main) return null;
  const bytes = await bytesOf(main);
  if (/\.fbx$/i.test(main.name)) return { fileName: main.name, bytes: await fbxToGlb(bytes, main.name), resources: {}, convertedFrom: 'fbx' };
  const resources: Record<string, Uint8Array> = {};
  for (const f of files) if (f !== main) resources[f.name] = await bytesOf(f);
  return { fileName: main.name, bytes, resources };
}

/** An FBX (binary or ASCII) -> GLB with its meshes, skins and materials, through three's FBXLoader and GLTFExporter. */
async function fbxToGlb(bytes: Uint8Array, fileName: string): Promise<Uint8Array> {
  let group: THREE.Group;
  try {
    group = new FBXLoader().parse(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) as ArrayBuffer, '');
  } catch (e) {
    throw new Error(`${fileName}: not a readable FBX file (${e instanceof Error ? e.message : String(e)})`);
  }
  let skinned = false;
  group.traverse((o) => { if ((o as THREE.SkinnedMesh).isSkinnedMesh) skinned = true; });
  if (!skinned) throw new Error(`${fileName}: has no skinned mesh: a character needs a mesh bound to a skeleton`);
  const root = new THREE.Group();
  root.scale.setScalar(0.01); // FBX centimetres -> glTF metres
  root.add(group);
  root.updateMatrixWorld(true);
  const glb = await new GLTFExporter().parseAsync(root, { binary: true, animations: [] }) as ArrayBuffer;
  return new Uint8Array(glb);
}

/** The loaded character: its scene (in cm under `object`), node objects by glTF index, and a mixer. */
export class CharacterFigure {
  /** Add to the stage's world (cm); its position is the character's displacement in cm. */
  readonly object = new THREE.Group();
  private mixer: THREE.AnimationMixer | null = null;
  private fps = 30;
  private frames = 1;

  private constructor(private readonly gltf: GLTF, readonly nodes: Map<number, THREE.Object3D>) {
    gltf.scene.scale.setScalar(100); // glTF metres -> the world's centimetres
    this.object.add(gltf.scene);
  }

  /** Parse the character with GLTFLoader (meshopt decoder set; a .gltf's files served from memory). */
  static async load(files: CharacterFiles): Promise<CharacterFigure> {
    const manager = new THREE.LoadingManager();
    const urls: string[] = [];
    manager.setURLModifier((url) => {
      const name = decodeURIComponent(url.split('/').pop() ?? url);
      const data = files.resources[name];
      if (!data) return url;
      const u = URL.createObjectURL(new Blob([data as BlobPart]));
      urls.push(u);
      return u;
    });
    const loader = new GLTFLoader(manager);
    loader.setMeshoptDecoder(MeshoptDecoder);
    const b = files.bytes;
    let gltf: GLTF;
    try {
      gltf = await loader.parseAsync(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength) as ArrayBuffer, '');
    } finally {
      for (const u of urls) URL.revokeObjectURL(u);
    }
    const nodes = new Map<number, THREE.Object3D>();
    gltf.scene.traverse((o) => {
      const a = gltf.parser.associations.get(o as THREE.Object3D);
      if (a && a.nodes !== undefined) nodes.set(a.nodes, o);
      const mesh = o as THREE.Mesh;
      if (mesh.isMesh) {
        mesh.castShadow = true;
        mesh.receiveShadow = true;
        mesh.frustumCulled = false; // a skinned mesh's bounds are its rest pose; the motion walks away from them
      }
    });
    return new CharacterFigure(gltf, nodes);
  }

  /** Number of meshes (skinned or not) in the character. */
  get meshCount(): number {
    let n = 0;
    this.gltf.scene.traverse((o) => { if ((o as THREE.Mesh).isMesh) n++; });
    return n;
  }

  /** Play these node tracks (from `gltfNodeTracks`); `fps` maps frames to key times. */
  setMotion(anim: { times: Float32Array; tracks: GltfNodeTrack[] }, fps: number): void {
    this.mixer?.stopAllAction();
    const tracks = anim.tracks.map((t) => {
      const o = this.nodes.get(t.node);
      if (!o) throw new Error(`the character's node ${t.node} is not in the loaded scene`);
      return t.path === 'rotation'
        ? new THREE.QuaternionKeyframeTrack(`${o.uuid}.quaternion`, anim.times, t.values)
        : new THREE.VectorKeyframeTrack(`${o.uuid}.position`, anim.times, t.values);
    });
    this.mixer = new THREE.AnimationMixer(this.gltf.scene);
    const action = this.mixer.clipAction(new THREE.AnimationClip('retargeted', -1, tracks));
    action.setLoop(THREE.LoopOnce, 1); // a repeating action would wrap the last frame back to the first
    action.clampWhenFinished = true;
    action.play();
    this.fps = fps;
    this.frames = anim.times.length;
  }

  /** Pose the character at frame `f`, displaced by `offset` cm. */
  showFrame(f: number, offset: THREE.Vector3): void {
    this.object.position.copy(offset);
    this.mixer?.setTime(Math.min(f, this.frames - 1) / this.fps);
    this.object.updateMatrixWorld(true);
  }

  /** World positions (cm, in the stage world, displacement removed) of the given glTF nodes at the shown frame. */
  nodePositions(nodes: number[]): number[] {
    const v = new THREE.Vector3();
    const out: number[] = [];
    for (const n of nodes) {
      const o = this.nodes.get(n);
      if (!o) throw new Error(`node ${n} is not in the character`);
      o.getWorldPosition(v);
      const p = this.object.parent ? this.object.parent.worldToLocal(v.clone()) : v.clone().multiplyScalar(100);
      out.push(p.x - this.object.position.x, p.y - this.object.position.y, p.z - this.object.position.z);
    }
    return out;
  }

  dispose(): void {
    this.mixer?.stopAllAction();
    this.object.removeFromParent();
    this.gltf.scene.traverse((o) => {
      const mesh = o as THREE.Mesh;
      if (!mesh.isMesh) return;
      mesh.geometry.dispose();
      for (const m of Array.isArray(mesh.material) ? mesh.material : [mesh.material]) m.dispose();
    });
  }
}
