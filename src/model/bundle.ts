/**
 * The model bundle: `model.onnx` plus its metadata `model.json` (docs/ARCHITECTURE.md, "model.json").
 *
 * `loadBundle` reads a bundle from a directory URL (browser, or http(s) under Node), a filesystem path
 * (Node), or from bytes already in memory, and validates the metadata against the canonical skeleton and
 * the feature contract. Every validation error names the offending field.
 */
import { CANONICAL_JOINTS, CANONICAL_PARENTS, HEIGHT_JOINTS, INPUT_BLOCKS, OUTPUT_BLOCKS, type FeatureBlock } from '../contract.js';

export type { FeatureBlock } from '../contract.js';

/** The root length scales a model may use (model.json `rootNormalisation`). */
export type RootNormalisation = 'hip' | 'height';
/** Accepted values of `rootNormalisation`. */
export const ROOT_NORMALISATIONS: readonly RootNormalisation[] = ['hip', 'height'];

/** One training file and its licence. */
export interface TrainingDataEntry {
  file: string;
  sha256: string;
  licence: string;
  [key: string]: unknown;
}

/** The contents of `model.json` (format version 1). */
export interface ModelMeta {
  format: 'tdcn-retarget-model';
  formatVersion: 1;
  name: string;
  /** Canonical joint names `[J]` (must equal canonical.json's). */
  joints: string[];
  /** Parent indices `[J]` (must equal canonical.json's). */
  parents: number[];
  /** Frame rate the model runs at. */
  fps: number;
  /** Receptive field in frames, `padLeft + padRight + 1`. */
  receptiveField: number;
  /**
   * Context frames per side for a centred model (`padLeft`, which equals `padRight`); for a causal model it is
   * `padLeft`, kept for readers of format 1 from before `padLeft`/`padRight`.
   */
  pad: number;
  /** Context frames the graph consumes before each output frame (model.json `padLeft`; `pad` when absent). */
  padLeft: number;
  /**
   * Context frames the graph consumes after each output frame, i.e. the future one output frame needs (model.json
   * `padRight`; `pad` when absent; 0 for a causal model).
   */
  padRight: number;
  /** True for a causal model: output t sees only input frames <= t (`padRight` is 0). Default false. */
  causal: boolean;
  /** The streaming step graph, when the bundle has one (docs/ARCHITECTURE.md, "Streaming"). */
  stream?: StreamMeta;
  /**
   * A self-referenced graph (docs/ARCHITECTURE.md, "Self reference"): it takes a second input, `onnx.referenceInput`
   * `[N, 66]`, the reference target's canonical offsets in cm (features.ts `referenceOffsets`), and outputs
   * `copy + D(x) - D(x_ref)`: the copy, exactly, onto a target of the source's proportions. Default false.
   */
  selfReference: boolean;
  /** Per-frame input channels in order: p (3J), q (4J), r (3), s (3J). */
  inputBlocks: FeatureBlock[];
  /** Per-frame output channels in order: q (4J), r (3). */
  outputBlocks: FeatureBlock[];
  /**
   * The length L the root channels r are measured in, in and out: `'hip'` the rest hip height (models from
   * issue 11 on), `'height'` the body height H (the paper; the default when model.json has no such field).
   */
  rootNormalisation: RootNormalisation;
  /**
   * Input normalisation `(x - mean) / std`, each `[F_in]`, then, where `clip` is given, the channels of the
   * named input blocks are clamped to `[-clip.limit, clip.limit]` (docs/ARCHITECTURE.md, "Network features").
   * `stdFloor` records how the stds were floored at export (informative; `std` already holds the result).
   */
  normalisation: {
    mean: number[];
    std: number[];
    clip?: { limit: number; blocks: string[] };
    stdFloor?: { fraction: number; of: string };
  };
  height: { joints: string[]; definition: string };
  onnx: {
    file: string;
    input: string;
    output: string;
    inputLayout: 'NTC';
    outputLayout: 'NTC';
    opset: number;
    /** Optional sha256 (hex) of the ONNX file; checked when present and WebCrypto is available. */
    sha256?: string;
    /** The second input of a self-referenced graph (`selfReference`), `[N, 66]` cm. */
    referenceInput?: string;
  };
  training: {
    data: TrainingDataEntry[];
    config?: Record<string, unknown>;
    steps?: number;
    codeVersion?: string;
    [key: string]: unknown;
  };
  metrics?: Record<string, unknown>;
  [key: string]: unknown;
}

