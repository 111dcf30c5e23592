/**
 * BVH file <-> Motion (quaternions, centimetres).
 *
 * Position channel semantics: BVH readers disagree on how a joint's position channels combine with its OFFSET.
 * Blender's importer (pose location = channels - rest head) and exporter (channels = rest head + displacement),
 * bvhTools and the Holden/LAFAN1-style readers let the channels REPLACE the OFFSET; three.js' BVHLoader ADDS
 * them to it. Replacing is the default reading and the majority, and LAFAN1 needs it (its root OFFSET is the
 * first frame's root position, so adding would lift the hips to twice their height), but real files of the
 * other kind exist: FreeMoCap/Rigify `test3.bvh` writes root channels around zero next to a 0.718 m OFFSET,
 * which read as absolute put the floor 0.66 m below the origin. So by default (`positionChannels: 'auto'`)
 * each joint with position channels is decided from the data ({@link positionChannelsRelative}: relative only
 * when frame 0 is strictly closer to zero than to the OFFSET); `'absolute'` or `'relative'` force one reading.
 * Components without a position channel keep the OFFSET value. A root without position channels stays at
 * its OFFSET.
 */
import { eulerAxes, qtoEulerDegAt } from '../math/quat.js';
import type { Motion } from '../types.js';
import type { BvhFile, BvhJoint, ChannelName } from './types.js';
import { detectUnits, positionChannelsRelative, UNIT_SCALE, type PositionChannelMode, type Units } from './units.js';

/** Options of {@link bvhToMotion}. */
export interface BvhToMotionOptions {
  /** File units; detected with {@link detectUnits} when omitted. */
  units?: Units;
  /** How position channels combine with OFFSET (default `'auto'`, see the module notes). */
  positionChannels?: PositionChannelMode;
}

/** Result of {@link bvhToMotion}. */
export interface BvhMotion {
  motion: Motion;
  /** The units used (given or detected). */
  units: Units;
  /** Centimetres per file unit that was applied. */
  scale: number;
  /** Joints whose position channels were read as displacements added to OFFSET (usually none). */
  relativePositionJoints: string[];
}

const DEG = Math.PI / 180;

/** Axis index (0 = X, 1 = Y, 2 = Z) of a channel name. */
function axisOf(ch: ChannelName): number {
  return ch.charCodeAt(0) - 88; // 'X' = 88
}

/**
 * The rotation channel order of a joint as axis letters in file order, e.g. `'ZYX'` for
 * `Zrotation Yrotation Xrotation` (R = Rz * Ry * Rx); may have 0 to 3 letters.
 */
export function rotationOrder(joint: BvhJoint): string {
  let s = '';
  for (const ch of joint.channels) if (ch.endsWith('rotation')) s += ch[0];
  return s;
}

/** Per-joint channel layout: value indices of the rotation channels (file order) and of x/y/z position. */
interface Layout {
  rotIdx: Int32Array;
  rotAxis: Int32Array;
  posIdx: Int32Array; // [3], -1 where the component has no channel
}

function layoutOf(joint: BvhJoint): Layout {
  const rot: number[] = [], axes: number[] = [];
  const posIdx = new Int32Array([-1, -1, -1]);
  joint.channels.forEach((ch, c) => {
    if (ch.endsWith('rotation')) { rot.push(joint.channelStart + c); axes.push(axisOf(ch)); }
    else posIdx[axisOf(ch)] = joint.channelStart + c;
  });
  return { rotIdx: Int32Array.from(rot), rotAxis: Int32Array.from(axes), posIdx };
}

/**
 * Convert a parsed BVH file to a {@link Motion} in centimetres with quaternion rotations.
 *
 * - skeleton: names, parents, offsets (OFFSET x scale) and the first End Site of each joint (x scale, null where
 *   the joint has none);
 * - rotations `[F, J, 4]` (w, x, y, z): the product of the joint's rotation channels in file order
 *   (`Zrotation Yrotation Xrotation` gives Rz * Ry * Rx); missing rotation channels are zero angles;
 * - rootPositions `[F, 3]`: from the root's position channels (replacing its OFFSET, or added to it for a
 *   relative file; see the module notes), the OFFSET where the root has none;
 * - translations `[F, J, 3]`: only when some non-root joint has position channels; per joint the OFFSET with the
 *   channelled components replaced by (or, relative, added to) the channel values, x scale; row 0 repeats the
 *   root position;
 * - fps = 1 / frameTime.
 *
 * @param file parsed BVH
 * @param options `units` to override the detection, `positionChannels` to force a reading of position channels
 * @throws RangeError when a length does not fit in float32 after scaling (only absurd files: |value| > 1e36)
 */
