/**
 * glTF motion fixtures for the source tests, made with three.js (independent of the library's reader): a
 * registry BVH clip read by three's BVHLoader (skeleton + AnimationClip), rescaled to metres, exported by
 * GLTFExporter under Node as a GLB with one or more animations, optionally skinned; key subsets at uneven
 * times and STEP tracks; a CUBICSPLINE version made by editing the exported file; GLB JSON/BIN editing.
 *
 * BVHLoader adds the root OFFSET to the root's position channels; where the library reads a root's channels
 * as absolute positions (its detection, per clip), the fixture takes the OFFSET back off the root track, so
 * both sides mean the same motion.
 */
import {
  AnimationClip, BufferGeometry, Float32BufferAttribute, InterpolateDiscrete, MeshBasicMaterial, QuaternionKeyframeTrack,
  Object3D, Scene, Skeleton, SkinnedMesh, Uint16BufferAttribute, VectorKeyframeTrack, type Bone, type KeyframeTrack,
} from 'three';
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';
import { GLTFExporter } from 'three/examples/jsm/exporters/GLTFExporter.js';
import { importBvh, readGltf, writeGlb, type GltfJson, type Motion } from '../../src/index.js';
import { readAccessor } from '../../src/gltf/container.js';
import { installFileReader } from './characters.js';
import { readData } from './data.js';

/** A BVH text cut to frames [from, from + count). */
export function bvhFrames(text: string, from: number, count: number): string {
  const at = text.indexOf('MOTION');
  const lines = text.slice(at).split(/\r?\n/);
  const ft = lines.findIndex((l) => /^Frame Time:/i.test(l.trim()));
  const frames = lines.slice(ft + 1).filter((l) => l.trim()).slice(from, from + count);
  return `${text.slice(0, at)}MOTION\nFrames: ${frames.length}\n${lines[ft].trim()}\n${frames.join('\n')}\n`;
}

/** A BVH clip both ways: the library's file motion (cm) and three's skeleton and clip in metres. */
export interface BvhPair {
  text: string;
  motion: Motion;
  bones: Bone[];
  clip: AnimationClip;
}

/** Read a registry BVH (frames [from, from + count)) with importBvh and with three's BVHLoader (metres). */
export function bvhPair(file: string, from: number, count: number, name = 'clip'): BvhPair {
  const text = bvhFrames(readData(file), from, count);
  const imported = importBvh(text, { fileName: file });
  const toMetres = imported.scale / 100;
  const result = new BVHLoader().parse(text);
  const bones = result.skeleton.bones;
  const rootOffset = bones[0].position.clone();
  for (const b of bones) b.position.multiplyScalar(toMetres);
  const rootTrack = result.clip.tracks.find((t: KeyframeTrack) => t.name === `${bones[0].name}.position`)!;
  // Whether the library read the root channels as absolute (then BVHLoader's added OFFSET comes off).
  const lib = imported.fileMotion.rootPositions;
  const absolute = [0, 1, 2].every((k) => Math.abs(lib[k] - (rootTrack.values[k] - rootOffset.getComponent(k)) * imported.scale) < 1e-3);
  const tracks = result.clip.tracks.map((t: KeyframeTrack) => {
    if (!t.name.endsWith('.position')) return t;
    const v = Float32Array.from(t.values);
    const root = t === rootTrack && absolute;
    for (let i = 0; i < v.length; i += 3) {
      if (root) { v[i] -= rootOffset.x; v[i + 1] -= rootOffset.y; v[i + 2] -= rootOffset.z; }
      v[i] *= toMetres; v[i + 1] *= toMetres; v[i + 2] *= toMetres;
    }
    return new VectorKeyframeTrack(t.name, Array.from(t.times), Array.from(v));
  });
  return { text, motion: imported.fileMotion, bones, clip: new AnimationClip(name, -1, tracks) };
}

/** The clip with only keys `keep` (indices) on every track, optionally STEP, key times through `warp` (s -> s). */
export function subsetClip(clip: AnimationClip, keep: number[], name: string, step = false, warp = (t: number) => t): AnimationClip {
  const tracks = clip.tracks.map((t) => {
    const n = t.getValueSize();
    const times = keep.map((k) => warp(t.times[k]));
    const values = keep.flatMap((k) => Array.from(t.values.subarray(k * n, k * n + n)));
    const out = t instanceof QuaternionKeyframeTrack ? new QuaternionKeyframeTrack(t.name, times, values) : new VectorKeyframeTrack(t.name, times, values);
    if (step) out.setInterpolation(InterpolateDiscrete);
    return out;
  });
  return new AnimationClip(name, -1, tracks);
}