/** One state tensor of the streaming step graph: fed as `input`, read back after each frame as `output`. */
export interface StreamState {
  input: string;
  output: string;
  /**
   * `[B, frames, channels]`, all positive; B is 1, or 2 for a self-referenced model (the frame and its reference
   * run as one batch).
   */
  shape: number[];
}

/** model.json `stream`: the step graph `model-stream.onnx` (one frame in, one frame out, with state). */
export interface StreamMeta {
  file: string;
  /** One normalised input frame `[1, 1, C_in]`. */
  input: string;
  /** One output frame `[1, 1, C_out]`, centred `delay` frames before the newest input. */
  output: string;
  states: StreamState[];
  /** Frames between the newest input and the output frame: `padRight`. */
  delay: number;
  /** A self-referenced step graph's second input `[1, 66]` cm (the same every frame). */
  referenceInput?: string;
  opset?: number;
  sha256?: string;
  [key: string]: unknown;
}

/** A loaded, validated model bundle. */
export interface ModelBundle {
  meta: ModelMeta;
  /** The ONNX file's bytes. */
  onnx: Uint8Array;
  /** Normalisation mean `[F_in]`. */
  mean: Float32Array;
  /** Normalisation std `[F_in]` (all > 0). */
  std: Float32Array;
  /** Largest |normalised input| per channel `[F_in]` (Infinity where the bundle clips nothing). */
  clip: Float32Array;
  /** Number of input channels per frame (223 for 22 joints). */
  inputChannels: number;
  /** Number of output channels per frame (91 for 22 joints). */
  outputChannels: number;
  /** Where the ONNX file was read from (`<dir>/model.onnx`, or its name for a bundle given as bytes), for messages. */
  onnxLocation: string;
  /** The step graph's bytes (model.json `stream.file`), when loaded with `{ stream: true }` and the bundle has one. */
  streamOnnx?: Uint8Array;
  /** Where the step graph was read from, for messages. */
  streamLocation?: string;
}

/** Options of {@link loadBundle}. */
export interface LoadBundleOptions {
  /**
   * Also read the streaming step graph named by model.json `stream` (for `createStreamRetargeter`); default
   * false, so pages and batch tools do not fetch it. A bundle without `stream` loads as before.
   */
  stream?: boolean;
}

/** Thrown when model.json does not follow the schema; the message names the field. */
export class BundleError extends Error {
  /** The offending field path, e.g. `normalisation.std[12]`. */
  readonly field: string | undefined;
  constructor(message: string, field?: string) {
    super(message);
    this.name = 'BundleError';
    this.field = field;
  }
}

/** Where a bundle comes from: a directory URL/path, or the parsed (or raw) model.json with the ONNX bytes. */
export type BundleSource = string | { json: unknown; onnx: Uint8Array | ArrayBuffer; streamOnnx?: Uint8Array | ArrayBuffer };

const isObject = (v: unknown): v is Record<string, unknown> =>
  typeof v === 'object' && v !== null && !Array.isArray(v);

function fail(field: string, what: string): never {
  throw new BundleError(`model.json: field "${field}" ${what}`, field);
}

function get(obj: Record<string, unknown>, key: string, path: string): unknown {
  if (!(key in obj) || obj[key] === undefined) fail(path, 'is missing');
  return obj[key];
}

function str(obj: Record<string, unknown>, key: string, path = key): string {
  const v = get(obj, key, path);
  if (typeof v !== 'string' || v.length === 0) fail(path, 'must be a non-empty string');
  return v;
}

function int(obj: Record<string, unknown>, key: string, path: string, min: number): number {
  const v = get(obj, key, path);
  if (typeof v !== 'number' || !Number.isInteger(v) || v < min) {
    fail(path, min === 0 ? 'must be a non-negative integer' : `must be an integer >= ${min}`);
  }
  return v;
}

function obj(parent: Record<string, unknown>, key: string, path = key): Record<string, unknown> {
  const v = get(parent, key, path);
  if (!isObject(v)) fail(path, 'must be an object');
  return v;
}