export function bvhToMotion(file: BvhFile, options: BvhToMotionOptions = {}): BvhMotion {
  let units: Units, scale: number;
  if (options.units) {
    units = options.units;
    scale = UNIT_SCALE[units];
    if (scale === undefined) throw new Error(`unknown units '${String(options.units)}'`);
  } else {
    const g = detectUnits(file);
    units = g.units; scale = g.scale;
  }
  const J = file.joints.length, F = file.frameCount, C = file.channelCount;
  const v = file.values;
  if (v.length < F * C) throw new Error(`BvhFile has ${v.length} values, expected ${F} x ${C}`);

  const names = file.joints.map((j) => j.name);
  const parents = Int32Array.from(file.joints, (j) => j.parent);
  const offsets = new Float32Array(J * 3);
  const endSites: (Float32Array | null)[] = [];
  file.joints.forEach((j, i) => {
    offsets[i * 3] = j.offset[0] * scale; offsets[i * 3 + 1] = j.offset[1] * scale; offsets[i * 3 + 2] = j.offset[2] * scale;
    const e = j.endSites[0];
    endSites.push(e ? Float32Array.of(e[0] * scale, e[1] * scale, e[2] * scale) : null);
  });
  const layouts = file.joints.map(layoutOf);
  const mode = options.positionChannels ?? 'auto';
  const relative = file.joints.map((_, j) => positionChannelsRelative(file, j, mode));
  const hasTranslations = layouts.some((l, j) => j > 0 && (l.posIdx[0] >= 0 || l.posIdx[1] >= 0 || l.posIdx[2] >= 0));

  const rotations = new Float32Array(F * J * 4);
  const rootPositions = new Float32Array(F * 3);
  const translations = hasTranslations ? new Float32Array(F * J * 3) : undefined;

  // Per-joint layout in flat arrays, then frame by frame (each row of values and of the outputs is read or
  // written once, in memory order; joint by joint walked the whole clip once per joint). The arithmetic per
  // (frame, joint) is unchanged.
  const nRot = new Int32Array(J), rotAt = new Int32Array(J * 3), axisAt = new Int32Array(J * 3), posAt = new Int32Array(J * 3);
  const off = new Float64Array(J * 3), base = new Float64Array(J * 3);
  for (let j = 0; j < J; j++) {
    const { rotIdx, rotAxis, posIdx } = layouts[j];
    nRot[j] = rotIdx.length;
    for (let r = 0; r < rotIdx.length; r++) { rotAt[j * 3 + r] = rotIdx[r]; axisAt[j * 3 + r] = rotAxis[r]; }
    for (let k = 0; k < 3; k++) {
      posAt[j * 3 + k] = posIdx[k];
      off[j * 3 + k] = file.joints[j].offset[k];
      // Relative channels add to the OFFSET component; absolute ones replace it.
      base[j * 3 + k] = relative[j] ? off[j * 3 + k] : 0;
    }
  }
  for (let f = 0; f < F; f++) {
    const row = f * C;
    for (let j = 0; j < J; j++) {
      const nr = nRot[j], jr = j * 3;
      // Product of axis rotations in file order, inline (no allocation: this runs F x J times).
      let w = 1, x = 0, y = 0, z = 0;
      for (let r = 0; r < nr; r++) {
        const h = v[row + rotAt[jr + r]] * DEG * 0.5;
        const c = Math.cos(h), s = Math.sin(h);
        const axis = axisAt[jr + r];
        let nw: number, nx: number, ny: number, nz: number;
        if (axis === 0) { nw = w * c - x * s; nx = w * s + x * c; ny = y * c + z * s; nz = z * c - y * s; }
        else if (axis === 1) { nw = w * c - y * s; nx = x * c - z * s; ny = w * s + y * c; nz = z * c + x * s; }
        else { nw = w * c - z * s; nx = x * c + y * s; ny = y * c - x * s; nz = w * s + z * c; }
        w = nw; x = nx; y = ny; z = nz;
      }
      const qi = (f * J + j) * 4;
      rotations[qi] = w; rotations[qi + 1] = x; rotations[qi + 2] = y; rotations[qi + 3] = z;

      if (j === 0 || translations) {
        const p0 = posAt[jr], p1 = posAt[jr + 1], p2 = posAt[jr + 2];
        const tx = (p0 >= 0 ? base[jr] + v[row + p0] : off[jr]) * scale;
        const ty = (p1 >= 0 ? base[jr + 1] + v[row + p1] : off[jr + 1]) * scale;
        const tz = (p2 >= 0 ? base[jr + 2] + v[row + p2] : off[jr + 2]) * scale;
        if (j === 0) { rootPositions[f * 3] = tx; rootPositions[f * 3 + 1] = ty; rootPositions[f * 3 + 2] = tz; }
        if (translations) {
          const ti = (f * J + j) * 3;
          translations[ti] = tx; translations[ti + 1] = ty; translations[ti + 2] = tz;
        }
      }
    }
  }

  // Float32 storage overflows beyond ~3.4e38: a file with absurd (but finite) lengths must fail loudly here
  // rather than hand Infinity to FK.
  const bad = firstNonFinite(rootPositions) >= 0 || (translations !== undefined && firstNonFinite(translations) >= 0) ||
    firstNonFinite(offsets) >= 0 || endSites.some((e) => e !== null && firstNonFinite(e) >= 0);
  if (bad) throw new RangeError('BVH lengths are too large for float32 centimetres (|value x scale| > 3.4e38)');

  const motion: Motion = {
    skeleton: { names, parents, offsets, endSites },
    fps: 1 / file.frameTime,
    frameCount: F,
    rotations,
    rootPositions,
  };
  if (translations) motion.translations = translations;
  return { motion, units, scale, relativePositionJoints: file.joints.filter((_, j) => relative[j]).map((j) => j.name) };
}