/** A skinned mesh of one small triangle per bone, weighted fully to it (so the GLB has a skin). */
function skinnedMesh(bones: Bone[]): SkinnedMesh {
  const positions: number[] = [], skinIndex: number[] = [], skinWeight: number[] = [];
  bones.forEach((b, j) => {
    const p = b.getWorldPosition(b.position.clone());
    positions.push(p.x, p.y, p.z, p.x + 0.01, p.y, p.z, p.x, p.y + 0.01, p.z);
    for (let i = 0; i < 3; i++) { skinIndex.push(j, 0, 0, 0); skinWeight.push(1, 0, 0, 0); }
  });
  const g = new BufferGeometry();
  g.setAttribute('position', new Float32BufferAttribute(positions, 3));
  g.setAttribute('skinIndex', new Uint16BufferAttribute(skinIndex, 4));
  g.setAttribute('skinWeight', new Float32BufferAttribute(skinWeight, 4));
  const mesh = new SkinnedMesh(g, new MeshBasicMaterial());
  mesh.name = 'Body';
  return mesh;
}

/** Export the skeleton (root bone `bones[0]`, and `extra` objects beside it) with `clips` as a GLB; skinned when `skin`. */
export async function exportGlb(bones: Bone[], clips: AnimationClip[], skin = false, extra: Object3D[] = []): Promise<Uint8Array> {
  installFileReader();
  const scene = new Scene();
  scene.add(bones[0], ...extra);
  scene.updateMatrixWorld(true);
  if (skin) {
    const mesh = skinnedMesh(bones);
    scene.add(mesh);
    scene.updateMatrixWorld(true);
    mesh.bind(new Skeleton(bones));
  }
  const glb = await new GLTFExporter().parseAsync(scene, { binary: true, animations: clips }) as ArrayBuffer;
  return new Uint8Array(glb);
}

/** Edit a GLB's JSON (and optionally its BIN chunk, passed as a copy) and write it back. */
export function editGlb(glb: Uint8Array, edit: (json: GltfJson, bin: Uint8Array) => Uint8Array | void): Uint8Array {
  const doc = readGltf(glb);
  const json = structuredClone(doc.json);
  const bin = Uint8Array.from(doc.buffers[0] ?? new Uint8Array(0));
  const out = edit(json, bin) ?? bin;
  json.buffers![0].byteLength = out.length;
  return writeGlb(json, out);
}

/**
 * Turn every LINEAR sampler of every animation into CUBICSPLINE with tangents from central differences
 * (one-sided at the ends); rotations are first put on one hemisphere key to key. The new outputs go at the
 * end of the BIN chunk.
 */
export async function toCubicSpline(glb: Uint8Array): Promise<Uint8Array> {
  const doc = readGltf(glb);
  const json = structuredClone(doc.json);
  const parts: Uint8Array[] = [doc.buffers[0]!];
  let length = doc.buffers[0]!.length;
  for (const anim of json.animations ?? []) {
    for (const s of anim.samplers as { input: number; output: number; interpolation?: string }[]) {
      const t = (await readAccessor(doc, s.input)).values;
      const { values: v, components: C } = await readAccessor(doc, s.output);
      const K = t.length;
      if (C === 4) {
        for (let k = 1; k < K; k++) {
          let d = 0;
          for (let c = 0; c < 4; c++) d += v[(k - 1) * 4 + c] * v[k * 4 + c];
          if (d < 0) for (let c = 0; c < 4; c++) v[k * 4 + c] *= -1;
        }
      }
      const out = new Float32Array(K * 3 * C);
      for (let k = 0; k < K; k++) {
        const a = Math.max(0, k - 1), b = Math.min(K - 1, k + 1);
        for (let c = 0; c < C; c++) {
          const tangent = (v[b * C + c] - v[a * C + c]) / (t[b] - t[a]);
          out[(k * 3) * C + c] = tangent;
          out[(k * 3 + 1) * C + c] = v[k * C + c];
          out[(k * 3 + 2) * C + c] = tangent;
        }
      }
      const pad = (4 - (length % 4)) % 4;
      if (pad) { parts.push(new Uint8Array(pad)); length += pad; }
      json.bufferViews!.push({ buffer: 0, byteOffset: length, byteLength: out.byteLength });
      parts.push(new Uint8Array(out.buffer));
      length += out.byteLength;
      json.accessors!.push({ bufferView: json.bufferViews!.length - 1, componentType: 5126, count: K * 3, type: C === 4 ? 'VEC4' : 'VEC3' });
      s.output = json.accessors!.length - 1;
      s.interpolation = 'CUBICSPLINE';
    }
  }
  const bin = new Uint8Array(length);
  let o = 0;
  for (const p of parts) { bin.set(p, o); o += p.length; }
  json.buffers![0].byteLength = length;
  return writeGlb(json, bin);
}
