/**
 * The glTF 2.0 container: a GLB (12-byte header, JSON chunk, optional BIN chunk) or a glTF JSON text with its
 * buffers (data: URIs or separate files the caller passes), accessor reading (EXT_meshopt_compression decoded
 * with meshoptimizer's decoder), and writing a GLB back. Only the parts of the format a skeleton and an
 * animation touch are typed; everything else in the JSON is carried through as it is.
 */
import { MeshoptDecoder } from 'meshoptimizer/decoder';

/** A malformed or unusable glTF file; the message starts with the file name. */
export class GltfError extends Error {
  constructor(readonly fileName: string, readonly reason: string) {
    super(`${fileName}: ${reason}`);
    this.name = 'GltfError';
  }
}

/* eslint-disable @typescript-eslint/no-explicit-any */
/** The glTF JSON (typed loosely: unknown fields are kept as they are). */
export type GltfJson = Record<string, any> & {
  nodes?: GltfNode[];
  skins?: { joints: number[]; inverseBindMatrices?: number; skeleton?: number; name?: string }[];
  accessors?: Record<string, any>[];
  bufferViews?: Record<string, any>[];
  buffers?: { byteLength: number; uri?: string; extensions?: Record<string, any> }[];
  animations?: Record<string, any>[];
  scenes?: { nodes?: number[] }[];
  scene?: number;
  extensions?: Record<string, any>;
};

export interface GltfNode {
  name?: string;
  children?: number[];
  translation?: [number, number, number];
  rotation?: [number, number, number, number]; // x, y, z, w
  scale?: [number, number, number];
  matrix?: number[];
  mesh?: number;
  skin?: number;
  [k: string]: any;
}

/** A parsed file: its JSON and the bytes of every buffer (null for a buffer without data, e.g. a meshopt fallback). */
export interface GltfDocument {
  fileName: string;
  json: GltfJson;
  /** Bytes of buffer i, or null when it has no data (a meshopt fallback buffer). */
  buffers: (Uint8Array | null)[];
  /** Whether the input was a GLB (then buffer 0 without a uri is its BIN chunk). */
  binary: boolean;
}

const GLB_MAGIC = 0x46546c67; // 'glTF'
const CHUNK_JSON = 0x4e4f534a;
const CHUNK_BIN = 0x004e4942;

/** Whether the bytes start like a GLB. */
export function isGlb(bytes: Uint8Array): boolean {
  return bytes.length >= 4 && new DataView(bytes.buffer, bytes.byteOffset, 4).getUint32(0, true) === GLB_MAGIC;
}

function decodeDataUri(uri: string, fileName: string, what: string): Uint8Array {
  const m = /^data:[^,]*?(;base64)?,(.*)$/s.exec(uri);
  if (!m) throw new GltfError(fileName, `${what}: malformed data URI`);
  if (!m[1]) return new TextEncoder().encode(decodeURIComponent(m[2]));
  const bin = atob(m[2]);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}

