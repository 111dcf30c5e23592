/**
 * Length units of BVH files and their detection from the figure's size.
 */
import type { BvhFile } from './types.js';
import type { Units } from '../types.js';

export type { Units } from '../types.js';

/** Centimetres per file unit. CMU: 1/0.45 inch = 2.54 / 0.45 cm = 5.6444... cm. */
export const UNIT_SCALE: Readonly<Record<Units, number>> = Object.freeze({
  cm: 1,
  m: 100,
  mm: 0.1,
  inch: 2.54,
  cmu: 2.54 / 0.45,
});

/** Height of a typical adult in cm, the target of the detection heuristic. */
export const HUMAN_HEIGHT_CM = 170;

/** Result of {@link detectUnits}. */
export interface UnitsGuess {
  units: Units;
  /** Multiply file lengths by this to get centimetres. */
  scale: number;
  /** Human-readable explanation (the measured size and the choice). */
  reason: string;
}

/**
 * How position channels combine with OFFSET: `'absolute'` = the channels replace the OFFSET (Blender, bvhTools,
 * Holden/LAFAN1-style readers), `'relative'` = they are added to it (three.js' BVHLoader), `'auto'` = decide per
 * joint from the data ({@link positionChannelsRelative}).
 */
export type PositionChannelMode = 'auto' | 'absolute' | 'relative';

/**
 * Whether joint `j`'s position channels are displacements added to its OFFSET (true) or replace it (false).
 *
 * With `mode = 'auto'` the data decides: a file that means "replace" writes its OFFSET as a rest value that the
 * channels sit on (LAFAN1: root OFFSET = frame 0's root position; Rigify `test3.bvh`: neck channels = neck
 * OFFSET), while a file that means "add" writes channels that hover around zero next to a non-zero OFFSET
 * (`test3.bvh`'s root: OFFSET y = 0.718 m hip height, channels about 0, so read as absolute the figure's floor
 * would be 0.66 m below the origin). So the channels are relative exactly when their frame-0 values are
 * strictly closer to zero than to the OFFSET (compared on the channelled components). A zero OFFSET is a tie
 * and reads as absolute, which is also what both conventions agree on. Joints without position channels: false.
 */
export function positionChannelsRelative(file: BvhFile, j: number, mode: PositionChannelMode = 'auto'): boolean {
  const joint = file.joints[j];
  let toOffset = 0, toZero = 0, any = false;
  for (let c = 0; c < joint.channels.length; c++) {
    const ch = joint.channels[c];
    if (!ch.endsWith('position')) continue;
    any = true;
    const v = file.frameCount > 0 ? file.values[joint.channelStart + c] : 0;
    const o = joint.offset['XYZ'.indexOf(ch[0])];
    toOffset += (v - o) * (v - o);
    toZero += v * v;
  }
  if (!any || mode === 'absolute') return false;
  if (mode === 'relative') return true;
  return toZero < toOffset;
}

/**
 * Ratio of the longest bone chain of a human rig (toe tip to hand or fingertip through the hips and spine) to
 * the person's height. Measured on the real files this library is tested with, taking 170 cm people: LAFAN1
 * 1.39, CMU 1.38, Biovision Boxing_Toes 1.54, FreeMoCap Rigify 1.19 (no hand or toe joints); anthropometric
 * segment tables (leg to toe tip ~0.64 H, pelvis to shoulder ~0.45 H, arm and hand ~0.44 H) give up to ~1.5.
 */
export const CHAIN_TO_HEIGHT = 1.4;

/**
 * Length, in file units, of the longest chain of bones in the rig: the largest sum of bone lengths on a path
 * between two joints or End Sites (the diameter of the joint tree, weighted by bone length). For a humanoid
 * it runs from a toe tip through the legs, hips and spine to a hand, so it measures leg + spine + arm.
 *
 * It depends on bone lengths only, not on the rest pose: rigs whose zero pose is crumpled (LAFAN1's bones lie
 * along their local X axes) or an A-pose give the same answer as a T-pose. A joint with position channels uses
 * its frame-0 translation as its bone vector (see {@link positionChannelsRelative}).
 */