function numberArray(parent: Record<string, unknown>, key: string, path: string, length: number): number[] {
  const v = get(parent, key, path);
  if (!Array.isArray(v)) fail(path, 'must be an array of numbers');
  if (v.length !== length) {
    fail(path, `must have ${length} entries (the sum of the inputBlocks sizes), got ${v.length}`);
  }
  for (let i = 0; i < v.length; i++) {
    if (typeof v[i] !== 'number' || !Number.isFinite(v[i])) fail(`${path}[${i}]`, 'must be a finite number');
  }
  return v as number[];
}

function blocks(
  parent: Record<string, unknown>, key: string, expected: readonly FeatureBlock[],
): FeatureBlock[] {
  const v = get(parent, key, key);
  if (!Array.isArray(v)) fail(key, 'must be an array of {name, size}');
  const names = expected.map((b) => b.name).join(', ');
  if (v.length !== expected.length) {
    fail(key, `must list ${expected.length} blocks (${names}), got ${v.length}`);
  }
  return v.map((b, i) => {
    const path = `${key}[${i}]`;
    if (!isObject(b)) fail(path, 'must be an object {name, size}');
    const name = str(b, 'name', `${path}.name`);
    const size = int(b, 'size', `${path}.size`, 1);
    if (name !== expected[i].name) fail(`${path}.name`, `must be "${expected[i].name}" (blocks in order ${names}), got "${name}"`);
    if (size !== expected[i].size) {
      fail(`${path}.size`, `must be ${expected[i].size} for block "${name}" with ${CANONICAL_JOINTS.length} joints, got ${size}`);
    }
    return { name, size };
  });
}

function sameList(a: readonly unknown[], b: readonly unknown[]): boolean {
  return a.length === b.length && a.every((v, i) => v === b[i]);
}

function relativeFile(file: string, path: string): void {
  if (/^[a-z][a-z0-9+.-]*:/i.test(file) || file.startsWith('/') || file.split(/[\\/]/).includes('..')) {
    fail(path, `must be a file name relative to the bundle directory, got "${file}"`);
  }
}

function validateStream(v: unknown, padRight: number, selfReference: boolean): void {
  if (!isObject(v)) fail('stream', 'must be an object {file, input, output, states, delay}');
  relativeFile(str(v, 'file', 'stream.file'), 'stream.file');
  str(v, 'input', 'stream.input');
  str(v, 'output', 'stream.output');
  const delay = int(v, 'delay', 'stream.delay', 0);
  if (delay !== padRight) fail('stream.delay', `must equal padRight (${padRight}), got ${delay}`);
  const states = get(v, 'states', 'stream.states');
  if (!Array.isArray(states)) fail('stream.states', 'must be an array of {input, output, shape}');
  states.forEach((st, i) => {
    const path = `stream.states[${i}]`;
    if (!isObject(st)) fail(path, 'must be an object {input, output, shape}');
    str(st, 'input', `${path}.input`);
    str(st, 'output', `${path}.output`);
    const shape = get(st, 'shape', `${path}.shape`);
    const batch = selfReference ? 2 : 1;
    if (!Array.isArray(shape) || shape.length !== 3 || shape.some((d) => !Number.isInteger(d) || d < 1) || shape[0] !== batch) {
      fail(`${path}.shape`, `must be [${batch}, a, b] with positive integers${selfReference ? ' (a self-referenced step graph carries both passes)' : ''}`);
    }
  });
  if (selfReference) str(v, 'referenceInput', 'stream.referenceInput');
  else if (v.referenceInput !== undefined) fail('stream.referenceInput', 'is only for a self-referenced model ("selfReference": true)');
  if (v.sha256 !== undefined && (typeof v.sha256 !== 'string' || !/^[0-9a-f]{64}$/i.test(v.sha256))) {
    fail('stream.sha256', 'must be 64 hex digits when given');
  }
}

/**
 * Validate parsed model.json against format version 1 and the canonical skeleton.
 * @param json the parsed model.json (or its text).
 * @returns the metadata, typed.
 * @throws BundleError naming the field, e.g. `model.json: field "pad" must be a non-negative integer`.
 */