/** The bytes of a relative URI among the files passed with a .gltf (matched on the decoded path, then the base name). */
export function findResource(uri: string, resources: Record<string, Uint8Array> | undefined): Uint8Array | undefined {
  if (!resources) return undefined;
  const path = decodeURIComponent(uri).replace(/^\.\//, '');
  if (resources[path]) return resources[path];
  const base = path.split('/').pop()!;
  for (const [k, v] of Object.entries(resources)) if (k.split('/').pop() === base) return v;
  return undefined;
}

/**
 * Parse a GLB or a glTF JSON text.
 * @param bytes the file
 * @param options `fileName` for errors; `resources`: the files a .gltf names by relative URI (name -> bytes)
 * @throws GltfError naming the file and what is wrong (truncated chunk, bad JSON, a missing buffer file)
 */
export function readGltf(
  bytes: Uint8Array, options: { fileName?: string; resources?: Record<string, Uint8Array> } = {},
): GltfDocument {
  const fileName = options.fileName ?? '<input>';
  const fail = (reason: string): never => { throw new GltfError(fileName, reason); };
  let json: GltfJson;
  let bin: Uint8Array | null = null;
  const binary = isGlb(bytes);
  if (binary) {
    if (bytes.length < 20) fail('truncated GLB (shorter than its header)');
    const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    const version = dv.getUint32(4, true);
    if (version !== 2) fail(`GLB version ${version}; only glTF 2.0 is supported`);
    const total = dv.getUint32(8, true);
    if (total > bytes.length) fail(`truncated GLB: the header says ${total} bytes, the file has ${bytes.length}`);
    let at = 12;
    let jsonText: string | null = null;
    while (at + 8 <= total) {
      const len = dv.getUint32(at, true), type = dv.getUint32(at + 4, true);
      if (at + 8 + len > total) fail(`truncated GLB: a chunk of ${len} bytes at byte ${at} runs past the end`);
      const chunk = bytes.subarray(at + 8, at + 8 + len);
      if (type === CHUNK_JSON && jsonText === null) jsonText = new TextDecoder().decode(chunk);
      else if (type === CHUNK_BIN && bin === null) bin = chunk;
      at += 8 + len + ((4 - (len % 4)) % 4);
    }
    if (jsonText === null) fail('GLB has no JSON chunk');
    try { json = JSON.parse(jsonText!); } catch (e) { fail(`GLB JSON chunk is not valid JSON (${(e as Error).message})`); }
  } else {
    const text = new TextDecoder().decode(bytes).replace(/^\uFEFF/, '');
    if (!/^\s*\{/.test(text)) fail('not a glTF file (neither a GLB nor glTF JSON)');
    try { json = JSON.parse(text); } catch (e) { fail(`not valid glTF JSON (${(e as Error).message})`); }
  }
  if (typeof json! !== 'object' || json! === null || typeof json!.asset !== 'object') fail('not a glTF file (no "asset" object)');
  const ver = String(json!.asset.version ?? '');
  if (!ver.startsWith('2.')) fail(`glTF version '${ver}'; only glTF 2.0 is supported`);
  const buffers = (json!.buffers ?? []).map((b, i): Uint8Array | null => {
    let data: Uint8Array | null;
    if (b.uri === undefined) data = binary && i === 0 ? bin : null;
    else if (b.uri.startsWith('data:')) data = decodeDataUri(b.uri, fileName, `buffer ${i}`);
    else {
      data = findResource(b.uri, options.resources) ?? null;
      if (!data) fail(`buffer ${i} is in the separate file '${b.uri}', which was not given (drop it together with the .gltf)`);
    }
    if (data && data.length < b.byteLength) fail(`buffer ${i} has ${data.length} bytes, the file says ${b.byteLength}`);
    return data;
  });
  return { fileName, json: json!, buffers, binary };
}

const COMPONENT: Record<number, { size: number; read: (dv: DataView, o: number) => number; max: number }> = {
  5120: { size: 1, read: (dv, o) => dv.getInt8(o), max: 127 },
  5121: { size: 1, read: (dv, o) => dv.getUint8(o), max: 255 },
  5122: { size: 2, read: (dv, o) => dv.getInt16(o, true), max: 32767 },
  5123: { size: 2, read: (dv, o) => dv.getUint16(o, true), max: 65535 },
  5125: { size: 4, read: (dv, o) => dv.getUint32(o, true), max: 4294967295 },
  5126: { size: 4, read: (dv, o) => dv.getFloat32(o, true), max: 1 },
};
const TYPE_SIZE: Record<string, number> = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };

/** The bytes of a buffer view, decoding EXT_meshopt_compression (and KHR_meshopt_compression) when present. */
export async function bufferViewBytes(doc: GltfDocument, index: number): Promise<Uint8Array> {
  const fail = (reason: string): never => { throw new GltfError(doc.fileName, reason); };
  const view = doc.json.bufferViews?.[index] ?? fail(`bufferView ${index} does not exist`);
  const ext = view.extensions?.EXT_meshopt_compression ?? view.extensions?.KHR_meshopt_compression;
  if (ext) {
    const src = doc.buffers[ext.buffer] ?? fail(`bufferView ${index}: its compressed buffer ${ext.buffer} has no data`);
    const start = ext.byteOffset ?? 0;
    if (start + ext.byteLength > src.length) fail(`bufferView ${index}: compressed data runs past buffer ${ext.buffer}`);
    await MeshoptDecoder.ready;
    const out = new Uint8Array(ext.count * ext.byteStride);
    try {
      MeshoptDecoder.decodeGltfBuffer(out, ext.count, ext.byteStride, src.subarray(start, start + ext.byteLength),
        ext.mode, ext.filter);
    } catch (e) {
      fail(`bufferView ${index}: meshopt data does not decode (${(e as Error).message})`);
    }
    return out;
  }
  const buf = doc.buffers[view.buffer] ?? fail(`bufferView ${index}: buffer ${view.buffer} has no data`);
  const start = view.byteOffset ?? 0;
  if (start + view.byteLength > buf.length) fail(`bufferView ${index} runs past the end of buffer ${view.buffer}`);
  return buf.subarray(start, start + view.byteLength);
}

/**
 * An accessor's values as float64, `[count, components]` (normalized integers mapped to [-1, 1] / [0, 1]; sparse
 * accessors applied over their dense part, or over zeros).
 */
export async function readAccessor(doc: GltfDocument, index: number): Promise<{ values: Float64Array; components: number }> {
  const fail = (reason: string): never => { throw new GltfError(doc.fileName, reason); };
  const acc = doc.json.accessors?.[index] ?? fail(`accessor ${index} does not exist`);
  const comp = COMPONENT[acc.componentType] ?? fail(`accessor ${index}: unknown componentType ${acc.componentType}`);
  const n = TYPE_SIZE[acc.type] ?? fail(`accessor ${index}: unknown type '${acc.type}'`);
  const count: number = acc.count;
  const values = new Float64Array(count * n);
  const norm = acc.normalized && acc.componentType !== 5126;
  if (acc.bufferView !== undefined) await readDense(doc, index, acc, comp, n, norm, values);
  if (acc.sparse) await applySparse(doc, index, acc, comp, n, norm, values);
  return { values, components: n };
}

type Component = { size: number; read: (dv: DataView, o: number) => number; max: number };

/** The dense part of an accessor, into `values` `[count, n]`. */
async function readDense(doc: GltfDocument, index: number, acc: Record<string, any>, comp: Component, n: number,
  norm: boolean, values: Float64Array): Promise<void> {
  const fail = (reason: string): never => { throw new GltfError(doc.fileName, reason); };
  const count: number = acc.count;
  const bytes = await bufferViewBytes(doc, acc.bufferView);
  const view = doc.json.bufferViews![acc.bufferView];
  const stride: number = view.byteStride ?? view.extensions?.EXT_meshopt_compression?.byteStride ?? n * comp.size;
  // Matrix columns are padded to 4 bytes for 1- and 2-byte components; not needed for the float MAT4 of skins.
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const base = acc.byteOffset ?? 0;
  if (count > 0 && base + (count - 1) * stride + n * comp.size > bytes.length) fail(`accessor ${index} runs past its bufferView`);
  for (let i = 0; i < count; i++) {
    for (let k = 0; k < n; k++) {
      const v = comp.read(dv, base + i * stride + k * comp.size);
      values[i * n + k] = norm ? Math.max(v / comp.max, -1) : v;
    }
  }
}

/** Sparse substitution (glTF 2.0, 3.6.2.3): `sparse.count` elements at `indices` replaced by tightly packed `values`. */
async function applySparse(doc: GltfDocument, index: number, acc: Record<string, any>, comp: Component, n: number,
  norm: boolean, values: Float64Array): Promise<void> {
  const fail = (reason: string): never => { throw new GltfError(doc.fileName, `accessor ${index} (sparse): ${reason}`); };
  const sp = acc.sparse;
  const m: number = sp.count;
  const idxComp = COMPONENT[sp.indices?.componentType] ?? fail(`unknown indices componentType ${sp.indices?.componentType}`);
  const idxBytes = await bufferViewBytes(doc, sp.indices.bufferView);
  const valBytes = await bufferViewBytes(doc, sp.values?.bufferView ?? fail('no values'));
  const io = sp.indices.byteOffset ?? 0, vo = sp.values.byteOffset ?? 0;
  if (io + m * idxComp.size > idxBytes.length || vo + m * n * comp.size > valBytes.length) fail('runs past its bufferView');
  const di = new DataView(idxBytes.buffer, idxBytes.byteOffset, idxBytes.byteLength);
  const dv = new DataView(valBytes.buffer, valBytes.byteOffset, valBytes.byteLength);
  for (let e = 0; e < m; e++) {
    const i = idxComp.read(di, io + e * idxComp.size);
    if (!(i < acc.count)) fail(`index ${i} is outside its ${acc.count} elements`);
    for (let k = 0; k < n; k++) {
      const v = comp.read(dv, vo + (e * n + k) * comp.size);
      values[i * n + k] = norm ? Math.max(v / comp.max, -1) : v;
    }
  }
}

function pad4(n: number): number {
  return (4 - (n % 4)) % 4;
}

/** Write a GLB from a JSON object and one BIN chunk (buffer 0 of the JSON, without a uri). */
export function writeGlb(json: GltfJson, bin: Uint8Array | null): Uint8Array {
  const jsonBytes = new TextEncoder().encode(JSON.stringify(json));
  const jsonLen = jsonBytes.length + pad4(jsonBytes.length);
  const binLen = bin ? bin.length + pad4(bin.length) : 0;
  const total = 12 + 8 + jsonLen + (bin ? 8 + binLen : 0);
  const out = new Uint8Array(total);
  const dv = new DataView(out.buffer);
  dv.setUint32(0, GLB_MAGIC, true);
  dv.setUint32(4, 2, true);
  dv.setUint32(8, total, true);
  dv.setUint32(12, jsonLen, true);
  dv.setUint32(16, CHUNK_JSON, true);
  out.set(jsonBytes, 20);
  out.fill(0x20, 20 + jsonBytes.length, 20 + jsonLen); // JSON padding is spaces
  if (bin) {
    const at = 20 + jsonLen;
    dv.setUint32(at, binLen, true);
    dv.setUint32(at + 4, CHUNK_BIN, true);
    out.set(bin, at + 8);
  }
  return out;
}
