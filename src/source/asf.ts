/**
 * `importAsfAmc`: an ASF skeleton + AMC motion pair -> one {@link MotionSource}, through the same mapping and
 * canonicalisation as every other format (src/source/finish.ts). The pair is two files, so it has its own entry
 * next to `importMotion` (which names this function when it is given one half alone).
 */
import type { MotionSource, Units } from '../types.js';
import type { MappingOverride } from '../skeleton/mapping.js';
import { readAsfAmc } from '../asf/read.js';
import { sourceFromRead } from './finish.js';

/** Options of {@link importAsfAmc}. */
export interface ImportAsfAmcOptions {
  /** The AMC's name (the clip), named in errors and warnings (default `<amc>`). */
  fileName?: string;
  /** The ASF's name (the skeleton), named in its errors (default `<asf>`). */
  asfName?: string;
  /** The file units (default: as the ASF's `:units length` declares; CMU's 0.45 is `cmu`). */
  units?: Units;
  /** Manual joint mapping (canonical -> ASF bone name, or null for a virtual joint). */
  map?: MappingOverride;
  /** Frame rate of the AMC, which stores none (default 120, CMU's). */
  fps?: number;
  /** Largest frame count accepted. */
  maxFrames?: number;
}

/**
 * Read an ASF/AMC pair.
 * @param asf the .asf skeleton (bytes or text)
 * @param amc the .amc motion (bytes or text)
 * @param options file names, units, mapping, frame rate, frame limit
 * @returns the motion on the ASF's joints (`fileMotion`, a joint per bone at the bone's start) and on the
 *   canonical skeleton (`clip`), at `fps`
 * @throws {AsfError} for a malformed or mismatched pair (names the file and line); MappingError for a
 *   skeleton that is not a humanoid
 */
export async function importAsfAmc(asf: Uint8Array | string, amc: Uint8Array | string, options: ImportAsfAmcOptions = {}): Promise<MotionSource> {
  const fileName = options.fileName ?? '<amc>';
  const read = readAsfAmc(asf, amc, {
    fileName, asfName: options.asfName ?? '<asf>', units: options.units, fps: options.fps, maxFrames: options.maxFrames,
  });
  return sourceFromRead(read, { fileName, map: options.map });
}
