/**
 * The ASF skeleton file (Acclaim Skeleton File) -> {@link AsfSkeleton}: units, root, bones, hierarchy.
 *
 * What is read (keywords case-insensitive, `#` starts a comment, CR/LF/CRLF line ends):
 *   :version, :name                 kept as text
 *   :units  mass M / length L / angle deg|rad
 *                                   L: one file unit is 1/L inch (CMU: 0.45); angle: the unit of `axis`,
 *                                   `orientation` and `limits` here (the AMC says its own, see amc.ts)
 *   :documentation                  skipped
 *   :root   order TX TY TZ RX RY RZ (the root's AMC values, in this order), axis XYZ (the order of
 *           `orientation`), position x y z, orientation a b c
 *   :bonedata  begin id / name / direction x y z (unit vector, world frame of the rest pose) / length /
 *           axis a b c XYZ (the bone's local frame C, Euler angles applied in that order) / dof rx ry rz
 *           (the bone's AMC values, in this order) / limits (lo hi) per dof / end
 *   :hierarchy begin  parent child child ...  end
 * Lengths stay in file units and angles become radians; nothing is interpreted here beyond that (read.ts
 * builds the motion).
 */
import { AsfError } from './errors.js';

/** A degree of freedom: a rotation about, or a translation along, a local axis, or a length change (`l`). */
export type AsfDof = 'rx' | 'ry' | 'rz' | 'tx' | 'ty' | 'tz' | 'l';
const DOFS: readonly string[] = ['rx', 'ry', 'rz', 'tx', 'ty', 'tz', 'l'];

/** One `begin ... end` block of `:bonedata`. */
export interface AsfBone {
  id: number | null;
  name: string;
  /** Unit direction `[3]` in the world frame of the rest pose. */
  direction: [number, number, number];
  /** Length in file units. */
  length: number;
  /** The local frame C as Euler angles `[3]` about x, y, z in radians, applied in `axisOrder` (e.g. 'XYZ': x first). */
  axis: [number, number, number];
  axisOrder: string;
  /** The bone's AMC values in this order (empty for a bone that does not move). */
  dof: AsfDof[];
  /** `[lo, hi]` per dof, radians for rotations, file units for translations (parsed, not enforced). */
  limits: [number, number][];
  /** 1-based line of the bone's `begin`. */
  line: number;
}

/** The `:root` section. */
export interface AsfRoot {
  /** The root's AMC values in this order (lower case: tx ty tz rx ry rz). */
  order: AsfDof[];
  /** Order of the `orientation` angles, e.g. 'XYZ'. */
  axisOrder: string;
  /** Rest position `[3]` in file units. */
  position: [number, number, number];
  /** Rest orientation `[3]`: angles about x, y, z in radians, applied in `axisOrder`. */
  orientation: [number, number, number];
}

/** A parsed ASF file. */
export interface AsfSkeleton {
  fileName: string;
  version: string | null;
  name: string | null;
  /** `length`: one file unit is 1/length inch; `angle`: the unit the ASF (and by default the AMC) writes angles in. */
  units: { mass: number; length: number; angle: 'deg' | 'rad' };
  root: AsfRoot;
  /** Bones in file order. */
  bones: AsfBone[];
  /** Child names of each bone name (and of `root`), in the order `:hierarchy` lists them. */
  children: Map<string, string[]>;
  warnings: string[];
}

interface Line { n: number; words: string[]; text: string }

