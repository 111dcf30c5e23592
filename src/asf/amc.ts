/**
 * The AMC motion file (Acclaim Motion Capture) -> per-frame dof values of an {@link AsfSkeleton}.
 *
 * Layout: header lines (`#` comments, `:FULLY-SPECIFIED`, `:DEGREES` or `:RADIANS`), then per frame a line
 * holding only the frame number and one line `bone v1 v2 ...` per moving bone, the values in the bone's `dof`
 * order (the root's in its `order`). Every frame must give every bone that has dofs, once, with exactly its
 * dof count of finite numbers; anything else is an {@link AsfError} naming the AMC file and line. The AMC has
 * no frame rate (read.ts takes it as an option).
 */
import type { AsfSkeleton } from './asf.js';
import { asfLines } from './asf.js';
import { AsfError } from './errors.js';

/** The values of an AMC file, laid out per the skeleton. */
export interface AmcValues {
  frameCount: number;
  /** The angle unit of the rotation values: the AMC's `:DEGREES`/`:RADIANS`, else the ASF's `angle`. */
  angle: 'deg' | 'rad';
  /** Moving bones (the root first, as 'root'), each with its column range in a frame's row. */
  columns: { name: string; start: number; count: number }[];
  /** Values per frame `[frameCount, width]` as written (angles in `angle`, lengths in file units). */
  values: Float64Array;
  width: number;
  /** The frame numbers as written `[frameCount]`. */
  frameNumbers: Int32Array;
  warnings: string[];
}

/**
 * Parse an AMC file against its skeleton.
 * @param text the whole AMC file
 * @param skel the parsed ASF it belongs to
 * @param fileName the AMC's name (named in every error)
 * @param maxFrames largest frame count accepted
 * @throws {AsfError} an ASF where the AMC belongs, a bone line before the first frame number, an unknown or
 *   repeated bone, a wrong value count, a value that is not a finite number, a frame that lacks a bone (also
 *   the last frame of a truncated file), no frames, more than `maxFrames` frames
 */
export function parseAmc(text: string, skel: AsfSkeleton, fileName: string, maxFrames = Infinity): AmcValues {
  const lines = asfLines(text);
  const fail = (line: number, reason: string): never => { throw new AsfError(fileName, line, reason); };
  const columns: AmcValues['columns'] = [];
  let width = 0;
  const col = new Map<string, number>();
  const add = (name: string, count: number) => { col.set(name, columns.length); columns.push({ name, start: width, count }); width += count; };
  if (skel.root.order.length) add('root', skel.root.order.length);
  for (const b of skel.bones) if (b.dof.length) add(b.name, b.dof.length);
  const still = new Set(skel.bones.filter((b) => !b.dof.length).map((b) => b.name));
  if (!skel.root.order.length) still.add('root');
  const dofText = (name: string) => (name === 'root' ? skel.root.order : skel.bones.find((b) => b.name === name)!.dof).join(' ');

  let angle = skel.units.angle;
  let i = 0;
  for (; i < lines.length && lines[i].words[0].startsWith(':'); i++) {
    const k = lines[i].words[0].toLowerCase();
    if (k === ':degrees') angle = 'deg';
    else if (k === ':radians') angle = 'rad';
    else if (k === ':root' || k === ':bonedata' || k === ':hierarchy' || k === ':units' || k === ':version') {
      fail(lines[i].n, 'this is an ASF skeleton, not an AMC motion: give the AMC file (the motion) with its ASF');
    }
  }
  const rows: number[][] = [];
  const numbers: number[] = [];
  const starts: number[] = [];
  let row: number[] | null = null, given: Uint8Array | null = null;
  const warnings: string[] = [];
  const closeFrame = (endLine: number, last: boolean) => {
    if (!row) return;
    const missing = columns.filter((_, c) => !given![c]).map((c) => c.name);
    if (missing.length) {
      fail(last ? endLine : starts[starts.length - 1], `frame ${numbers[numbers.length - 1]} (line ${starts[starts.length - 1]}) lacks ` +
        `${missing.length > 6 ? `${missing.slice(0, 6).join(', ')} and ${missing.length - 6} more` : missing.join(', ')}` +
        (last ? ' (the file ends there: is it truncated?)' : ''));
    }
    rows.push(row);
  };
  for (; i < lines.length; i++) {
    const l = lines[i];
    const w0 = l.words[0];
    if (l.words.length === 1 && /^[+-]?\d+$/.test(w0)) {
      closeFrame(l.n, false);
      if (rows.length >= maxFrames) fail(l.n, `more than ${maxFrames} frames (the limit)`);
      const n = Number(w0);
      if (numbers.length && n !== numbers[numbers.length - 1] + 1 && warnings.length < 5) {
        warnings.push(`${fileName}:${l.n}: frame ${n} follows frame ${numbers[numbers.length - 1]} (frames are read in file order)`);
      }
      numbers.push(n); starts.push(l.n);
      row = new Array<number>(width).fill(0); given = new Uint8Array(columns.length);
      continue;
    }
    if (w0.startsWith(':')) fail(l.n, `header keyword '${w0}' after the first frame`);
    if (!row) fail(l.n, `expected a frame number before the bone values, got '${w0}'`);
    const name = w0.toLowerCase() === 'root' ? 'root' : w0;
    const c = col.get(name);
    if (c === undefined) {
      if (still.has(name) && l.words.length === 1) continue;
      fail(l.n, still.has(name)
        ? `bone '${name}' has no dof in ${skel.fileName}, but the line gives it ${l.words.length - 1} values`
        : `unknown bone '${w0}' (not in ${skel.fileName})`);
    }
    const { start, count } = columns[c!];
    if (given![c!]) fail(l.n, `bone '${name}' appears twice in frame ${numbers[numbers.length - 1]}`);
    if (l.words.length - 1 !== count) {
      fail(l.n, `bone '${name}' has ${count} dof${count === 1 ? '' : 's'} (${dofText(name)}) in ${skel.fileName}, the line gives ${l.words.length - 1} value${l.words.length === 2 ? '' : 's'}`);
    }
    for (let k = 0; k < count; k++) {
      const x = Number(l.words[k + 1]);
      if (!Number.isFinite(x)) fail(l.n, `bone '${name}' value ${k + 1}: '${l.words[k + 1]}' is not a finite number`);
      row![start + k] = x;
    }
    given![c!] = 1;
  }
  closeFrame(lines.length ? lines[lines.length - 1].n : 0, true);
  if (rows.length === 0) fail(0, 'the AMC has no frames');
  const values = new Float64Array(rows.length * width);
  rows.forEach((r, f) => values.set(r, f * width));
  return { frameCount: rows.length, angle, columns, values, width, frameNumbers: Int32Array.from(numbers), warnings };
}
