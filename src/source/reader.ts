/**
 * The contract between a format reader and {@link importMotion}: a reader turns a file's bytes into the
 * motion on the file's own skeleton, in the library's conventions (cm, Y up, right-handed; local rotations,
 * the root's global; see src/types.ts), at the clip's own frame rate. Mapping and canonicalisation are done
 * once, after the reader, by `importMotion` (src/source/import.ts), the same for every format.
 */
import type { BvhFile } from '../bvh/types.js';
import type { Motion, MotionFormat, Units, UnitsChoice } from '../types.js';

/** Options every reader takes (a reader ignores the ones its format has no use for). */
export interface ReadOptions {
  /** Named in every error and warning. */
  fileName: string;
  /** The animation to read, by name or 0-based index, for files that hold several (glTF, FBX); the first by default. */
  clip?: string | number;
  /** The file's units when the user gives them (else detected or as the file declares). */
  units?: Units;
  /** Largest frame count accepted (BVH's `Frames:`, a resampled glTF clip). */
  maxFrames?: number;
  /** The separate files a .gltf names by relative URI (name -> bytes). */
  resources?: Record<string, Uint8Array>;
  /** Frame rate (frames per second) for formats that store none (ASF/AMC: 120 by default, CMU's capture rate). */
  fps?: number;
}

/** What a reader returns: the file's skeleton and motion, before mapping. */
export interface MotionRead {
  format: MotionFormat;
  /** Skeleton (names as in the file, parents before children, rest offsets in cm) and motion on it. */
  motion: Motion;
  unitsChoice: UnitsChoice;
  /** Problems the reader tolerated, for the user to see. */
  warnings: string[];
  /** Names of every animation in the file (one entry for single-clip formats) and the one read. */
  clips: string[];
  clipIndex: number;
  /** A mapping the file declares (canonical joint -> file joint name), e.g. VRM's humanoid bones. */
  humanoid?: Record<string, string>;
  /** The parsed BVH, for a BVH file. */
  bvh?: BvhFile;
}

/** A reader: bytes -> {@link MotionRead}; throws an error naming the file (and where) for a bad file. */
export type MotionReader = (bytes: Uint8Array, options: ReadOptions) => MotionRead | Promise<MotionRead>;