export function validateMeta(json: unknown): ModelMeta {
  if (typeof json === 'string') {
    try {
      json = JSON.parse(json);
    } catch (e) {
      throw new BundleError(`model.json: not valid JSON (${(e as Error).message})`);
    }
  }
  if (!isObject(json)) throw new BundleError('model.json: must be a JSON object');
  const m = json;
  if (get(m, 'format', 'format') !== 'tdcn-retarget-model') fail('format', 'must be "tdcn-retarget-model"');
  const version = get(m, 'formatVersion', 'formatVersion');
  if (version !== 1) {
    fail('formatVersion', `must be 1 (this library reads format version 1), got ${JSON.stringify(version)}`);
  }
  str(m, 'name');

  const joints = get(m, 'joints', 'joints');
  if (!Array.isArray(joints) || !sameList(joints, CANONICAL_JOINTS)) {
    fail('joints', `must equal the canonical joints of canonical.json (${CANONICAL_JOINTS.join(', ')})`);
  }
  const parents = get(m, 'parents', 'parents');
  if (!Array.isArray(parents) || !sameList(parents, [...CANONICAL_PARENTS])) {
    fail('parents', `must equal the canonical parents of canonical.json ([${CANONICAL_PARENTS.join(',')}])`);
  }

  const fps = get(m, 'fps', 'fps');
  if (typeof fps !== 'number' || !Number.isFinite(fps) || fps <= 0) fail('fps', 'must be a positive number');
  const pad = int(m, 'pad', 'pad', 0);
  const rf = int(m, 'receptiveField', 'receptiveField', 1);
  // padLeft/padRight (exports from issue 18 on): both or neither; without them the model is centred, pad each side.
  const hasL = m.padLeft !== undefined, hasR = m.padRight !== undefined;
  if (hasL !== hasR) fail(hasL ? 'padRight' : 'padLeft', `is missing (model.json gives ${hasL ? 'padLeft' : 'padRight'}; give both or neither)`);
  const padLeft = hasL ? int(m, 'padLeft', 'padLeft', 0) : pad;
  const padRight = hasR ? int(m, 'padRight', 'padRight', 0) : pad;
  if (m.causal !== undefined && typeof m.causal !== 'boolean') fail('causal', 'must be true or false');
  const causal = m.causal === true;
  if (causal && padRight !== 0) fail('padRight', `must be 0 for a causal model ("causal": true), got ${padRight}`);
  if (rf !== padLeft + padRight + 1) {
    fail('receptiveField', hasL ? `must equal padLeft + padRight + 1 = ${padLeft + padRight + 1}, got ${rf}`
      : `must equal 2 * pad + 1 = ${2 * pad + 1}, got ${rf}`);
  }
  if (hasL && pad !== padLeft) fail('pad', `must equal padLeft (${padLeft}), got ${pad}`);

  const inputBlocks = blocks(m, 'inputBlocks', INPUT_BLOCKS);
  const outputBlocks = blocks(m, 'outputBlocks', OUTPUT_BLOCKS);
  const fIn = inputBlocks.reduce((a, b) => a + b.size, 0);

  const rn = m.rootNormalisation === undefined ? 'height' : m.rootNormalisation;
  if (typeof rn !== 'string' || !(ROOT_NORMALISATIONS as readonly string[]).includes(rn)) {
    fail('rootNormalisation', `must be one of ${ROOT_NORMALISATIONS.map((v) => `"${v}"`).join(', ')}, got ${JSON.stringify(rn)}`);
  }

  const norm = obj(m, 'normalisation');
  numberArray(norm, 'mean', 'normalisation.mean', fIn);
  const std = numberArray(norm, 'std', 'normalisation.std', fIn);
  std.forEach((s, i) => {
    if (!(s > 0)) fail(`normalisation.std[${i}]`, `must be > 0 (store 1 for constant channels), got ${s}`);
  });
  if (norm.clip !== undefined) {
    if (!isObject(norm.clip)) fail('normalisation.clip', 'must be an object {limit, blocks}');
    const limit = get(norm.clip, 'limit', 'normalisation.clip.limit');
    if (typeof limit !== 'number' || !Number.isFinite(limit) || limit <= 0) fail('normalisation.clip.limit', 'must be a positive number');
    const names = get(norm.clip, 'blocks', 'normalisation.clip.blocks');
    const known = inputBlocks.map((b) => b.name);
    if (!Array.isArray(names) || names.some((n) => typeof n !== 'string' || !known.includes(n))) {
      fail('normalisation.clip.blocks', `must be a list of input block names (${known.join(', ')})`);
    }
  }

  const h = obj(m, 'height');
  const hj = get(h, 'joints', 'height.joints');
  if (!Array.isArray(hj) || !sameList(hj, HEIGHT_JOINTS)) {
    fail('height.joints', `must equal canonical.json's heightJoints (${HEIGHT_JOINTS.join(', ')})`);
  }
  str(h, 'definition', 'height.definition');

  const o = obj(m, 'onnx');
  relativeFile(str(o, 'file', 'onnx.file'), 'onnx.file');
  str(o, 'input', 'onnx.input');
  str(o, 'output', 'onnx.output');
  if (get(o, 'inputLayout', 'onnx.inputLayout') !== 'NTC') fail('onnx.inputLayout', 'must be "NTC"');
  if (get(o, 'outputLayout', 'onnx.outputLayout') !== 'NTC') fail('onnx.outputLayout', 'must be "NTC"');
  int(o, 'opset', 'onnx.opset', 1);
  if (o.sha256 !== undefined && (typeof o.sha256 !== 'string' || !/^[0-9a-f]{64}$/i.test(o.sha256))) {
    fail('onnx.sha256', 'must be 64 hex digits when given');
  }
  if (m.selfReference !== undefined && typeof m.selfReference !== 'boolean') fail('selfReference', 'must be true or false');
  const selfReference = m.selfReference === true;
  if (selfReference) {
    const ref = str(o, 'referenceInput', 'onnx.referenceInput');
    if (ref === o.input) fail('onnx.referenceInput', `must differ from onnx.input ("${ref}")`);
  } else if (o.referenceInput !== undefined) {
    fail('onnx.referenceInput', 'is only for a self-referenced model ("selfReference": true)');
  }

  const t = obj(m, 'training');
  const data = get(t, 'data', 'training.data');
  if (!Array.isArray(data)) fail('training.data', 'must be an array of {file, sha256, licence}');
  data.forEach((d, i) => {
    const path = `training.data[${i}]`;
    if (!isObject(d)) fail(path, 'must be an object {file, sha256, licence}');
    str(d, 'file', `${path}.file`);
    str(d, 'sha256', `${path}.sha256`);
    str(d, 'licence', `${path}.licence`);
  });
  if (t.config !== undefined && !isObject(t.config)) fail('training.config', 'must be an object');
  if (t.steps !== undefined && (typeof t.steps !== 'number' || !Number.isInteger(t.steps) || t.steps < 0)) {
    fail('training.steps', 'must be a non-negative integer');
  }
  if (t.codeVersion !== undefined && typeof t.codeVersion !== 'string') fail('training.codeVersion', 'must be a string');
  if (m.metrics !== undefined && !isObject(m.metrics)) fail('metrics', 'must be an object');
  if (m.stream !== undefined) validateStream(m.stream, padRight, selfReference);

  return { ...m, rootNormalisation: rn, padLeft, padRight, causal, selfReference } as unknown as ModelMeta;
}

