/**
 * `importMotion`: any motion file the library reads -> one {@link MotionSource}. The reader is chosen by the
 * file's content (src/source/sniff.ts), never by its name alone; every format then goes through the same
 * mapping and canonicalisation (src/source/finish.ts). FBX is read by the `tdcn-retarget/fbx` entry (it needs
 * three.js), loaded only when an FBX file arrives.
 */
import type { MotionFormat, MotionSource, Units } from '../types.js';
import type { MotionRead, MotionReader, ReadOptions } from './reader.js';
import type { MappingOverride } from '../skeleton/mapping.js';
import { sniffFormat } from './sniff.js';
import { sourceFromRead } from './finish.js';
import { readBvhMotion } from '../io.js';
import { readGltfMotion } from '../gltf/motion.js';
import { readVrmaMotion } from '../vrma/read.js';

/** Thrown for a file that is no motion format the library reads; the message names the file and what it is. */
export class SourceError extends Error {
  readonly fileName: string;
  constructor(fileName: string, message: string) {
    super(`${fileName}: ${message}`);
    this.name = 'SourceError';
    this.fileName = fileName;
  }
}

/** Options of {@link importMotion}. */
export interface ImportMotionOptions {
  /** Named in every error and warning (default `<input>`). */
  fileName?: string;
  /** The animation to read (name or 0-based index) in a file with several (glTF, FBX); the first by default. */
  clip?: string | number;
  /** The file's units (BVH: else detected; FBX and glTF declare theirs, and these rescale from them). */
  units?: Units;
  /** Manual joint mapping (canonical -> file joint name, or null for a virtual joint). */
  map?: MappingOverride;
  /** Largest frame count accepted. */
  maxFrames?: number;
  /** The separate files a .gltf names by relative URI (name -> bytes). */
  resources?: Record<string, Uint8Array>;
  /** Readers to use instead of the built-in ones, by format (e.g. your own FBX reader). */
  readers?: Partial<Record<MotionFormat, MotionReader>>;
}

/** The formats `importMotion` reads, in words (for messages and docs). */
export const READABLE_FORMATS = 'BVH, FBX (binary or ASCII), glTF/GLB with animations, VRM Animation (.vrma), ASF/AMC pairs';

async function fbxReader(fileName: string): Promise<MotionReader> {
  try {
    // A variable specifier keeps bundlers and the type checker from pulling three.js into the core.
    const entry = '../fbx/index.js';
    const mod = (await import(/* @vite-ignore */ entry)) as { readFbxMotion: MotionReader };
    return mod.readFbxMotion;
  } catch (e) {
    throw new SourceError(fileName, `reading FBX needs the three package (npm install three@0.187.0): ${(e as Error).message}`);
  }
}

/**
 * Read a motion file of any supported format.
 * @param bytes the whole file
 * @param options file name, clip, units, mapping, limits, a .gltf's resources
 * @returns the motion on the file's skeleton and on the canonical skeleton, units, warnings, the clips it holds
 * @throws {SourceError} for a file of no readable format (naming what it is); the format's own error
 *   (BvhError, GltfError, FbxError) for a broken file; MappingError for a skeleton that is not a humanoid
 */
export async function importMotion(bytes: Uint8Array, options: ImportMotionOptions = {}): Promise<MotionSource> {
  const fileName = options.fileName ?? '<input>';
  const sniffed = sniffFormat(bytes);
  if (sniffed.format === null) throw new SourceError(fileName, `is ${sniffed.what}, not a motion file (readable: ${READABLE_FORMATS})`);
  const read = await readerFor(sniffed.format, fileName, options)(bytes, readOptions(options, fileName));
  return sourceFromRead(read, { fileName, map: options.map, units: options.units });
}

function readOptions(o: ImportMotionOptions, fileName: string): ReadOptions {
  return { fileName, clip: o.clip, units: o.units, maxFrames: o.maxFrames, resources: o.resources };
}

function readerFor(format: MotionFormat, fileName: string, options: ImportMotionOptions): MotionReader {
  const own = options.readers?.[format];
  if (own) return own;
  switch (format) {
    case 'bvh': return readBvhMotion;
    case 'gltf': return readGltfMotion;
    case 'vrma': return readVrmaMotion;
    case 'fbx': return async (b, o): Promise<MotionRead> => (await fbxReader(fileName))(b, o);
    case 'asf-amc': throw new SourceError(fileName, 'is an ASF/AMC file: read the pair with importAsfAmc(asf, amc)');
  }
}
