/**
 * A retargeted motion -> one glTF animation appended to the character it was retargeted onto.
 *
 * Everything in the file is kept: meshes, materials, textures, skins, extensions (meshopt, quantisation, VRM)
 * and earlier animations. The new animation's data goes into new bufferViews and accessors at the end of the
 * BIN chunk; existing bufferViews are not touched. A .gltf with separate files comes out as one GLB: its
 * buffers are joined into the BIN chunk (bufferView offsets moved accordingly) and images given by a file
 * name are embedded as bufferViews.
 *
 * Tracks (LINEAR, one key per frame at f / fps seconds): a rotation on every mapped joint and on the skeleton
 * root, a translation on the skeleton root. In the file's own node frames: a joint's node rotation is
 * `inv(W_parent) * L_j * W_j`, where L_j is the rig's local rotation (zero = the rest pose, world-aligned
 * frames as in BVH) and W the world rest rotations of the nodes, so at L = identity every node keeps its rest
 * rotation and the bind pose is unchanged.
 */
import type { CanonicalRig, Motion } from '../types.js';
import { canonicalToFileMotion } from '../skeleton/canonicalise.js';
import { mat4InvertAffine, mat4Rotation, mat4Scale } from '../math/mat4.js';
import { findResource, GltfError, readGltf, writeGlb, type GltfDocument, type GltfJson } from './container.js';
import { GLTF_UNIT_CM } from './rig.js';

/** Options of {@link addAnimationToGltf}. */
export interface AddAnimationOptions {
  /** The animation's name (default `'retargeted'`). */
  name?: string;
  /** Named in errors. */
  fileName?: string;
  /** The separate files a .gltf names by relative URI (name -> bytes). */
  resources?: Record<string, Uint8Array>;
}

const align = (n: number, a: number) => Math.ceil(n / a) * a;

const MIME: Record<string, string> = { png: 'image/png', jpg: 'image/jpeg', jpeg: 'image/jpeg', webp: 'image/webp', ktx2: 'image/ktx2' };

/** One growing BIN chunk. */
class BinBuilder {
  private parts: Uint8Array[] = [];
  length = 0;
  /** Append bytes at an offset aligned to `alignment`; returns the offset. */
  add(bytes: Uint8Array, alignment = 4): number {
    const at = align(this.length, alignment);
    if (at > this.length) this.parts.push(new Uint8Array(at - this.length));
    this.parts.push(bytes);
    this.length = at + bytes.length;
    return at;
  }
  bytes(): Uint8Array {
    const out = new Uint8Array(this.length);
    let o = 0;
    for (const p of this.parts) { out.set(p, o); o += p.length; }
    return out;
  }
}

/**
 * Put every buffer with data into one BIN chunk (buffer 0) and keep buffers without data (meshopt fallbacks)
 * after it; a GLB whose only data is its BIN chunk comes out unchanged. Images named by file are embedded.
 */
function joinBuffers(doc: GltfDocument, json: GltfJson, resources?: Record<string, Uint8Array>): BinBuilder {
  const bin = new BinBuilder();
  const oldBuffers = json.buffers ?? [];
  const newIndex: number[] = [];
  const shift: number[] = [];
  const kept: GltfJson['buffers'] = [{ byteLength: 0 }];
  oldBuffers.forEach((b, i) => {
    const data = doc.buffers[i];
    if (data) {
      // 16-byte alignment keeps every bufferView's alignment inside the moved buffer.
      shift[i] = bin.add(data.subarray(0, b.byteLength), 16);
      newIndex[i] = 0;
    } else {
      newIndex[i] = kept!.length;
      shift[i] = 0;
      const { uri: _uri, ...rest } = b;
      kept!.push(rest);
    }
  });
  for (const v of json.bufferViews ?? []) {
    if (shift[v.buffer]) v.byteOffset = (v.byteOffset ?? 0) + shift[v.buffer];
    v.buffer = newIndex[v.buffer];
    for (const key of ['EXT_meshopt_compression', 'KHR_meshopt_compression']) {
      const ext = v.extensions?.[key];
      if (!ext) continue;
      if (shift[ext.buffer]) ext.byteOffset = (ext.byteOffset ?? 0) + shift[ext.buffer];
      ext.buffer = newIndex[ext.buffer];
    }
  }
  json.buffers = kept;
  (json.images ?? []).forEach((img: { uri?: string; bufferView?: number; mimeType?: string }, i: number) => {
    if (img.uri === undefined || img.uri.startsWith('data:')) return;
    const data = findResource(img.uri, resources);
    if (!data) throw new GltfError(doc.fileName, `image ${i} is in the separate file '${img.uri}', which was not given (drop it together with the .gltf)`);
    const ext = img.uri.split('?')[0].split('.').pop()!.toLowerCase();
    const at = bin.add(data, 4);
    json.bufferViews = json.bufferViews ?? [];
    json.bufferViews.push({ buffer: 0, byteOffset: at, byteLength: data.length });
    img.bufferView = json.bufferViews.length - 1;
    img.mimeType = img.mimeType ?? MIME[ext] ?? 'image/png';
    delete img.uri;
  });
  return bin;
}