function firstNonFinite(a: Float32Array): number {
  for (let i = 0; i < a.length; i++) if (!Number.isFinite(a[i])) return i;
  return -1;
}

/** The axis letter missing from a two-letter order ('ZX' -> 'Y'). */
function missingAxis(order: string): string {
  for (const a of 'XYZ') if (!order.includes(a)) return a;
  return 'X';
}

/** Add a multiple of 360 to `a` so it is as close as possible to `prev` (same rotation, continuous curves). */
function unwrap(a: number, prev: number): number {
  return a - 360 * Math.round((a - prev) / 360);
}

/** A joint name every BVH reader reads whole: whitespace runs become `_` (see {@link motionToBvh}). */
export function portableJointName(name: string): string {
  return name.trim().replace(/\s+/g, '_');
}

/**
 * Whether joint j's translation changes over the motion (only possible with `translations`); exact comparison,
 * so a translation that is constant in the data is written as an OFFSET.
 */
function translationVaries(motion: Motion, j: number): boolean {
  const t = motion.translations;
  if (!t) return false;
  const J = motion.skeleton.names.length;
  const o = j * 3;
  for (let f = 1; f < motion.frameCount; f++) {
    const i = (f * J + j) * 3;
    if (t[i] !== t[o] || t[i + 1] !== t[o + 1] || t[i + 2] !== t[o + 2]) return true;
  }
  return false;
}

