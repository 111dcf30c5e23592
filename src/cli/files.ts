/**
 * The command line's files: reading motion, rigs and characters with the size limit, writing outputs
 * atomically, naming the file in every error, and the options the commands share. `main.ts` (the commands)
 * and the batch workers both use them, so no command module imports another.
 */
import {
  accessSync, closeSync, constants, existsSync, fstatSync, openSync, readSync, renameSync, statSync,
  unlinkSync, writeFileSync,
} from 'node:fs';
import { basename, dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { AsfPairError, loadAsfAmc, type AsfPair } from './asf.js';
import {
  AsfError, MAX_BVH_BYTES, decodeBvhBytes, importMotion, JOINT_COUNT, motionPositions, parseBvh, presetRig, rigFromBvh, rigFromGltf,
  sniffFormat, TARGET_PRESETS, type CanonicalRig, type MotionSource, type Units,
} from '../index.js';

export class UsageError extends Error {}

export const UNITS = ['cm', 'm', 'mm', 'inch', 'cmu'];

/** The bundled models, next to the package root (src/cli or dist/cli -> ../../public/models). */
export const MODELS_DIR = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..', 'public', 'models');

/** The bundled default model (non-commercial: see its MODEL_CARD.md). */
export const DEFAULT_MODEL_DIR = join(MODELS_DIR, 'default');

/**
 * The model folder `--model` names: a bundled model's name (`default`, `cmu`: a folder of public/models)
 * or a path to a bundle folder.
 */
export function modelDirOf(spec: string | undefined): string {
  if (spec === undefined) return DEFAULT_MODEL_DIR;
  if (/^[A-Za-z0-9_-]+$/.test(spec) && existsSync(join(MODELS_DIR, spec, 'model.json'))) return join(MODELS_DIR, spec);
  return spec;
}

/** An error that already names the file (printed as is). */
export class FileError extends Error {}

/** The text of a BVH file (UTF-8 or UTF-16), refusing at once a file above {@link MAX_BVH_BYTES}. */
export function readText(path: string): string {
  return decodeBvhBytes(readLimited(path));
}

/** The largest character file (GLB/glTF/VRM with its textures) the CLI reads; a larger one is refused at once. */
export const MAX_CHARACTER_BYTES = 512 * 1024 * 1024;

/**
 * The bytes of a file, refusing at once one above `limit` (default {@link MAX_BVH_BYTES}, the limit of every
 * motion format; `what` names the kind of file in the message).
 */
export function readLimited(path: string, limit = MAX_BVH_BYTES, what = 'one motion file', advice = 'split the clip into shorter files'): Uint8Array {
  let fd: number | undefined;
  try {
    fd = openSync(path, 'r');
    const size = fstatSync(fd).size;
    if (size > limit) {
      throw new FileError(`${path}: the file is ${(size / 2 ** 20).toFixed(0)} MiB, above the limit of ` +
        `${limit / 2 ** 20} MiB for ${what}; ${advice}`);
    }
    const bytes = new Uint8Array(size);
    for (let done = 0; done < size;) {
      const n = readSync(fd, bytes, done, size - done, done);
      if (n === 0) break;
      done += n;
    }
    return bytes;
  } catch (e) {
    if (e instanceof FileError) throw e;
    const err = e as NodeJS.ErrnoException;
    throw new FileError(`${path}: cannot read file (${err.code ?? err.message})`);
  } finally {
    if (fd !== undefined) closeSync(fd);
  }
}

/** Whether two paths name the same file (the same inode once both exist; else the same absolute path). */
export function sameFile(a: string, b: string): boolean {
  try {
    const sa = statSync(a), sb = statSync(b);
    return sa.ino === sb.ino && sa.dev === sb.dev;
  } catch {
    return resolve(a) === resolve(b);
  }
}

/**
 * Check, before any work, that `out` can be written: its folder exists and is writable, it is not a folder,
 * and it is none of `inputs` (the files the user loaded) unless `force`.
 */
export function checkOutput(out: string, inputs: { path: string; what: string }[], force: boolean): void {
  for (const { path, what } of inputs) {
    if (!force && sameFile(out, path)) {
      throw new FileError(`${out}: is the ${what} file; writing would replace it. Choose another -o, or pass --force to overwrite it`);
    }
  }
  const dir = dirname(resolve(out));
  let st;
  try {
    st = statSync(dir);
  } catch {
    throw new FileError(`${out}: the folder ${dir} does not exist; create it first or choose another -o`);
  }
  if (!st.isDirectory()) throw new FileError(`${out}: ${dir} is not a folder; choose another -o`);
  try {
    accessSync(dir, constants.W_OK);
  } catch {
    throw new FileError(`${out}: the folder ${dir} is not writable; choose another -o`);
  }
  try {
    if (statSync(out).isDirectory()) throw new FileError(`${out}: is a folder; give a file name with -o`);
  } catch (e) {
    if (e instanceof FileError) throw e; // else: it does not exist yet, fine
  }
}

/**
 * Write `text` to `path` atomically: into a temporary file in the same folder, then renamed over `path`, so an
 * interrupted or failed write (disk full, a file-size limit) leaves an existing `path` as it was.
 */
export function writeAtomic(path: string, text: string | Uint8Array): void {
  const tmp = join(dirname(resolve(path)), `.${basename(path)}.${process.pid}.${Date.now().toString(36)}.tmp`);
  try {
    writeFileSync(tmp, text, { flag: 'wx' });
    renameSync(tmp, path);
  } catch (e) {
    try { unlinkSync(tmp); } catch { /* never created */ }
    const err = e as NodeJS.ErrnoException;
    throw new FileError(`${path}: could not write (${err.code ?? err.message}); the file was left as it was`);
  }
}

/** Run `fn`; an error from it that does not name `file` gets it in front (so every line names its file). */
export function about<T>(file: string, fn: () => T): T {
  try {
    return fn();
  } catch (e) {
    throw named(file, e);
  }
}

export function named(file: string, e: unknown): unknown {
  if (e instanceof FileError || !(e instanceof Error) || e.message.includes(file)) return e;
  const err = new FileError(`${file}: ${e.message}`);
  return err;
}

/** A skinned glTF character file (.glb, .gltf, .vrm). */
export const CHARACTER_FILE = /\.(glb|gltf|vrm)$/i;

/** A motion file whose skeleton can be a target (written as BVH on its joints). */
export const MOTION_FILE = /\.(bvh|fbx|vrma)$/i;

/** The bytes of a character file or one of its resources, refusing at once one above {@link MAX_CHARACTER_BYTES}. */
export function readBytes(path: string): Uint8Array {
  return readLimited(path, MAX_CHARACTER_BYTES, 'a character file', 'reduce its textures or mesh');
}

/** A character file and, for a .gltf, the separate files its buffers and images name (read next to it). */
export function readCharacter(path: string): { bytes: Uint8Array; resources: Record<string, Uint8Array> } {
  const bytes = readBytes(path);
  return { bytes, resources: /\.gltf$/i.test(path) ? gltfResources(path, bytes) : {} };
}

/** The separate files a .gltf JSON names by relative URI, read from its folder (missing ones are named by the reader). */
export function gltfResources(path: string, bytes: Uint8Array): Record<string, Uint8Array> {
  const resources: Record<string, Uint8Array> = {};
  let json: { buffers?: { uri?: string }[]; images?: { uri?: string }[] };
  try { json = JSON.parse(new TextDecoder().decode(bytes)); } catch { return resources; } // the reader names the error
  for (const item of [...(json.buffers ?? []), ...(json.images ?? [])]) {
    if (!item.uri || item.uri.startsWith('data:')) continue;
    const rel = decodeURIComponent(item.uri);
    try { resources[rel] = readBytes(join(dirname(path), rel)); } catch (e) {
      if (e instanceof FileError && !/cannot read file/.test(e.message)) throw e; // too large: say so
      /* missing or unreadable: the reader names the missing file */
    }
  }
  return resources;
}

export async function loadCharacter(path: string, mappingOverride?: Record<string, string | null>) {
  const { bytes, resources } = readCharacter(path);
  const rig = await rigFromGltf(bytes, { fileName: path, resources, mappingOverride });
  return { bytes, resources, rig };
}

export function unitsOption(v: unknown, flag = '--units'): Units | undefined {
  if (v === undefined) return undefined;
  if (typeof v !== 'string' || !UNITS.includes(v)) throw new UsageError(`${flag} must be one of ${UNITS.join(', ')}`);
  return v as Units;
}

export function mapOption(v: unknown, flag = '--map'): Record<string, string | null> | undefined {
  if (!Array.isArray(v) || v.length === 0) return undefined;
  const out: Record<string, string | null> = {};
  for (const item of v as string[]) {
    const i = item.indexOf('=');
    if (i <= 0) throw new UsageError(`${flag} expects Canonical=FileJoint (or Canonical= for virtual), got '${item}'`);
    out[item.slice(0, i)] = item.slice(i + 1) || null;
  }
  return out;
}

/**
 * Read a source of any format (chosen by content); a .gltf's separate files are read next to it; an ASF/AMC
 * pair's other half comes from `pair` (`--asf`/`--amc`, see src/cli/asf.ts).
 */
export async function load(path: string, units?: Units, map?: Record<string, string | null>, clip?: string, pair?: AsfPair): Promise<MotionSource> {
  const bytes = readLimited(path);
  const resources = /\.gltf$/i.test(path) ? gltfResources(path, bytes) : undefined;
  const clipSpec = clip === undefined ? undefined : /^\d+$/.test(clip) ? Number(clip) : clip;
  try {
    if (pair?.asf !== undefined || pair?.amc !== undefined || sniffFormat(bytes).format === 'asf-amc') {
      const note = (line: string) => process.stderr.write(`tdcn-retarget: ${line}\n`);
      return await loadAsfAmc(path, bytes, pair ?? {}, readLimited, note, units, map)
        .catch((e) => { throw e instanceof AsfError || e instanceof AsfPairError ? new FileError(e.message) : e; });
    }
    return await importMotion(bytes, { fileName: path, units, map, clip: clipSpec, resources });
  } catch (e) {
    throw named(path, e);
  }
}

/** World positions `[F, J, 3]` of the J canonical joints: the file's own joints where mapped, canonical FK for virtual ones. */
export function canonicalJointPositions(imp: MotionSource): Float32Array {
  const J = JOINT_COUNT;
  const { clip, rig, fileMotion } = imp;
  const F = clip.frameCount;
  const nJ = fileMotion.skeleton.names.length;
  const fileFk = motionPositions(fileMotion);
  const canonFk = motionPositions(clip); // a canonical clip has no per-joint translations
  const out = new Float32Array(F * J * 3);
  for (let f = 0; f < F; f++) {
    for (let c = 0; c < J; c++) {
      const fj = rig.fileJoint[c];
      const src = fj >= 0 ? fileFk.subarray((f * nJ + fj) * 3, (f * nJ + fj) * 3 + 3) : canonFk.subarray((f * J + c) * 3, (f * J + c) * 3 + 3);
      out.set(src, (f * J + c) * 3);
    }
  }
  return out;
}

export const round = (x: number, d = 4) => Math.round(x * 10 ** d) / 10 ** d;

export function nested(a: Float32Array, frames: number, joints: number): number[][][] {
  const out: number[][][] = [];
  for (let f = 0; f < frames; f++) {
    const row: number[][] = [];
    for (let j = 0; j < joints; j++) {
      const o = (f * joints + j) * 3;
      row.push([round(a[o]), round(a[o + 1]), round(a[o + 2])]);
    }
    out.push(row);
  }
  return out;
}

export interface Target {
  rig: CanonicalRig;
  /** The character file (and a .gltf's separate files) when the target is a character. */
  character?: { bytes: Uint8Array; resources: Record<string, Uint8Array> };
  /** The reader's warnings for a BVH target. */
  warnings: string[];
}

/** Whether `--target` names a preset (else a .bvh or character file). */
export function isPreset(spec: string): boolean {
  return TARGET_PRESETS.some((p) => p.name === spec);
}

export async function targetRig(spec: string, units?: Units, mappingOverride?: Record<string, string | null>): Promise<Target> {
  if (isPreset(spec)) return { rig: presetRig(spec), warnings: [] };
  if (CHARACTER_FILE.test(spec)) {
    const { bytes, resources, rig } = await loadCharacter(spec, mappingOverride);
    return { rig, character: { bytes, resources }, warnings: rig.character?.warnings ?? [] };
  }
  if (!/\.bvh$/i.test(spec)) {
    // Another motion file (FBX, VRMA): its skeleton is the target, written as BVH on its joints.
    const src = await load(spec, units, mappingOverride);
    return { rig: src.rig, warnings: src.warnings };
  }
  const text = readText(spec);
  return about(spec, () => {
    const bvh = parseBvh(text, { fileName: spec });
    return { rig: rigFromBvh(bvh, { fileName: spec, units, mappingOverride }), warnings: bvh.warnings ?? [] };
  });
}

/** The canonical clip file of a source (docs/ARCHITECTURE.md, "The canonical clip file"), as JSON text. */
export function canonicalClipJson(path: string, imp: MotionSource): string {
  const { clip, rig } = imp;
  const offsets = Array.from(clip.skeleton.offsets);
  offsets[0] = offsets[1] = offsets[2] = 0;
  return JSON.stringify({
    file: path, fps: clip.fps, frames: clip.frameCount, units: imp.units, scale: imp.scale,
    report: rig.report, joints: clip.skeleton.names, parents: Array.from(clip.skeleton.parents), offsets,
    rotations: Array.from(clip.rotations), root: Array.from(clip.rootPositions),
    filePositions: Array.from(canonicalJointPositions(imp)),
  });
}