export function longestBoneChain(file: BvhFile): number {
  const J = file.joints.length;
  const down = new Float64Array(J); // longest chain from joint j down to a leaf of its subtree
  const top1 = new Float64Array(J), top2 = new Float64Array(J); // two longest branches below j
  const push = (j: number, len: number) => {
    if (len > top1[j]) { top2[j] = top1[j]; top1[j] = len; } else if (len > top2[j]) top2[j] = len;
  };
  let best = 0;
  for (let j = J - 1; j >= 0; j--) {
    const joint = file.joints[j];
    for (const e of joint.endSites) push(j, Math.hypot(e[0], e[1], e[2]));
    down[j] = top1[j];
    if (top1[j] + top2[j] > best) best = top1[j] + top2[j];
    const p = joint.parent;
    if (p >= 0 && p < j) {
      const t = [joint.offset[0], joint.offset[1], joint.offset[2]];
      if (file.frameCount > 0) {
        const rel = positionChannelsRelative(file, j);
        for (let c = 0; c < joint.channels.length; c++) {
          const ch = joint.channels[c];
          const k = 'XYZ'.indexOf(ch[0]);
          if (ch.endsWith('position')) t[k] = (rel ? t[k] : 0) + file.values[joint.channelStart + c];
        }
      }
      push(p, down[j] + Math.hypot(t[0], t[1], t[2]));
    }
  }
  return Number.isFinite(best) ? best : 0;
}

/**
 * Guess the length units of a BVH file from the size of its figure.
 *
 * Heuristic: estimate the figure's height in file units as `h = longestBoneChain(file) / CHAIN_TO_HEIGHT`
 * (the longest bone chain, toe to hand through the spine, is about 1.4 statures; a chain length rather than a
 * rest-pose extent because rest poses vary), then choose the unit `u` whose converted height
 * `h * UNIT_SCALE[u]` is closest to a human height of 170 cm on a log scale (the ratio, not the difference,
 * matters across units 1000x apart). The decision boundaries in estimated file-unit heights are the geometric
 * means between neighbouring candidates: `mm` above ~537, `cm` from ~106 to ~537, `inch` from ~45 to ~106,
 * `cmu` from ~7.2 to ~45, `m` below ~7.2 (with no other evidence a 1.7-unit figure is metres). The real
 * test files come out with heights of 144 to 187 cm, at least 1.3x from any boundary.
 *
 * Known limits: a child or a non-human figure in cm shorter than ~107 cm reads as inches, a rig with long
 * extra chains (tails, props) reads taller; pass the units explicitly (`bvhToMotion(file, { units })`) when the
 * guess is wrong. A rig with no bone length at all is reported as `cm`.
 *
 * @returns the units, the scale from file units to cm, and the reason (what was measured and the choice)
 */
export function detectUnits(file: BvhFile): UnitsGuess {
  const chain = longestBoneChain(file);
  const h = chain / CHAIN_TO_HEIGHT;
  if (!(h > 1e-9)) {
    return { units: 'cm', scale: 1, reason: 'the rig has no bone length (all offsets zero); assuming cm' };
  }
  let best: Units = 'cm';
  let bestDist = Infinity;
  for (const u of Object.keys(UNIT_SCALE) as Units[]) {
    const d = Math.abs(Math.log((h * UNIT_SCALE[u]) / HUMAN_HEIGHT_CM));
    if (d < bestDist) { bestDist = d; best = u; }
  }
  const scale = UNIT_SCALE[best];
  const reason = `longest bone chain ${fmt(chain)} file units, estimated height ${fmt(h)} file units; ` +
    `as ${best} that is ${fmt(h * scale)} cm, the closest of cm/m/mm/inch/cmu to a ${HUMAN_HEIGHT_CM} cm human`;
  return { units: best, scale, reason };
}

function fmt(x: number): string {
  return Math.abs(x) >= 100 ? x.toFixed(0) : x.toPrecision(3);
}