/** Non-empty lines without comments, split into words, with their 1-based numbers. */
export function asfLines(text: string): Line[] {
  const out: Line[] = [];
  const raw = text.split(/\r\n|\r|\n/);
  for (let i = 0; i < raw.length; i++) {
    // The spec makes commas (and parentheses, kept here for `limits`) whitespace.
    const t = raw[i].replace(/#.*$/, '').replace(/,/g, ' ').trim();
    if (t) out.push({ n: i + 1, words: t.split(/\s+/), text: t });
  }
  return out;
}

/** A finite number from a word, or an AsfError at the line naming what it should be. */
export function numberAt(fileName: string, line: number, word: string | undefined, what: string): number {
  const x = word === undefined ? NaN : Number(word);
  if (word === undefined) throw new AsfError(fileName, line, `${what}: missing value`);
  if (!Number.isFinite(x)) throw new AsfError(fileName, line, `${what}: '${word}' is not a finite number`);
  return x;
}

function vec3(fileName: string, l: Line, from: number, what: string, k = 1): [number, number, number] {
  return [0, 1, 2].map((i) => numberAt(fileName, l.n, l.words[from + i], what) * k) as [number, number, number];
}

function axisOrder(fileName: string, l: Line, word: string | undefined, what: string): string {
  const o = (word ?? '').toUpperCase();
  if (!/^[XYZ]{3}$/.test(o) || new Set(o).size !== 3) throw new AsfError(fileName, l.n, `${what}: expected an axis order like XYZ, got '${word ?? ''}'`);
  return o;
}

/**
 * Parse an ASF skeleton file.
 * @param text the whole file
 * @param fileName named in every error
 * @throws {AsfError} naming the file and line: an AMC where the ASF belongs, a missing section or bone field,
 *   a bad number, an unknown dof, a bone block left open (truncated file), an unknown or repeated name in
 *   `:hierarchy`, a bone that is not in the hierarchy
 */
export function parseAsf(text: string, fileName: string): AsfSkeleton {
  const lines = asfLines(text);
  const fail = (line: number, reason: string): never => { throw new AsfError(fileName, line, reason); };
  if (lines.length === 0) fail(0, 'the ASF file is empty');
  const first = lines[0].words[0].toLowerCase();
  if (first === ':fully-specified' || first === ':degrees' || first === ':radians' || /^\d+$/.test(first)) {
    fail(lines[0].n, 'this is an AMC motion, not an ASF skeleton: give the ASF file (the skeleton) first and this AMC as the motion');
  }
  const skel: AsfSkeleton = {
    fileName, version: null, name: null, units: { mass: 1, length: 1, angle: 'deg' },
    root: { order: [], axisOrder: 'XYZ', position: [0, 0, 0], orientation: [0, 0, 0] },
    bones: [], children: new Map(), warnings: [],
  };
  let rootSeen = false, bonesSeen = false, hierarchySeen = false;
  let rootOrientation: [number, number, number] = [0, 0, 0];
  let i = 0;
  const section = (): Line[] => {
    const out: Line[] = [];
    while (i < lines.length && !lines[i].words[0].startsWith(':')) out.push(lines[i++]);
    return out;
  };
  while (i < lines.length) {
    const l = lines[i++];
    const key = l.words[0].toLowerCase();
    if (!key.startsWith(':')) fail(l.n, `expected a keyword such as :units, :root, :bonedata or :hierarchy, got '${l.words[0]}'`);
    const body = key === ':version' || key === ':name' ? [] : section();
    switch (key) {
      case ':version': skel.version = l.words.slice(1).join(' ') || null; break;
      case ':name': skel.name = l.words.slice(1).join(' ') || null; break;
      case ':documentation': break;
      case ':units': readUnits(skel, [...(l.words.length > 1 ? [{ ...l, words: l.words.slice(1) }] : []), ...body]); break;
      case ':root': {
        rootSeen = true;
        for (const r of body) {
          const k = r.words[0].toLowerCase();
          if (k === 'order') {
            skel.root.order = r.words.slice(1).map((w) => dofOf(fileName, r.n, w, 'root order'));
          } else if (k === 'axis') skel.root.axisOrder = axisOrder(fileName, r, r.words[1], 'root axis');
          else if (k === 'position') skel.root.position = vec3(fileName, r, 1, 'root position');
          else if (k === 'orientation') rootOrientation = vec3(fileName, r, 1, 'root orientation');
          else skel.warnings.push(`${fileName}:${r.n}: unknown :root field '${r.words[0]}' ignored`);
        }
        break;
      }
      case ':bonedata': bonesSeen = true; readBones(skel, body, fail); break;
      case ':hierarchy': hierarchySeen = true; readHierarchy(skel, body, fail); break;
      default: skel.warnings.push(`${fileName}:${l.n}: unknown section '${l.words[0]}' ignored`);
    }
  }
  if (!rootSeen) fail(0, 'the ASF has no :root section (is it truncated?)');
  if (!bonesSeen) fail(0, 'the ASF has no :bonedata section (is it truncated?)');
  if (!hierarchySeen) fail(0, 'the ASF has no :hierarchy section (is it truncated?)');
  const k = skel.units.angle === 'deg' ? Math.PI / 180 : 1;
  skel.root.orientation = rootOrientation.map((x) => x * k) as [number, number, number];
  for (const b of skel.bones) {
    b.axis = b.axis.map((x) => x * k) as [number, number, number];
    b.limits = b.limits.map(([lo, hi], d) => (b.dof[d]?.startsWith('r') ? [lo * k, hi * k] : [lo, hi]));
  }
  checkTree(skel, fail);
  return skel;
}

function dofOf(fileName: string, line: number, word: string, what: string): AsfDof {
  const d = word.toLowerCase();
  if (!DOFS.includes(d)) throw new AsfError(fileName, line, `${what}: unknown degree of freedom '${word}' (use rx ry rz tx ty tz l)`);
  return d as AsfDof;
}

function readUnits(skel: AsfSkeleton, body: Line[]): void {
  const { fileName } = skel;
  for (const u of body) {
    const k = u.words[0].toLowerCase();
    if (k === 'mass') skel.units.mass = numberAt(fileName, u.n, u.words[1], 'units mass');
    else if (k === 'length') {
      const L = numberAt(fileName, u.n, u.words[1], 'units length');
      if (!(L > 0)) throw new AsfError(fileName, u.n, `units length must be positive, got ${u.words[1]}`);
      skel.units.length = L;
    } else if (k === 'angle') {
      const a = (u.words[1] ?? '').toLowerCase();
      if (a !== 'deg' && a !== 'rad') throw new AsfError(fileName, u.n, `units angle must be deg or rad, got '${u.words[1] ?? ''}'`);
      skel.units.angle = a;
    } else skel.warnings.push(`${fileName}:${u.n}: unknown unit '${u.words[0]}' ignored`);
  }
}

function readBones(skel: AsfSkeleton, body: Line[], fail: (line: number, reason: string) => never): void {
  const { fileName } = skel;
  let j = 0;
  const names = new Set<string>();
  while (j < body.length) {
    const begin = body[j++];
    if (begin.words[0].toLowerCase() !== 'begin') fail(begin.n, `expected 'begin' of a bone, got '${begin.words[0]}'`);
    let name: string | null = null, id: number | null = null, length: number | null = null;
    let direction: [number, number, number] | null = null;
    let axis: [number, number, number] = [0, 0, 0], order = 'XYZ';
    let dof: AsfDof[] = [];
    const limits: [number, number][] = [];
    let ended = false, limitsLine = 0;
    while (j < body.length) {
      const l = body[j++];
      const k = l.words[0].toLowerCase();
      if (k === 'end') { ended = true; break; }
      if (k === 'begin') fail(l.n, `'begin' inside the bone block begun at line ${begin.n} (missing 'end')`);
      if (k === 'id') id = numberAt(fileName, l.n, l.words[1], 'bone id');
      else if (k === 'name') {
        name = l.words[1] ?? fail(l.n, 'bone name: missing');
        if (name.toLowerCase() === 'root') fail(l.n, "a bone cannot be named 'root' (the root is the :root section)");
        if (names.has(name)) fail(l.n, `bone '${name}' is defined twice`);
        names.add(name);
      } else if (k === 'direction') direction = vec3(fileName, l, 1, 'bone direction');
      else if (k === 'length') {
        length = numberAt(fileName, l.n, l.words[1], 'bone length');
        if (length < 0) fail(l.n, `bone length must not be negative, got ${l.words[1]}`);
      } else if (k === 'axis') { axis = vec3(fileName, l, 1, 'bone axis'); order = axisOrder(fileName, l, l.words[4], 'bone axis'); }
      else if (k === 'dof') dof = l.words.slice(1).map((w) => dofOf(fileName, l.n, w, `bone '${name ?? '?'}' dof`));
      else if (k === 'limits' || (k.startsWith('(') && limitsLine)) {
        if (k === 'limits') limitsLine = l.n;
        const text = k === 'limits' ? l.text.slice(l.words[0].length) : l.text;
        for (const m of text.matchAll(/\(\s*([^\s()]+)\s+([^\s()]+)\s*\)/g)) {
          const lim = (w: string) => (/^-?inf$/i.test(w) ? (w.startsWith('-') ? -Infinity : Infinity) : numberAt(fileName, l.n, w, 'bone limits'));
          limits.push([lim(m[1]), lim(m[2])]);
        }
        continue;
      } else if (k !== 'bodymass' && k !== 'cofmass') skel.warnings.push(`${fileName}:${l.n}: unknown bone field '${l.words[0]}' ignored`);
      limitsLine = 0;
    }
    if (!ended) fail(begin.n, `the file ends inside the bone block begun here (no 'end'; is the file truncated?)`);
    if (name === null) fail(begin.n, 'the bone block has no name');
    if (direction === null) fail(begin.n, `bone '${name}' has no direction`);
    if (length === null) fail(begin.n, `bone '${name}' has no length`);
    const norm = Math.hypot(direction![0], direction![1], direction![2]);
    if (!(norm > 0) && length! > 0) fail(begin.n, `bone '${name}' has a zero direction`);
    const unit = (norm > 0 ? direction!.map((x) => x / norm) : [0, 0, 0]) as [number, number, number];
    if (limits.length && limits.length !== dof.length) {
      skel.warnings.push(`${fileName}:${begin.n}: bone '${name}' has ${dof.length} dofs and ${limits.length} limits (limits are not used)`);
    }
    skel.bones.push({ id, name: name!, direction: unit, length: length!, axis, axisOrder: order, dof, limits, line: begin.n });
  }
}

function readHierarchy(skel: AsfSkeleton, body: Line[], fail: (line: number, reason: string) => never): void {
  const known = new Set(['root', ...skel.bones.map((b) => b.name)]);
  const parentOf = new Map<string, string>();
  let open = false, closed = false;
  for (const l of body) {
    const k = l.words[0].toLowerCase();
    if (k === 'begin') { open = true; continue; }
    if (k === 'end') { closed = true; break; }
    if (!open) fail(l.n, `expected 'begin' of the hierarchy, got '${l.words[0]}'`);
    const [parent, ...kids] = l.words;
    const name = (w: string) => (w.toLowerCase() === 'root' ? 'root' : w);
    const p = name(parent);
    if (!known.has(p)) fail(l.n, `hierarchy: unknown bone '${parent}' (not in :bonedata)`);
    for (const kw of kids) {
      const c = name(kw);
      if (!known.has(c)) fail(l.n, `hierarchy: unknown bone '${kw}' (not in :bonedata)`);
      if (c === 'root') fail(l.n, 'hierarchy: the root cannot be a child');
      if (parentOf.has(c)) fail(l.n, `hierarchy: bone '${c}' already hangs from '${parentOf.get(c)}'`);
      parentOf.set(c, p);
      if (!skel.children.has(p)) skel.children.set(p, []);
      skel.children.get(p)!.push(c);
    }
  }
  if (!closed) fail(body.length ? body[body.length - 1].n : 0, "the :hierarchy has no 'end' (is the file truncated?)");
}

/** Every bone must hang from the root, once (no cycles). */
function checkTree(skel: AsfSkeleton, fail: (line: number, reason: string) => never): void {
  const seen = new Set<string>(['root']);
  const stack = ['root'];
  while (stack.length) {
    for (const c of skel.children.get(stack.pop()!) ?? []) {
      if (seen.has(c)) fail(0, `hierarchy: bone '${c}' is reached twice (a cycle)`);
      seen.add(c);
      stack.push(c);
    }
  }
  for (const b of skel.bones) if (!seen.has(b.name)) fail(b.line, `bone '${b.name}' is not connected to the root in :hierarchy`);
}
