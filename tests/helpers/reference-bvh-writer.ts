/**
 * REFERENCE ONLY (tests): `writeBvh` of src/bvh/write.ts as it was before the byte-buffer writer (commit
 * cb4dc33), moved here verbatim (only the import path and this note changed). tests/bvh-write-identical.test.ts
 * asserts that today's writer gives exactly this text. Do not "fix" or speed up this file.
 */
/**
 * BVH writer in the standard layout (the one Biovision, Blender and MotionBuilder write).
 */
import type { BvhFile } from '../../src/bvh/types.js';

/** Options of {@link writeBvh}. */
export interface WriteBvhOptions {
  /** Digits after the decimal point for OFFSETs and motion values (default 6, 0..15). */
  decimals?: number;
}

const POW10 = [1, 10, 100, 1e3, 1e4, 1e5, 1e6];
const ZEROS = ['', '0', '00', '000', '0000', '00000', '000000'];

/**
 * Fixed-point text of `x` with `d` decimals, never "-0.000000" (a negative zero carries no information and
 * looks like noise). For |x| < 1e9 and d <= 6 (every motion value) it formats a rounded integer, about twice
 * as fast as `toFixed`, which dominated export time; it can differ from `toFixed` only in the last digit of an
 * exact decimal tie, well below the written precision.
 */
function fixed(x: number, d: number): string {
  const a = Math.abs(x);
  if (d <= 6 && a < 1e9) {
    const n = Math.round(a * POW10[d]);
    if (n === 0) return d > 0 ? '0.' + ZEROS[d] : '0';
    const ip = Math.floor(n / POW10[d]);
    let s = String(ip);
    if (d > 0) {
      const fp = String(n - ip * POW10[d]);
      s += '.' + ZEROS[d - fp.length] + fp;
    }
    return x < 0 ? '-' + s : s;
  }
  const s = x.toFixed(d);
  if (s.charCodeAt(0) === 45 && /^-0\.?0*$/.test(s)) return s.slice(1);
  return s;
}

/**
 * Write a BVH file: `HIERARCHY`, `ROOT`/`JOINT` blocks indented with tabs, `OFFSET`, `CHANNELS`, `End Site`
 * blocks, then `MOTION`, `Frames:`, `Frame Time:` and one line per frame, LF line ends.
 *
 * Values and OFFSETs use `decimals` digits; the frame time is written with the shortest text that reads back
 * as the same double (a fixed 6 digits would turn 120 fps `.0083333` into 120.005 fps).
 *
 * @param file the file to write (joints in file order, parents before children)
 * @param options `decimals` (default 6)
 * @returns the text of the file
 * @throws Error when `channelCount` does not match the joints' channels
 */
export function writeBvh(file: BvhFile, options: WriteBvhOptions = {}): string {
  const d = Math.max(0, Math.min(15, Math.floor(options.decimals ?? 6)));
  const J = file.joints.length;
  const children: number[][] = Array.from({ length: J }, () => []);
  for (let j = 0; j < J; j++) {
    const p = file.joints[j].parent;
    if (p >= 0) children[p].push(j);
  }
  const out: string[] = ['HIERARCHY'];
  const vec = (v: ArrayLike<number>) => `${fixed(v[0], d)} ${fixed(v[1], d)} ${fixed(v[2], d)}`;

  // Iterative depth-first walk; a joint's channels must be written before its children (value order).
  type Item = { j: number; depth: number; close: boolean };
  const stack: Item[] = [];
  // Columns in the order the hierarchy is written (identical to 0..C-1 for parsed files, but a hand-built
  // BvhFile may list joints or channelStarts in another order).
  const columns: number[] = [];
  for (let j = J - 1; j >= 0; j--) if (file.joints[j].parent < 0) stack.push({ j, depth: 0, close: false });
  while (stack.length > 0) {
    const { j, depth, close } = stack.pop()!;
    const ind = '\t'.repeat(depth);
    if (close) { out.push(`${ind}}`); continue; }
    const joint = file.joints[j];
    out.push(`${ind}${joint.parent < 0 ? 'ROOT' : 'JOINT'} ${joint.name}`);
    out.push(`${ind}{`);
    out.push(`${ind}\tOFFSET ${vec(joint.offset)}`);
    if (joint.channels.length > 0 || joint.parent < 0) {
      out.push(`${ind}\tCHANNELS ${joint.channels.length}${joint.channels.map((c) => ' ' + c).join('')}`);
    }
    for (let c = 0; c < joint.channels.length; c++) columns.push(joint.channelStart + c);
    // End Sites before any child joints: for leaves this is the usual layout, and where a joint has both the
    // order carries no meaning (End Sites have no channels).
    for (const e of joint.endSites) {
      out.push(`${ind}\tEnd Site`, `${ind}\t{`, `${ind}\t\tOFFSET ${vec(e)}`, `${ind}\t}`);
    }
    stack.push({ j, depth, close: true });
    for (let c = children[j].length - 1; c >= 0; c--) stack.push({ j: children[j][c], depth: depth + 1, close: false });
  }
  out.push('MOTION', `Frames: ${file.frameCount}`, `Frame Time: ${String(file.frameTime)}`);
  const C = file.channelCount, v = file.values;
  if (columns.length !== C) {
    throw new Error(`BvhFile.channelCount is ${C} but its joints list ${columns.length} channels`);
  }
  const row: string[] = new Array(C);
  for (let f = 0; f < file.frameCount; f++) {
    const b = f * C;
    for (let c = 0; c < C; c++) row[c] = fixed(v[b + columns[c]], d);
    out.push(row.join(' '));
  }
  out.push('');
  return out.join('\n');
}