/** True under Node.js (not in a browser or a worker). */
export function isNode(): boolean {
  return typeof process !== 'undefined' && typeof process.versions?.node === 'string';
}

/** Import a Node built-in without letting bundlers try to resolve it for the browser. */
async function nodeImport<T>(name: string): Promise<T> {
  return (await import(/* @vite-ignore */ name)) as T;
}

function joinUrl(dir: string, file: string): string {
  return dir.endsWith('/') ? dir + file : `${dir}/${file}`;
}

async function fetchOk(url: string): Promise<Response> {
  let res: Response;
  try {
    res = await fetch(url);
  } catch (e) {
    throw new Error(`loadBundle: could not fetch ${url}: ${(e as Error).message}`);
  }
  if (!res.ok) throw new Error(`loadBundle: ${url}: HTTP ${res.status} ${res.statusText}`);
  return res;
}

interface RawBundle { json: unknown; onnx: Uint8Array; onnxLocation: string; streamOnnx?: Uint8Array; streamLocation?: string }

/** The step graph's bytes when asked for and model.json names one. */
async function readStream(meta: ModelMeta, want: boolean, read: (file: string) => Promise<{ bytes: Uint8Array; location: string }>):
Promise<{ streamOnnx?: Uint8Array; streamLocation?: string }> {
  if (!want || !meta.stream) return {};
  const { bytes, location } = await read(meta.stream.file);
  return { streamOnnx: bytes, streamLocation: location };
}

