/**
 * High-level BVH in and out: a BVH text -> canonical clip + rig, and a canonical clip -> a rig's BVH text.
 */
import type { BvhFile } from './bvh/types.js';
import {
  BvhError, bvhToMotion, decodeBvhBytes, detectUnits, motionToBvh, parseBvh, positionChannelsRelative, UNIT_SCALE,
} from './bvh/index.js';
import { writeFiniteBvh } from './bvh/write.js';
import type { CanonicalRig, Motion, MotionSource, Units, UnitsChoice } from './types.js';
import type { MotionRead, ReadOptions } from './source/reader.js';
import { checkSize, sourceFromRead } from './source/finish.js';

export type { UnitsChoice } from './types.js';
import { buildCanonicalRig, canonicalToMotion } from './skeleton/canonicalise.js';
import { MappingError, type MappingOverride } from './skeleton/mapping.js';
import { hipHeight } from './skeleton/height.js';

/** Options of {@link importBvh}, {@link importParsedBvh} and {@link rigFromBvh}. */
export interface ImportOptions {
  /** Named in every error message. */
  fileName?: string;
  /** File units; detected from the rig's bone chains when omitted (docs/ARCHITECTURE.md, "Reading BVH"). */
  units?: Units;
  /** Manual joint mapping (canonical name -> file joint name, or null for virtual). */
  mappingOverride?: MappingOverride;
  /** Largest `Frames:` accepted (see `parseBvh`'s `maxFrames`). */
  maxFrames?: number;
}

/** A BVH clip read, mapped and canonicalised by {@link importBvh}: a {@link MotionSource} with its parsed BVH. */
export type ImportedClip = MotionSource & { bvh: BvhFile };

/**
 * Parse a BVH text, convert units, map and canonicalise it.
 * @param text the whole file (see `decodeBvhBytes` for bytes)
 * @param options file name for messages, units (detected when omitted), manual mapping, frame limit
 * @returns the canonical clip, its rig and mapping report, the units choice and the reader's warnings
 * @throws {BvhError} for a malformed file or lengths that do not fit float32 (file, line and what to do)
 * @throws {MappingError} when the rig cannot be mapped onto a humanoid or has no size (names the file)
 */
export function importBvh(text: string, options: ImportOptions = {}): ImportedClip {
  const fileName = options.fileName ?? '<input>';
  const bvh = parseBvh(text, { fileName, maxFrames: options.maxFrames });
  return importParsedBvh(bvh, { ...options, fileName });
}

/**
 * As {@link importBvh}, for an already parsed file.
 * @throws {BvhError} lengths that do not fit float32 in cm; {@link MappingError} as for importBvh
 */
export function importParsedBvh(bvh: BvhFile, options: ImportOptions = {}): ImportedClip {
  const fileName = options.fileName ?? '<input>';
  const read = readParsedBvh(bvh, fileName, options.units);
  return sourceFromRead(read, { fileName, map: options.mappingOverride }) as ImportedClip;
}

/**
 * The BVH reader of {@link importMotion} (src/source/import.ts): text -> the motion on the file's joints in cm.
 * @throws {BvhError} for a malformed file or lengths that do not fit float32 in cm
 */
export function readBvhMotion(bytes: Uint8Array, options: ReadOptions): MotionRead {
  const bvh = parseBvh(decodeBvhBytes(bytes), { fileName: options.fileName, maxFrames: options.maxFrames });
  return readParsedBvh(bvh, options.fileName, options.units);
}

function readParsedBvh(bvh: BvhFile, fileName: string, given: Units | undefined): MotionRead {
  const unitsChoice = chooseUnits(bvh, given);
  checkLengths(bvh, unitsChoice, fileName);
  const { motion } = bvhToMotion(bvh, { units: unitsChoice.units });
  return { format: 'bvh', motion, unitsChoice, warnings: bvh.warnings ?? [], clips: [fileName], clipIndex: 0, bvh };
}

/**
 * A target rig from a BVH (its motion is only used to report lossy in-between joints).
 * @throws {BvhError} lengths that do not fit float32 in cm; {@link MappingError} as for importBvh
 */
export function rigFromBvh(bvh: BvhFile, options: ImportOptions = {}): CanonicalRig {
  const fileName = options.fileName ?? '<input>';
  const unitsChoice = chooseUnits(bvh, options.units);
  checkLengths(bvh, unitsChoice, fileName);
  const { motion, units, scale } = bvhToMotion(bvh, { units: unitsChoice.units });
  const rig = buildCanonicalRig(motion, { name: fileName, mappingOverride: options.mappingOverride });
  checkSize(rig, fileName);
  rig.source = { bvh, units, scale, unitsChoice };
  return rig;
}

