/**
 * A reader's {@link MotionRead} -> a {@link MotionSource}: the one place where every format's motion is given
 * its units (when the user overrides them), mapped onto the canonical skeleton and checked for a size.
 */
import type { CanonicalRig, Motion, MotionSource, Units, UnitsChoice } from '../types.js';
import type { MotionRead } from './reader.js';
import { UNIT_SCALE } from '../bvh/units.js';
import { bvhTemplateOf } from '../bvh/template.js';
import { canonicalise } from '../skeleton/canonicalise.js';
import { MappingError, type MappingOverride } from '../skeleton/mapping.js';
import { hipHeight } from '../skeleton/height.js';

/** Options of {@link sourceFromRead}. */
export interface FinishOptions {
  fileName: string;
  /** Manual joint mapping (canonical -> file joint name, or null for virtual), applied over the file's own. */
  map?: MappingOverride;
  /**
   * Units the user gives for a format that declares its own (FBX, glTF): the lengths are rescaled from the
   * declared units to these. BVH readers take the units themselves (they detect them).
   */
  units?: Units;
}

/** The motion's lengths (offsets, root positions, translations) times `k`. */
function scaleMotion(m: Motion, k: number): Motion {
  const mul = (a: Float32Array) => a.map((x) => x * k);
  const skeleton = { ...m.skeleton, offsets: mul(m.skeleton.offsets), endSites: m.skeleton.endSites?.map((e) => (e ? mul(e) : null)) };
  return { ...m, skeleton, rootPositions: mul(m.rootPositions), translations: m.translations ? mul(m.translations) : undefined };
}

/** The read motion in the units the user asked for (a format that declares its units keeps them otherwise). */
function withUnits(read: MotionRead, units: Units | undefined): { motion: Motion; unitsChoice: UnitsChoice } {
  if (units === undefined || read.format === 'bvh' || units === read.unitsChoice.units) return read;
  const scale = UNIT_SCALE[units];
  if (scale === undefined) throw new TypeError(`unknown units '${String(units)}' (use ${Object.keys(UNIT_SCALE).join(', ')})`);
  return {
    motion: scaleMotion(read.motion, scale / read.unitsChoice.scale),
    unitsChoice: { units, scale, detected: false, reason: `given (the file declares ${read.unitsChoice.units})` },
  };
}

/**
 * Map and canonicalise what a reader read.
 * @param read a reader's output (the file's own skeleton and motion in cm)
 * @param options file name, manual mapping, units override
 * @returns the format-neutral source every front end takes
 * @throws {MappingError} when the skeleton is not a humanoid or has no size (names the file)
 */
export function sourceFromRead(read: MotionRead, options: FinishOptions): MotionSource {
  const { fileName } = options;
  const { motion, unitsChoice } = withUnits(read, options.units);
  const { rig, clip } = canonicalise(motion, { name: fileName, mappingOverride: options.map, humanoid: read.humanoid });
  checkSize(rig, fileName);
  rig.source = read.bvh
    ? { bvh: read.bvh, units: unitsChoice.units, scale: unitsChoice.scale, unitsChoice }
    : { bvh: bvhTemplateOf(motion.skeleton), units: 'cm', scale: 1, unitsChoice };
  return {
    fileName, format: read.format, units: unitsChoice.units, scale: unitsChoice.scale, unitsChoice, warnings: read.warnings,
    clips: read.clips, clipIndex: read.clipIndex, rig, clip, fileMotion: motion, ...(read.bvh ? { bvh: read.bvh } : {}),
  };
}

/** A rig must have a size to retarget to or from: legs of zero length (all OFFSETs zero) have no hip height. */
export function checkSize(rig: CanonicalRig, fileName: string): void {
  const h = hipHeight(rig.skeleton);
  if (!(h > 1e-6) || !Number.isFinite(h)) {
    throw new MappingError(`the rig has no size: its hip height is ${Number.isFinite(h) ? +h.toPrecision(3) : h} cm ` +
      '(the leg bones have no length; are all OFFSETs zero?), so there is nothing to scale a motion by; ' +
      'give the joints their OFFSETs (or End Sites)', fileName);
  }
}

