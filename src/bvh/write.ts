/**
 * BVH writer in the standard layout (the one Biovision, Blender and MotionBuilder write).
 *
 * The hierarchy (a few hundred short lines) is built as strings; the motion block (frames x channels numbers,
 * about 10^6 for a minute of a CMU rig) goes digit by digit into one byte buffer ({@link writeFixed}) and is
 * decoded to a string once: making and joining a string per number was most of the export's time. The text is
 * character for character what the string-per-number writer gave (tests/bvh-write-identical.test.ts).
 */
import type { BvhFile } from './types.js';
import { fixedText, MAX_FIXED_BYTES, writeFixed, writeFixed6 } from './format.js';

/** Options of {@link writeBvh}. */
export interface WriteBvhOptions {
  /** Digits after the decimal point for OFFSETs and motion values (default 6, 0..15). */
  decimals?: number;
}

/** The clamped `decimals` option. */
function decimalsOf(options: WriteBvhOptions): number {
  return Math.max(0, Math.min(15, Math.floor(options.decimals ?? 6)));
}

/**
 * The hierarchy and motion header lines (`HIERARCHY` ... `Frame Time: t`, LF-joined, no final LF) and the
 * value columns in written order.
 * @throws Error when `channelCount` does not match the joints' channels
 */
function writeHeader(file: BvhFile, d: number): { text: string; columns: Int32Array } {
  const J = file.joints.length;
  const children: number[][] = Array.from({ length: J }, () => []);
  for (let j = 0; j < J; j++) {
    const p = file.joints[j].parent;
    if (p >= 0) children[p].push(j);
  }
  const out: string[] = ['HIERARCHY'];
  const vec = (v: ArrayLike<number>) => `${fixedText(v[0], d)} ${fixedText(v[1], d)} ${fixedText(v[2], d)}`;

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
  if (columns.length !== file.channelCount) {
    throw new Error(`BvhFile.channelCount is ${file.channelCount} but its joints list ${columns.length} channels`);
  }
  return { text: out.join('\n'), columns: Int32Array.from(columns) };
}

/** Whether every OFFSET and End Site of the file is finite. */
function offsetsFinite(file: BvhFile): boolean {
  for (const j of file.joints) {
    if (!j.offset.every(Number.isFinite) || !j.endSites.every((e) => e.every(Number.isFinite))) return false;
  }
  return true;
}

/**
 * The frame lines as ASCII bytes: per frame the values in `columns` order, space-separated, then LF.
 * Returns null at the first non-finite value when `finiteOnly` (the check costs one subtraction per value).
 */
function writeFrames(file: BvhFile, columns: Int32Array, d: number, finiteOnly: boolean): Uint8Array | null {
  const F = file.frameCount, C = columns.length, v = file.values;
  // Room for a typical value ("-123.456789 " is 12 bytes); each frame first makes sure its worst case fits.
  const rowMax = C * (MAX_FIXED_BYTES + 1) + 1;
  let buf = new Uint8Array(Math.max(rowMax, F * (C * 12 + 1)));
  let view = new DataView(buf.buffer);
  let pos = 0;
  for (let f = 0; f < F; f++) {
    if (pos + rowMax > buf.length) {
      const grown = new Uint8Array(Math.max(buf.length * 2, pos + rowMax));
      grown.set(buf.subarray(0, pos));
      buf = grown;
      view = new DataView(buf.buffer);
    }
    const b = f * C;
    for (let c = 0; c < C; c++) {
      const x = v[b + columns[c]];
      if (finiteOnly && x - x !== 0) return null; // NaN or +-Infinity
      if (c > 0) buf[pos++] = 32;
      pos = d === 6 ? writeFixed6(view, buf, pos, x) : writeFixed(buf, pos, x, d);
    }
    buf[pos++] = 10;
  }
  return buf.subarray(0, pos);
}

// Only ASCII goes through it (digits, '.', '-', ' ', LF; toFixed's "e+", "NaN", "Infinity"), so UTF-8 decoding
// is a plain copy, and the fastest decode there is in Node and browsers.
const ASCII = new TextDecoder();

function write(file: BvhFile, d: number, finiteOnly: boolean): string | null {
  const { text, columns } = writeHeader(file, d);
  if (finiteOnly && !offsetsFinite(file)) return null;
  const frames = writeFrames(file, columns, d, finiteOnly);
  if (frames === null) return null;
  return text + '\n' + ASCII.decode(frames);
}

/**
 * Write a BVH file: `HIERARCHY`, `ROOT`/`JOINT` blocks indented with tabs, `OFFSET`, `CHANNELS`, `End Site`
 * blocks, then `MOTION`, `Frames:`, `Frame Time:` and one line per frame, LF line ends.
 *
 * Values and OFFSETs use `decimals` digits (the rule is in src/bvh/format.ts: fixed point, never `-0.000000`);
 * the frame time is written with the shortest text that reads back as the same double (a fixed 6 digits would
 * turn 120 fps `.0083333` into 120.005 fps).
 *
 * @param file the file to write (joints in file order, parents before children)
 * @param options `decimals` (default 6)
 * @returns the text of the file
 * @throws Error when `channelCount` does not match the joints' channels
 */
export function writeBvh(file: BvhFile, options: WriteBvhOptions = {}): string {
  return write(file, decimalsOf(options), false)!;
}

/**
 * {@link writeBvh}, or null when an OFFSET, End Site or motion value is not finite (the finiteness scan of
 * `exportBvh` fused into the writing pass: it stops at the first such value instead of reading the values twice).
 */
export function writeFiniteBvh(file: BvhFile, options: WriteBvhOptions = {}): string | null {
  return write(file, decimalsOf(options), true);
}