/** The given units, or the detected ones with the detector's reason. */
function chooseUnits(bvh: BvhFile, units: Units | undefined): UnitsChoice {
  if (units !== undefined) {
    const scale = UNIT_SCALE[units];
    if (scale === undefined) throw new TypeError(`unknown units '${String(units)}' (use ${Object.keys(UNIT_SCALE).join(', ')})`);
    return { units, scale, detected: false, reason: 'given' };
  }
  const g = detectUnits(bvh);
  return { units: g.units, scale: g.scale, detected: true, reason: g.reason };
}

const FLOAT32_MAX = 3.4028234663852886e38;
const fmtScale = (c: UnitsChoice) => `${c.units}, x${+c.scale.toPrecision(6)} to cm`;

/**
 * Lengths must fit float32 centimetres (the library stores motion as float32): name the joint (and frame) of the
 * first that does not, before any conversion, so the user can fix the file or its units.
 */
function checkLengths(bvh: BvhFile, c: UnitsChoice, fileName: string): void {
  const limit = FLOAT32_MAX / c.scale;
  const tooLarge = (j: number, what: string): never => {
    const joint = bvh.joints[j];
    throw new BvhError(fileName, joint.line ?? 1, `${what} of joint ${JSON.stringify(joint.name)} is too large: ` +
      `in cm (${fmtScale(c)}) it exceeds float32's 3.4e38; the file is damaged or its units are wrong ` +
      '(check the value, or give the units)');
  };
  const { values, channelCount: C, frameCount: F } = bvh;
  bvh.joints.forEach((joint, j) => {
    if (joint.offset.some((x) => !(Math.abs(x) <= limit))) tooLarge(j, 'the OFFSET');
    if (joint.endSites.some((e) => e.some((x) => !(Math.abs(x) <= limit)))) tooLarge(j, 'an End Site OFFSET');
    const rel = positionChannelsRelative(bvh, j);
    joint.channels.forEach((ch, k) => {
      if (!ch.endsWith('position')) return;
      const base = rel ? Math.abs(joint.offset['XYZ'.indexOf(ch[0])]) : 0;
      for (let f = 0, i = joint.channelStart + k; f < F; f++, i += C) {
        if (!(Math.abs(values[i]) + base <= limit)) tooLarge(j, `the ${ch} channel at frame ${f + 1}`);
      }
    });
  });
}

/** Thrown by {@link exportBvh} when the result holds a number that is not finite; nothing is written. */
export class NonFiniteError extends Error {
  /** The joint (as named in the written file) holding the first non-finite value. */
  readonly joint: string;
  /** 1-based frame of that value (0 for the hierarchy). */
  readonly frame: number;
  constructor(joint: string, frame: number, what: string) {
    super(`the result is not finite at joint ${JSON.stringify(joint)}${frame > 0 ? `, frame ${frame}` : ''} (${what}): ` +
      'the motion is too large for the target rig (check the source\'s root positions and units); nothing was written');
    this.name = 'NonFiniteError';
    this.joint = joint;
    this.frame = frame;
  }
}

/** The first non-finite number of a BVH file to be written, as a {@link NonFiniteError}; null when all are finite. */
function firstNonFinite(bvh: BvhFile): NonFiniteError | null {
  for (const j of bvh.joints) {
    if (!j.offset.every(Number.isFinite) || !j.endSites.every((e) => e.every(Number.isFinite))) {
      return new NonFiniteError(j.name, 0, 'OFFSET');
    }
  }
  const { values, channelCount: C } = bvh;
  for (let i = 0; i < values.length; i++) {
    if (Number.isFinite(values[i])) continue;
    const c = i % C;
    const joint = bvh.joints.find((j) => c >= j.channelStart && c < j.channelStart + j.channels.length)!;
    return new NonFiniteError(joint.name, Math.floor(i / C) + 1, `${joint.channels[c - joint.channelStart]} = ${values[i]}`);
  }
  if (!Number.isFinite(bvh.frameTime) || !(bvh.frameTime > 0)) return new NonFiniteError(bvh.joints[0].name, 0, `Frame Time ${bvh.frameTime}`);
  return null;
}

/**
 * Write a canonical clip (on `rig.skeleton`) as BVH in the rig's own joint names, rest pose, channel orders
 * and units. `template`/`scale` default to the BVH the rig came from.
 * @returns the BVH text; every number in it is finite
 * @throws {NonFiniteError} naming the joint and frame when a value would not be finite (nothing is returned)
 */
export function exportBvh(clip: Motion, rig: CanonicalRig, template?: BvhFile, scale?: number): string {
  const bvh = template ?? rig.source?.bvh;
  const s = scale ?? rig.source?.scale;
  if (!bvh || s === undefined) throw new Error(`exportBvh: rig '${rig.name}' has no BVH template; pass one`);
  const out = motionToBvh(canonicalToMotion(clip, rig), bvh, s);
  // One pass: the writer stops at the first non-finite number; only then is the file scanned again, for the
  // joint and frame to name (the same error the separate scan before writing gave).
  const text = writeFiniteBvh(out);
  if (text === null || !Number.isFinite(out.frameTime) || !(out.frameTime > 0)) throw firstNonFinite(out)!;
  return text;
}