async function readFromUrl(dir: string, stream: boolean): Promise<RawBundle> {
  const jsonUrl = joinUrl(dir, 'model.json');
  const text = await (await fetchOk(jsonUrl)).text();
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (e) {
    throw new BundleError(`model.json (${jsonUrl}): not valid JSON (${(e as Error).message})`);
  }
  const meta = validateMeta(json);
  const onnxLocation = joinUrl(dir, meta.onnx.file);
  const onnx = new Uint8Array(await (await fetchOk(onnxLocation)).arrayBuffer());
  const extra = await readStream(meta, stream, async (file) => {
    const location = joinUrl(dir, file);
    return { bytes: new Uint8Array(await (await fetchOk(location)).arrayBuffer()), location };
  });
  return { json, onnx, onnxLocation, ...extra };
}

async function readFromFs(dir: string, stream: boolean): Promise<RawBundle> {
  const fs = await nodeImport<typeof import('node:fs/promises')>('node:fs/promises');
  const path = await nodeImport<typeof import('node:path')>('node:path');
  if (dir.startsWith('file:')) {
    const url = await nodeImport<typeof import('node:url')>('node:url');
    dir = url.fileURLToPath(dir);
  }
  const jsonPath = path.join(dir, 'model.json');
  let text: string;
  try {
    text = await fs.readFile(jsonPath, 'utf8');
  } catch (e) {
    throw new Error(`loadBundle: cannot read ${jsonPath}: ${(e as Error).message}`);
  }
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (e) {
    throw new BundleError(`model.json (${jsonPath}): not valid JSON (${(e as Error).message})`);
  }
  const meta = validateMeta(json);
  const onnxPath = path.join(dir, meta.onnx.file);
  let buf: Uint8Array;
  try {
    buf = await fs.readFile(onnxPath);
  } catch (e) {
    throw new Error(`loadBundle: cannot read ${onnxPath}: ${(e as Error).message}`);
  }
  const extra = await readStream(meta, stream, async (file) => {
    const location = path.join(dir, file);
    let b: Uint8Array;
    try {
      b = await fs.readFile(location);
    } catch (e) {
      throw new Error(`loadBundle: cannot read ${location} (model.json "stream.file"): ${(e as Error).message}`);
    }
    return { bytes: new Uint8Array(b.buffer, b.byteOffset, b.byteLength), location };
  });
  // A plain Uint8Array view (not a Node Buffer) over exactly the file's bytes.
  return { json, onnx: new Uint8Array(buf.buffer, buf.byteOffset, buf.byteLength), onnxLocation: onnxPath, ...extra };
}

async function sha256Hex(bytes: Uint8Array): Promise<string | null> {
  const subtle = globalThis.crypto?.subtle;
  if (!subtle) return null; // insecure browser context: skip the check
  const copy = new Uint8Array(bytes); // digest needs an ArrayBuffer-backed view
  const digest = new Uint8Array(await subtle.digest('SHA-256', copy));
  return Array.from(digest, (b) => b.toString(16).padStart(2, '0')).join('');
}

/**
 * Per-channel clip limits `[F_in]` of a model.json's normalisation: `clip.limit` on the channels of the
 * clipped blocks, Infinity elsewhere (all Infinity without `clip`). Python: training/normalisation.py
 * `clip_limits`.
 */
export function clipLimits(meta: Pick<ModelMeta, 'inputBlocks' | 'normalisation'>): Float32Array {
  const out = new Float32Array(meta.inputBlocks.reduce((a, b) => a + b.size, 0)).fill(Infinity);
  const clip = meta.normalisation.clip;
  if (!clip) return out;
  let start = 0;
  for (const b of meta.inputBlocks) {
    if (clip.blocks.includes(b.name)) out.fill(clip.limit, start, start + b.size);
    start += b.size;
  }
  return out;
}