/**
 * The inverse of {@link bvhToMotion}: a BVH file with the template's joints, names, hierarchy, rotation channel
 * orders and End Sites, and the motion's frames, laid out so that every common reader reads the same
 * positions (the writing rule, docs/ARCHITECTURE.md "Writing BVH"). Readers disagree on position channels:
 * three.js' BVHLoader adds them to the OFFSET, Blender, bvhio and bvhTools let them replace it. So:
 *
 * - joint names keep their spelling except that runs of whitespace become `_` (three.js' BVHLoader and bvhio
 *   cut a name at its first space, so `Bip01 L Thigh` would come back as `Bip01`, the same as its siblings;
 *   the mapper reads both spellings alike);
 * - a joint gets position channels only where the motion moves it: the root always (its world position), a
 *   non-root joint when `translations` change over the clip; its OFFSET is then written as zero, so adding
 *   and replacing give the same position. The template's position channels are kept in their places when it
 *   has all three; otherwise `Xposition Yposition Zposition` come first;
 * - every other joint has no position channels and its OFFSET is its bone: the template's OFFSET where the
 *   template has no position channels for it, else its (constant) translation in the motion (the skeleton's
 *   offset, or frame 0 of `translations`);
 * - rotations: Euler angles in each joint's own channel order (`qtoEulerDegAt`), unwrapped per channel across
 *   frames (a multiple of 360 degrees is added so curves do not jump at +-180; the rotation is unchanged).
 *   Joints with fewer than three rotation channels (approximation): two channels `AB` take the first two
 *   angles of the `ABC` decomposition (C the missing axis, applied last), one channel `A` takes the twist of the
 *   rotation about A (`2 atan2(q_A, q_w)`, the closest rotation about that axis). Both are exact when the
 *   rotation is expressible with the joint's channels, which is always the case for motion read from the same
 *   file; otherwise the part the channels cannot hold is dropped;
 * - lengths are divided by `scale` (file units); frameTime = 1 / fps.
 *
 * Read back with {@link bvhToMotion} in any `positionChannels` mode, the file gives the motion's world
 * positions (a zero OFFSET reads as absolute in `'auto'`).
 *
 * @param motion motion on the template's skeleton (same joint count and names, in the same order)
 * @param template the file whose hierarchy, names, rotation channel orders and End Sites are kept
 * @param scale centimetres per file unit (as returned by `bvhToMotion` / `detectUnits`)
 * @throws Error when the motion's joints do not match the template's
 */