/** One node track of {@link gltfNodeTracks}: glTF's layout (rotations x, y, z, w; translations in the parent node's frame, scene units). */
export interface GltfNodeTrack {
  /** glTF node index. */
  node: number;
  path: 'rotation' | 'translation';
  /** `[F, 4]` (x, y, z, w) or `[F, 3]`. */
  values: Float32Array;
}

/**
 * The node animation of a canonical motion on a character rig: key times `[F]` (s, one per frame) and a
 * rotation track for every mapped joint and the skeleton root plus the root's translation, in the file's own
 * node frames (the module notes give the formula). What {@link addAnimationToGltf} writes, and what a viewer
 * plays on the loaded character.
 * @throws GltfError when the rig is not a character rig or the motion is empty
 */
export function gltfNodeTracks(motion: Motion, rig: CanonicalRig): { times: Float32Array; tracks: GltfNodeTrack[] } {
  const fail = (reason: string): never => { throw new GltfError(rig.name, reason); };
  const ch = rig.character ?? fail('the rig was not read from a glTF character (use rigFromGltf)');
  if (motion.frameCount < 1) fail('the motion has no frames');
  if (!(motion.fps > 0)) fail(`the motion's fps must be positive, got ${motion.fps}`);
  const fs = rig.fileSkeleton;
  const J = fs.names.length;
  const canonOf = new Int32Array(J).fill(-1);
  rig.fileJoint.forEach((fj, c) => { if (fj >= 0) canonOf[fj] = c; });
  const animated = Array.from({ length: J }, (_, j) => j).filter((j) => j === 0 || canonOf[j] >= 0);
  // Rig-local rotations (of the animated joints only: the others get no track), root world position (cm).
  const needed = new Uint8Array(J);
  for (const j of animated) needed[j] = 1;
  const file = canonicalToFileMotion(motion, rig, needed);
  const F = file.frameCount;
  const times = new Float32Array(F);
  for (let f = 0; f < F; f++) times[f] = f / motion.fps;
  const tracks: GltfNodeTrack[] = [];
  const rootParentRot = mat4Rotation(ch.rootParentWorld);
  const rot = file.rotations, restWorld = ch.restWorld;
  for (const j of animated) {
    const p = fs.parents[j];
    const wp = p >= 0 ? restWorld.subarray(p * 4, p * 4 + 4) : rootParentRot;
    // inv(W_parent) and W_j are constant per joint; the products are written out (the same expressions as
    // qmulAt, so the same numbers) and nothing is allocated per frame.
    const pw = wp[0], px = -wp[1], py = -wp[2], pz = -wp[3];
    const rw = restWorld[j * 4], rx = restWorld[j * 4 + 1], ry = restWorld[j * 4 + 2], rz = restWorld[j * 4 + 3];
    const out = new Float32Array(F * 4);
    for (let f = 0; f < F; f++) {
      const i = (f * J + j) * 4;
      const bw = rot[i], bx = rot[i + 1], by = rot[i + 2], bz = rot[i + 3];
      // t = inv(W_parent) * L_j
      const tw = pw * bw - px * bx - py * by - pz * bz;
      const tx = pw * bx + px * bw + py * bz - pz * by;
      const ty = pw * by - px * bz + py * bw + pz * bx;
      const tz = pw * bz + px * by - py * bx + pz * bw;
      // q = t * W_j
      const qw = tw * rw - tx * rx - ty * ry - tz * rz;
      const qx = tw * rx + tx * rw + ty * rz - tz * ry;
      const qy = tw * ry - tx * rz + ty * rw + tz * rx;
      const qz = tw * rz + tx * ry - ty * rx + tz * rw;
      // glTF stores (x, y, z, w); keep consecutive keys on one hemisphere so no interpolation goes the long way.
      const o = f * 4;
      const s = f > 0 && out[o - 1] * qw + out[o - 4] * qx + out[o - 3] * qy + out[o - 2] * qz < 0 ? -1 : 1;
      out[o] = s * qx; out[o + 1] = s * qy; out[o + 2] = s * qz; out[o + 3] = s * qw;
    }
    tracks.push({ node: ch.nodes[j], path: 'rotation', values: out });
  }
  const m = mat4InvertAffine(ch.rootParentWorld);
  const root = new Float32Array(F * 3), rp = file.rootPositions;
  for (let f = 0; f < F; f++) {
    // The root's world position (cm -> scene units) in its parent node's frame (mat4TransformPoint, written out).
    const x = rp[f * 3] / GLTF_UNIT_CM, y = rp[f * 3 + 1] / GLTF_UNIT_CM, z = rp[f * 3 + 2] / GLTF_UNIT_CM;
    root[f * 3] = m[0] * x + m[4] * y + m[8] * z + m[12];
    root[f * 3 + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
    root[f * 3 + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
  }
  tracks.push({ node: ch.nodes[0], path: 'translation', values: root });
  return { times, tracks };
}

/**
 * Append a retargeted motion as one animation to the character `rig` was read from, and return a GLB.
 *
 * @param bytes the character file the rig was read from (GLB or glTF JSON; VRM is a GLB)
 * @param motion canonical motion on `rig.skeleton` (what the retargeters return), cm
 * @param rig the rig from {@link rigFromGltf} on the same bytes
 * @param options animation name, file name for errors, a .gltf's separate files
 * @returns the GLB bytes: the input with one more animation
 * @throws GltfError when the rig was not read from this file or the motion is empty
 */
export function addAnimationToGltf(
  bytes: Uint8Array, motion: Motion, rig: CanonicalRig, options: AddAnimationOptions = {},
): Uint8Array {
  const fileName = options.fileName ?? rig.name;
  const fail = (reason: string): never => { throw new GltfError(fileName, reason); };
  const ch = rig.character ?? fail('the rig was not read from a glTF character (use rigFromGltf)');
  const doc = readGltf(bytes, { fileName, resources: options.resources });
  const json: GltfJson = structuredClone(doc.json);
  const nodes = json.nodes ?? [];
  const fs = rig.fileSkeleton;
  if (ch.nodes.length !== fs.names.length || ch.nodes.some((n, j) => !nodes[n] || !fs.names[j].startsWith(nodes[n].name?.trim() || `node${n}`))) {
    fail('the rig was read from another file (its joints are not this file\'s nodes)');
  }
  if (motion.frameCount < 1) fail('the motion has no frames');
  const { times, tracks } = gltfNodeTracks(motion, rig);
  const F = times.length;

  const bin = joinBuffers(doc, json, options.resources);
  json.bufferViews = json.bufferViews ?? [];
  json.accessors = json.accessors ?? [];
  const addAccessor = (data: Float32Array, type: 'SCALAR' | 'VEC3' | 'VEC4', minMax = false): number => {
    const at = bin.add(new Uint8Array(data.buffer, data.byteOffset, data.byteLength), 4);
    json.bufferViews!.push({ buffer: 0, byteOffset: at, byteLength: data.byteLength });
    const acc: Record<string, unknown> = {
      bufferView: json.bufferViews!.length - 1, componentType: 5126, count: F, type,
    };
    if (minMax) { acc.min = [data[0]]; acc.max = [data[data.length - 1]]; }
    json.accessors!.push(acc);
    return json.accessors!.length - 1;
  };
  const timeAccessor = addAccessor(times, 'SCALAR', true);
  const samplers: { input: number; output: number; interpolation: string }[] = [];
  const channels: { sampler: number; target: { node: number; path: string } }[] = [];
  for (const t of tracks) {
    const node = nodes[t.node];
    if (node.matrix) {
      // Animated nodes must use TRS (glTF 2.0, 3.7.2): split the matrix, which is the rest transform.
      const m = Float64Array.from(node.matrix as number[]);
      const r = mat4Rotation(m);
      node.translation = [m[12], m[13], m[14]];
      node.rotation = [r[1], r[2], r[3], r[0]];
      node.scale = mat4Scale(m);
      delete node.matrix;
    }
    samplers.push({ input: timeAccessor, output: addAccessor(t.values, t.path === 'rotation' ? 'VEC4' : 'VEC3'), interpolation: 'LINEAR' });
    channels.push({ sampler: samplers.length - 1, target: { node: t.node, path: t.path } });
  }
  json.animations = [...(json.animations ?? []), { name: options.name ?? 'retargeted', channels, samplers }];
  json.buffers![0].byteLength = bin.length;
  return writeGlb(json, bin.bytes());
}