/**
 * Load and validate a model bundle.
 *
 * @param source
 *  - a string: a directory holding `model.json` and the ONNX file it names. In the browser it is a URL
 *    (absolute or relative to the page) fetched with `fetch`; under Node an `http(s):` URL is fetched and
 *    anything else (a path or a `file:` URL) is read from the filesystem;
 *  - or `{ json, onnx }`: the model.json contents (parsed object or text) and the ONNX bytes.
 * @returns the validated bundle with the normalisation as `Float32Array`s.
 * @throws BundleError for schema problems (naming the field), Error for I/O problems.
 */
export async function loadBundle(source: BundleSource, options: LoadBundleOptions = {}): Promise<ModelBundle> {
  let raw: { json: unknown; onnx: Uint8Array; onnxLocation?: string; streamOnnx?: Uint8Array; streamLocation?: string };
  const wantStream = options.stream === true;
  if (typeof source === 'string') {
    const isHttp = /^https?:\/\//i.test(source);
    raw = isNode() && !isHttp ? await readFromFs(source, wantStream) : await readFromUrl(source, wantStream);
  } else if (isObject(source) && 'json' in source && 'onnx' in source) {
    const bytes = source.onnx instanceof Uint8Array ? source.onnx
      : source.onnx instanceof ArrayBuffer ? new Uint8Array(source.onnx) : null;
    if (!bytes) throw new TypeError('loadBundle: "onnx" must be a Uint8Array or ArrayBuffer');
    const sb = source.streamOnnx;
    const streamBytes = sb === undefined ? undefined : sb instanceof Uint8Array ? sb : sb instanceof ArrayBuffer ? new Uint8Array(sb) : null;
    if (streamBytes === null) throw new TypeError('loadBundle: "streamOnnx" must be a Uint8Array or ArrayBuffer');
    raw = { json: source.json, onnx: bytes, streamOnnx: wantStream ? streamBytes : undefined };
  } else {
    throw new TypeError('loadBundle: source must be a directory URL/path or { json, onnx }');
  }
  const meta = validateMeta(raw.json);
  const onnxLocation = raw.onnxLocation ?? meta.onnx.file;
  if (raw.onnx.byteLength === 0) {
    throw new BundleError(`${onnxLocation}: the ONNX file is empty; copy the model bundle again`, 'onnx.file');
  }
  if (meta.onnx.sha256) {
    const got = await sha256Hex(raw.onnx);
    if (got !== null && got !== meta.onnx.sha256.toLowerCase()) {
      throw new BundleError(
        `${onnxLocation}: the file does not match model.json's "onnx.sha256" (expected ${meta.onnx.sha256}, ` +
        `got ${got}): it is damaged or from another model; copy the bundle's model.onnx and model.json together`,
        'onnx.sha256',
      );
    }
  }
  let streamOnnx: Uint8Array | undefined, streamLocation: string | undefined;
  if (raw.streamOnnx && meta.stream) {
    streamOnnx = raw.streamOnnx;
    streamLocation = raw.streamLocation ?? meta.stream.file;
    if (meta.stream.sha256) {
      const got = await sha256Hex(streamOnnx);
      if (got !== null && got !== meta.stream.sha256.toLowerCase()) {
        throw new BundleError(`${streamLocation}: the file does not match model.json's "stream.sha256" (expected ${meta.stream.sha256}, ` +
          `got ${got}): it is damaged or from another model; copy the bundle again or run python -m training export-stream`, 'stream.sha256');
      }
    }
  }
  const inputChannels = meta.inputBlocks.reduce((a, b) => a + b.size, 0);
  const outputChannels = meta.outputBlocks.reduce((a, b) => a + b.size, 0);
  return {
    meta,
    onnx: raw.onnx,
    mean: Float32Array.from(meta.normalisation.mean),
    std: Float32Array.from(meta.normalisation.std),
    clip: clipLimits(meta),
    inputChannels,
    outputChannels,
    onnxLocation,
    ...(streamOnnx ? { streamOnnx, streamLocation } : {}),
  };
}