export function motionToBvh(motion: Motion, template: BvhFile, scale: number): BvhFile {
  const J = template.joints.length;
  const names = motion.skeleton.names;
  if (names.length !== J) {
    throw new Error(`motion has ${names.length} joints, the BVH template has ${J}`);
  }
  for (let j = 0; j < J; j++) {
    if (names[j] !== template.joints[j].name) {
      throw new Error(`joint ${j} is '${names[j]}' in the motion but '${template.joints[j].name}' in the template`);
    }
  }
  if (!(scale > 0) || !Number.isFinite(scale)) throw new Error(`scale must be a positive number, got ${scale}`);
  if (!(motion.fps > 0)) throw new Error(`motion fps must be positive, got ${motion.fps}`);
  const F = motion.frameCount;
  if (motion.rotations.length < F * J * 4) throw new Error(`motion.rotations has fewer than ${F} x ${J} quaternions`);
  if (motion.rootPositions.length < F * 3) throw new Error(`motion.rootPositions has fewer than ${F} frames`);
  if (motion.translations && motion.translations.length < F * J * 3) {
    throw new Error(`motion.translations has fewer than ${F} x ${J} vectors`);
  }

  const rot = motion.rotations, rootP = motion.rootPositions, tr = motion.translations;
  const offs = motion.skeleton.offsets;
  const inv = 1 / scale;
  // The layout: channels per joint (position channels only where the joint moves), OFFSETs, columns.
  let C = 0;
  const joints: BvhJoint[] = template.joints.map((tj, j) => {
    const moves = j === 0 || translationVaries(motion, j);
    const rotations = tj.channels.filter((ch) => ch.endsWith('rotation'));
    const hasAllPositions = ['Xposition', 'Yposition', 'Zposition'].every((p) => tj.channels.includes(p as ChannelName));
    const channels: ChannelName[] = !moves ? rotations
      : hasAllPositions ? tj.channels.slice() : ['Xposition', 'Yposition', 'Zposition', ...rotations];
    // A still joint's bone: the template's own OFFSET where the template has no position channels (exact, no
    // unit round trip), else the motion's translation (its rest offset, or frame 0 of constant translations).
    const rest: [number, number, number] = moves ? [0, 0, 0]
      : !tj.channels.some((ch) => ch.endsWith('position')) ? [tj.offset[0], tj.offset[1], tj.offset[2]]
      : tr && F > 0 ? [tr[j * 3] * inv, tr[j * 3 + 1] * inv, tr[j * 3 + 2] * inv]
      : [offs[j * 3] * inv, offs[j * 3 + 1] * inv, offs[j * 3 + 2] * inv];
    const joint: BvhJoint = {
      ...tj,
      name: portableJointName(tj.name),
      offset: rest,
      channels,
      channelStart: C,
      endSites: tj.endSites.map((e) => [e[0], e[1], e[2]] as [number, number, number]),
    };
    C += channels.length;
    return joint;
  });
  const values = new Float64Array(F * C);
  const angles = new Float64Array(J * 3); // each joint's Euler angles of its latest frame
  // The rotations' bits, to see a quaternion repeat exactly (a Float32Array always allows the view).
  const bits = rot instanceof Float32Array ? new Int32Array(rot.buffer, rot.byteOffset, rot.length) : null;

  // Per-joint plan in flat arrays, then frame by frame: each row of values and of the rotations is written or
  // read once, in memory order (joint by joint walked the whole clip once per joint). The arithmetic per
  // (frame, joint) is unchanged; unwrapping reads the previous row, already written.
  const nRot = new Int32Array(J), rotAt = new Int32Array(J * 3), posAt = new Int32Array(J * 3);
  const axes = new Int32Array(J * 3), oneAxisOf = new Int32Array(J);
  for (let j = 0; j < J; j++) {
    const { rotIdx, posIdx } = layoutOf(joints[j]);
    const order = rotationOrder(joints[j]);
    const nr = order.length;
    const full = nr === 3 ? order : nr === 2 ? order + missingAxis(order) : '';
    const [ai, aj, ak] = full ? eulerAxes(full) : [0, 1, 2];
    nRot[j] = nr;
    oneAxisOf[j] = nr === 1 ? 1 + 'XYZ'.indexOf(order) : 0;
    axes[j * 3] = ai; axes[j * 3 + 1] = aj; axes[j * 3 + 2] = ak;
    for (let r = 0; r < nr; r++) rotAt[j * 3 + r] = rotIdx[r];
    for (let k = 0; k < 3; k++) posAt[j * 3 + k] = posIdx[k];
  }
  for (let f = 0; f < F; f++) {
    const row = f * C;
    for (let j = 0; j < J; j++) {
      const nr = nRot[j], jr = j * 3;
      const qi = (f * J + j) * 4;
      if (nr >= 2) {
        // A joint whose quaternion has the same bits as in the previous frame (in-between and unmapped joints
        // of a retargeted clip are the identity in every frame) has the same angles: reuse them.
        const p = qi - J * 4;
        if (!(f > 0 && bits !== null && bits[qi] === bits[p] && bits[qi + 1] === bits[p + 1] && bits[qi + 2] === bits[p + 2] && bits[qi + 3] === bits[p + 3])) {
          qtoEulerDegAt(angles, jr, rot, qi, axes[jr], axes[jr + 1], axes[jr + 2]);
        }
        for (let r = 0; r < nr; r++) {
          const idx = row + rotAt[jr + r];
          values[idx] = f > 0 ? unwrap(angles[jr + r], values[idx - C]) : angles[jr + r];
        }
      } else if (nr === 1) {
        let a = (2 * Math.atan2(rot[qi + oneAxisOf[j]], rot[qi])) / DEG;
        if (a > 180) a -= 360; else if (a <= -180) a += 360;
        const idx = row + rotAt[jr];
        values[idx] = f > 0 ? unwrap(a, values[idx - C]) : a;
      }
      for (let k = 0; k < 3; k++) {
        const pi = posAt[jr + k];
        if (pi < 0) continue;
        values[row + pi] = (j === 0 ? rootP[f * 3 + k] : tr![(f * J + j) * 3 + k]) * inv;
      }
    }
  }
  return { joints, frameCount: F, frameTime: 1 / motion.fps, channelCount: C, values };
}
