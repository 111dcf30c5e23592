/**
 * REFERENCE ONLY (tests, tools/bench/stages.ts): src/bvh/parse.ts as it was at commit cb4dc33, before the speed
 * work, kept verbatim (only import paths and this note changed). Do not edit or speed up this file.
 */
/**
 * BVH reader: one pass over the text with a hand-written scanner that tracks line numbers.
 *
 * The hierarchy is small and is read token by token. The MOTION block can be hundreds of megabytes, so it is
 * never split into strings: numbers are parsed straight from the character codes into one Float64Array of
 * `Frames x channels` values, and every frame must sit on its own line (that is what lets a short or long
 * line be named precisely).
 */
import { BvhError } from '../../src/bvh/errors.js';
import type { BvhFile, BvhJoint, ChannelName } from '../../src/bvh/types.js';

/** Options of {@link parseBvh}. */
export interface ParseBvhOptions {
  /** Shown in error messages (`<fileName>:<line>: ...`); defaults to `'<input>'`. */
  fileName?: string;
  /**
   * Largest `Frames:` accepted (default {@link MAX_BVH_FRAMES}); a larger header fails at once, before any
   * frame is read, naming the limit. Pass `Infinity` to lift it.
   */
  maxFrames?: number;
  /** Largest number of joints accepted (default {@link MAX_BVH_JOINTS}); pass `Infinity` to lift it. */
  maxJoints?: number;
}

/**
 * The default joint limit of {@link parseBvh}: 20,000 joints. Real rigs have tens to a few hundred (with
 * fingers and face); a file past the limit (a runaway generator, a damaged file) fails at its line at once,
 * instead of taking seconds per stage to map.
 */
export const MAX_BVH_JOINTS = 20_000;

/**
 * The default frame limit of {@link parseBvh}: 300,000 frames (about 42 minutes at 120 fps). It keeps one clip's
 * whole pipeline (values, rotations, the canonical clip, the written file) within about 3 GB; see the README
 * ("Limits").
 */
export const MAX_BVH_FRAMES = 300_000;

const CHANNEL_NAMES: Record<string, ChannelName> = {
  xposition: 'Xposition', yposition: 'Yposition', zposition: 'Zposition',
  xrotation: 'Xrotation', yrotation: 'Yrotation', zrotation: 'Zrotation',
};

// Exact powers of ten up to 1e22: mantissa (< 2^53) times or divided by one of these is correctly rounded.
const POW10 = new Float64Array(23);
for (let i = 0, p = 1; i < 23; i++, p *= 10) POW10[i] = p;

const CH_NL = 10, CH_CR = 13, CH_SP = 32, CH_TAB = 9, CH_VT = 11, CH_FF = 12;
const CH_LBRACE = 123, CH_RBRACE = 125;

/** Space or tab or other same-line whitespace (not a line break). */
function isBlank(c: number): boolean {
  return c === CH_SP || c === CH_TAB || c === CH_VT || c === CH_FF;
}

/** Any whitespace, line breaks included. */
function isSpace(c: number): boolean {
  return c === CH_SP || c === CH_TAB || c === CH_NL || c === CH_CR || c === CH_VT || c === CH_FF;
}

/** Short, quoted, printable form of a token for messages (random bytes stay readable). */
function show(tok: string): string {
  const t = tok.length > 40 ? tok.slice(0, 40) + '...' : tok;
  return JSON.stringify(t);
}

interface Token { text: string; line: number }

/** Result of parsing one number token; `kind` explains a failure. */
const enum NumKind { Ok, NotNumber, NaN, Infinite }

/**
 * Parse the number in text[start, end) with the BVH grammar `[+-]digits[.digits][(e|E)[+-]digits]`
 * (also `.5`, `5.`). Returns the value in `numOut[0]` and the kind of failure otherwise.
 */
function parseNumber(s: string, start: number, end: number, numOut: Float64Array): NumKind {
  let i = start;
  let c = s.charCodeAt(i);
  let neg = false;
  if (c === 45 /* - */) { neg = true; i++; } else if (c === 43 /* + */) i++;
  let mant = 0, sig = 0, frac = 0, nd = 0;
  let exact = true;
  while (i < end) {
    c = s.charCodeAt(i) - 48;
    if (c < 0 || c > 9) break;
    if (sig > 0 || c > 0) { if (sig < 15) mant = mant * 10 + c; else exact = false; sig++; }
    nd++; i++;
  }
  if (i < end && s.charCodeAt(i) === 46 /* . */) {
    i++;
    while (i < end) {
      c = s.charCodeAt(i) - 48;
      if (c < 0 || c > 9) break;
      if (sig > 0 || c > 0) { if (sig < 15) { mant = mant * 10 + c; frac++; } else exact = false; sig++; }
      else frac++;
      nd++; i++;
    }
  }
  if (nd === 0) return classify(s, start, end);
  let exp = 0;
  if (i < end) {
    c = s.charCodeAt(i);
    if (c !== 101 && c !== 69) return classify(s, start, end);
    i++;
    let eneg = false;
    c = s.charCodeAt(i);
    if (c === 45) { eneg = true; i++; } else if (c === 43) i++;
    let ed = 0;
    while (i < end) {
      c = s.charCodeAt(i) - 48;
      if (c < 0 || c > 9) break;
      if (exp < 100000) exp = exp * 10 + c;
      ed++; i++;
    }
    if (ed === 0 || i !== end) return classify(s, start, end);
    if (eneg) exp = -exp;
  }
  const e10 = exp - frac;
  let v: number;
  if (exact && e10 >= -22 && e10 <= 22) {
    v = e10 < 0 ? mant / POW10[-e10] : mant * POW10[e10];
    if (neg) v = -v;
  } else {
    // Rare (long mantissas, big exponents): let the engine round the already validated text.
    v = Number(s.slice(start, end));
  }
  if (!Number.isFinite(v)) return NumKind.Infinite;
  numOut[0] = v;
  return NumKind.Ok;
}

/** Why a token is not a number: NaN spellings and infinity spellings get their own messages. */
function classify(s: string, start: number, end: number): NumKind {
  const t = s.slice(start, Math.min(end, start + 64)).toLowerCase();
  if (/nan|#ind|#qnan|#snan/.test(t)) return NumKind.NaN;
  if (/^[+-]?(inf|infinity|1\.#inf\w*)$/.test(t)) return NumKind.Infinite;
  return NumKind.NotNumber;
}

/** The scanner over the whole text: position and 1-based line. */
class Scanner {
  pos = 0;
  line = 1;
  readonly n: number;
  constructor(readonly s: string, readonly fileName: string) {
    this.n = s.length;
    if (s.charCodeAt(0) === 0xfeff) this.pos = 1; // UTF-8 byte order mark
  }

  fail(line: number, reason: string): never {
    throw new BvhError(this.fileName, line, reason);
  }

  /** Consume one line break at `pos` (LF, CRLF or a lone CR) and count it. */
  private newline(): void {
    const c = this.s.charCodeAt(this.pos);
    if (c === CH_CR && this.s.charCodeAt(this.pos + 1) === CH_NL) this.pos += 2;
    else this.pos++;
    this.line++;
  }

  /** Skip whitespace including line breaks. */
  skipSpace(): void {
    const s = this.s;
    while (this.pos < this.n) {
      const c = s.charCodeAt(this.pos);
      if (c === CH_NL || c === CH_CR) this.newline();
      else if (isBlank(c)) this.pos++;
      else break;
    }
  }

  /** Skip blanks on the current line only. */
  skipBlanks(): void {
    while (this.pos < this.n && isBlank(this.s.charCodeAt(this.pos))) this.pos++;
  }

  atLineEnd(): boolean {
    if (this.pos >= this.n) return true;
    const c = this.s.charCodeAt(this.pos);
    return c === CH_NL || c === CH_CR;
  }

  /** Next whitespace-separated token (braces are tokens of their own), or null at the end of the text. */
  token(): Token | null {
    this.skipSpace();
    if (this.pos >= this.n) return null;
    const s = this.s, start = this.pos, line = this.line;
    const c0 = s.charCodeAt(start);
    if (c0 === CH_LBRACE || c0 === CH_RBRACE) {
      this.pos++;
      return { text: s[start], line };
    }
    let p = start;
    while (p < this.n) {
      const c = s.charCodeAt(p);
      if (isSpace(c) || c === CH_LBRACE || c === CH_RBRACE) break;
      p++;
    }
    this.pos = p;
    return { text: s.slice(start, p), line };
  }

  /** Next token on the current line, or null when the line ends first. */
  tokenOnLine(): Token | null {
    this.skipBlanks();
    if (this.atLineEnd()) return null;
    return this.token();
  }

  /** The rest of the current line, trimmed (joint names may contain spaces). */
  restOfLine(): string {
    const s = this.s;
    let p = this.pos;
    while (p < this.n) {
      const c = s.charCodeAt(p);
      if (c === CH_NL || c === CH_CR) break;
      p++;
    }
    const r = s.slice(this.pos, p).trim();
    this.pos = p;
    return r;
  }
}

interface OpenJoint { index: number; line: number; hasOffset: boolean; hasChannels: boolean }

/**
 * Parse a BVH file.
 *
 * Accepts any rotation order and any subset of the six channels per joint (in any order), position channels
 * on any joint, several End Sites per joint, names with spaces, colons or prefixes (the name is the rest of the
 * line after `ROOT`/`JOINT`, trimmed), LF, CRLF or CR line ends, tabs, a byte order mark, keywords in any case,
 * and `Frames:`/`Frame Time:` with or without a space before the number. Each frame must be on its own line.
 * Well-formed frame lines beyond the declared `Frames:` count are ignored and reported in `warnings`.
 *
 * The steps: {@link readHierarchyKeyword}, {@link readHierarchy} (the joints), {@link readMotionHeader}
 * (`Frames:`, `Frame Time:`), {@link readFrames} (the values) and {@link readExtraFrameLines}.
 *
 * @param text the whole file
 * @param options `fileName` for error messages
 * @returns the hierarchy and the raw values (file units, degrees), row-major `[frameCount, channelCount]`
 * @throws {BvhError} for any malformed input, with the 1-based line and a message
 *   `<file>:<line>: <what was expected/found>`
 */
export function parseBvh(text: string, options: ParseBvhOptions = {}): BvhFile {
  const sc: Scanner = new Scanner(text, options.fileName ?? '<input>');
  readHierarchyKeyword(sc, text);
  const { joints, channelCount } = readHierarchy(sc, options.maxJoints ?? MAX_BVH_JOINTS);
  const { frameCount, frameTime, line } = readMotionHeader(sc, options.maxFrames ?? MAX_BVH_FRAMES);
  if (channelCount === 0) sc.fail(line, 'the hierarchy has no CHANNELS, so there is no motion to read');
  const values = readFrames(sc, frameCount, channelCount, joints);
  const extra = readExtraFrameLines(sc, frameCount, channelCount);
  const file: BvhFile = { joints, frameCount, frameTime, channelCount, values };
  if (extra > 0) {
    file.warnings = [`${sc.fileName}: ${extra} frame line(s) after the ${frameCount} declared by "Frames:" were ignored`];
  }
  return file;
}

/** Reads the first token, which must be `HIERARCHY` (a UTF-16 text read as 8-bit gets its own message). */
function readHierarchyKeyword(sc: Scanner, text: string): void {
  const first = sc.token();
  if (first === null) sc.fail(1, 'empty file: expected "HIERARCHY"');
  if (looksUtf16(text)) {
    sc.fail(1, 'the file is UTF-16 text (a NUL byte between letters): decode it first (decodeBvhBytes) or save it as UTF-8');
  }
  if (first.text.toUpperCase() !== 'HIERARCHY') {
    sc.fail(first.line, `not a BVH file: expected "HIERARCHY", found ${show(first.text)}`);
  }
}

/** Scratch output of {@link parseNumber} for the header's numbers. */
const HEADER_NUM = new Float64Array(1);

/** Reads one number token for `what` (a header value, an OFFSET component); returns it. */
function readNumber(sc: Scanner, what: string): number {
  const t = sc.token();
  if (t === null) sc.fail(sc.line, `unexpected end of file: expected a number for ${what}`);
  if (t.text === '{' || t.text === '}') sc.fail(t.line, `expected a number for ${what}, found ${show(t.text)}`);
  const k = parseNumber(t.text, 0, t.text.length, HEADER_NUM);
  if (k === NumKind.Ok) return HEADER_NUM[0];
  if (k === NumKind.NaN) sc.fail(t.line, `NaN value ${show(t.text)} for ${what}`);
  if (k === NumKind.Infinite) sc.fail(t.line, `infinite or out-of-range value ${show(t.text)} for ${what}`);
  return sc.fail(t.line, `expected a number for ${what}, found ${show(t.text)}`);
}

/** Reads the three numbers after an OFFSET keyword; returns them (file units). */
function readOffset(sc: Scanner, what: string): [number, number, number] {
  return [readNumber(sc, `the OFFSET of ${what}`), readNumber(sc, `the OFFSET of ${what}`), readNumber(sc, `the OFFSET of ${what}`)];
}

/** Reads the rest of a `CHANNELS n name...` line of `joint`; returns the channel names in file order. */
function readChannels(sc: Scanner, keywordLine: number, joint: BvhJoint): ChannelName[] {
  const ct = sc.tokenOnLine();
  if (ct === null) sc.fail(keywordLine, `expected the channel count after CHANNELS in joint ${show(joint.name)}`);
  if (!/^\+?\d{1,3}$/.test(ct.text)) {
    sc.fail(ct.line, `expected the channel count after CHANNELS, found ${show(ct.text)}`);
  }
  const declared = parseInt(ct.text, 10);
  const chans: ChannelName[] = [];
  for (let nt = sc.tokenOnLine(); nt !== null; nt = sc.tokenOnLine()) {
    const ch = CHANNEL_NAMES[nt.text.toLowerCase()];
    if (ch === undefined) {
      sc.fail(nt.line, `unknown channel name ${show(nt.text)} in joint ${show(joint.name)} ` +
        '(expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)');
    }
    if (chans.includes(ch)) sc.fail(nt.line, `channel ${ch} listed twice in joint ${show(joint.name)}`);
    chans.push(ch);
  }
  if (chans.length !== declared) {
    sc.fail(keywordLine, `CHANNELS count mismatch in joint ${show(joint.name)}: ` +
      `declares ${declared} channels but lists ${chans.length}`);
  }
  return chans;
}

/** Reads an `End Site { OFFSET x y z }` block of `joint` after its `End` keyword; returns the offset. */
function readEndSite(sc: Scanner, keywordLine: number, joint: BvhJoint): [number, number, number] {
  const site = sc.tokenOnLine();
  if (site === null || site.text.toUpperCase() !== 'SITE') {
    sc.fail(keywordLine, `expected "End Site", found ${show('End' + (site ? ' ' + site.text : ''))}`);
  }
  // Some exporters name their end sites ("End Site Head_end"); the name is not kept.
  const rest = sc.restOfLine();
  if (!rest.endsWith('{')) {
    const b = sc.token();
    if (b === null) sc.fail(sc.line, 'unexpected end of file: expected "{" after "End Site"');
    if (b.text !== '{') sc.fail(b.line, `expected "{" after "End Site", found ${show(b.text)}`);
  }
  const o = sc.token();
  if (o === null) sc.fail(sc.line, 'unexpected end of file in an End Site: expected OFFSET');
  if (o.text.toUpperCase() !== 'OFFSET') sc.fail(o.line, `expected OFFSET in End Site, found ${show(o.text)}`);
  const offset = readOffset(sc, `an End Site of ${show(joint.name)}`);
  const c = sc.token();
  if (c === null) sc.fail(sc.line, 'unexpected end of file: expected "}" closing the End Site');
  if (c.text !== '}') sc.fail(c.line, `expected "}" closing the End Site of ${show(joint.name)}, found ${show(c.text)}`);
  return offset;
}

/**
 * Reads `ROOT` and every joint block, iteratively (deeply nested fuzzed files must not overflow the call
 * stack), up to the last closing brace; returns the joints in file order and the number of channels per frame.
 */
function readHierarchy(sc: Scanner, maxJoints: number): { joints: BvhJoint[]; channelCount: number } {
  const joints: BvhJoint[] = [];
  const nameLine = new Map<string, number>();
  const stack: OpenJoint[] = [];
  let channelStart = 0;

  /** Reads a joint name and the opening brace after it (which may end the name line), and opens the joint. */
  const openJoint = (keyword: string, kwLine: number, parent: number): void => {
    let name = sc.restOfLine();
    let braceOnLine = false;
    if (name.endsWith('{')) { name = name.slice(0, -1).trimEnd(); braceOnLine = true; }
    if (name.length === 0) sc.fail(kwLine, `${keyword} without a name`);
    if (joints.length >= maxJoints) {
      sc.fail(kwLine, `more than ${maxJoints} joints, the limit per file (real rigs have a few hundred at most); ` +
        'the file is damaged, or pass a larger maxJoints to parseBvh');
    }
    const prev = nameLine.get(name);
    if (prev !== undefined) sc.fail(kwLine, `duplicate joint name ${show(name)} (first defined at line ${prev})`);
    nameLine.set(name, kwLine);
    if (!braceOnLine) {
      const b = sc.token();
      if (b === null) sc.fail(sc.line, `unexpected end of file: expected "{" after ${keyword} ${show(name)}`);
      if (b.text !== '{') sc.fail(b.line, `expected "{" after ${keyword} ${show(name)}, found ${show(b.text)}`);
    }
    joints.push({ name, parent, offset: [0, 0, 0], channels: [], channelStart, endSites: [], line: kwLine });
    stack.push({ index: joints.length - 1, line: kwLine, hasOffset: false, hasChannels: false });
  };

  const unclosed = (): string => {
    const top = stack[stack.length - 1];
    return `${stack.length} unclosed "{" (innermost: joint ${show(joints[top.index].name)} opened at line ${top.line})`;
  };

  const rootTok = sc.token();
  if (rootTok === null) sc.fail(sc.line, 'unexpected end of file: expected "ROOT" after "HIERARCHY"');
  if (rootTok.text.toUpperCase() !== 'ROOT') sc.fail(rootTok.line, `expected "ROOT", found ${show(rootTok.text)}`);
  openJoint('ROOT', rootTok.line, -1);

  while (stack.length > 0) {
    const top = stack[stack.length - 1];
    const joint = joints[top.index];
    const t = sc.token();
    if (t === null) sc.fail(sc.line, `unexpected end of file in the hierarchy: ${unclosed()}`);
    const kw = t.text.toUpperCase();
    if (kw === 'OFFSET') {
      if (top.hasOffset) sc.fail(t.line, `second OFFSET in joint ${show(joint.name)}`);
      joint.offset = readOffset(sc, `joint ${show(joint.name)}`);
      top.hasOffset = true;
    } else if (kw === 'CHANNELS') {
      if (top.hasChannels) sc.fail(t.line, `second CHANNELS in joint ${show(joint.name)}`);
      if (joints.length - 1 > top.index) {
        sc.fail(t.line, `CHANNELS of joint ${show(joint.name)} must come before its child joints`);
      }
      joint.channels = readChannels(sc, t.line, joint);
      joint.channelStart = channelStart;
      channelStart += joint.channels.length;
      top.hasChannels = true;
    } else if (kw === 'JOINT') {
      if (!top.hasOffset) sc.fail(t.line, `joint ${show(joint.name)} has no OFFSET before its first child`);
      openJoint('JOINT', t.line, top.index);
    } else if (kw === 'END') {
      joint.endSites.push(readEndSite(sc, t.line, joint));
    } else if (t.text === '}') {
      if (!top.hasOffset) sc.fail(t.line, `joint ${show(joint.name)} (line ${top.line}) has no OFFSET`);
      stack.pop();
    } else if (kw === 'MOTION') {
      sc.fail(t.line, `unbalanced braces: MOTION reached with ${unclosed()}`);
    } else if (kw === 'ROOT') {
      sc.fail(t.line, `unexpected ROOT inside joint ${show(joint.name)}`);
    } else {
      sc.fail(t.line, `expected OFFSET, CHANNELS, JOINT, End Site or "}" in joint ${show(joint.name)}, ` +
        `found ${show(t.text)}`);
    }
  }
  return { joints, channelCount: channelStart };
}

/**
 * Reads `MOTION`, `Frames: N` and `Frame Time: t`; returns the frame count, the frame time (seconds) and the
 * line of `Frame Time:` (for messages about what follows).
 */
function readMotionHeader(sc: Scanner, maxFrames: number): { frameCount: number; frameTime: number; line: number } {
  const m = sc.token();
  if (m === null) sc.fail(sc.line, 'no motion: the file ends after the hierarchy (expected "MOTION")');
  const mk = m.text.toUpperCase();
  if (m.text === '}') sc.fail(m.line, 'unbalanced braces: "}" after the root joint was closed');
  if (mk === 'ROOT') sc.fail(m.line, 'only one ROOT is supported: found a second ROOT');
  if (mk !== 'MOTION') sc.fail(m.line, `expected "MOTION" after the hierarchy, found ${show(m.text)}`);
  sc.restOfLine(); // e.g. "MOTION animation_0" from some exporters

  sc.skipSpace();
  if (sc.pos >= sc.n) sc.fail(sc.line, 'no motion: expected "Frames:" after MOTION');
  const framesLine = sc.line;
  const framesText = sc.restOfLine();
  const fm = /^frames\s*:?\s*(\S*)\s*$/i.exec(framesText);
  if (!fm) sc.fail(framesLine, `expected "Frames: <count>", found ${show(framesText)}`);
  if (!/^\+?\d+$/.test(fm[1])) {
    sc.fail(framesLine, `expected a whole number of frames after "Frames:", found ${show(fm[1])}`);
  }
  const frameCount = Number(fm[1].replace('+', ''));
  if (frameCount === 0) sc.fail(framesLine, 'no motion: "Frames: 0"');
  if (!Number.isSafeInteger(frameCount)) sc.fail(framesLine, `frame count ${show(fm[1])} is too large`);
  if (frameCount > maxFrames) {
    sc.fail(framesLine, `"Frames: ${frameCount}" is above the limit of ${maxFrames} frames per clip; split the clip ` +
      '(or, in the library, pass a larger maxFrames to parseBvh)');
  }

  sc.skipSpace();
  if (sc.pos >= sc.n) sc.fail(sc.line, 'unexpected end of file: expected "Frame Time:"');
  const ftLine = sc.line;
  const ftText = sc.restOfLine();
  const tm = /^frame\s*time\s*:?\s*(\S*)\s*$/i.exec(ftText);
  if (!tm) sc.fail(ftLine, `expected "Frame Time: <seconds>", found ${show(ftText)}`);
  const num = new Float64Array(1);
  const ftk = tm[1].length ? parseNumber(tm[1], 0, tm[1].length, num) : NumKind.NotNumber;
  if (ftk !== NumKind.Ok) sc.fail(ftLine, `expected a number of seconds after "Frame Time:", found ${show(tm[1])}`);
  const frameTime = num[0];
  if (!(frameTime > 0)) sc.fail(ftLine, `frame time must be greater than 0, found ${show(tm[1])}`);
  if (!Number.isFinite(1 / frameTime)) sc.fail(ftLine, `frame time ${show(tm[1])} is too small (infinite frame rate)`);
  return { frameCount, frameTime, line: ftLine };
}

/**
 * Whether a text is UTF-16 read as if it were 8-bit: a byte order mark read as Latin-1 (U+FFFD pairs or
 * `\u00ff\u00fe`), or NUL characters among the first letters (ASCII in UTF-16 has a zero byte per letter).
 */
function looksUtf16(text: string): boolean {
  const head = text.slice(0, 64);
  if (/^(\ufffd\ufffd|\u00ff\u00fe|\u00fe\u00ff)/.test(head)) return true;
  let nul = 0;
  for (let i = 0; i < head.length; i++) if (head.charCodeAt(i) === 0) nul++;
  return nul >= 4 && nul >= head.length / 4;
}

/** Name the joint and channel of value `i` of a frame, for messages. */
function describeChannel(joints: BvhJoint[], i: number): string {
  for (const j of joints) {
    if (i >= j.channelStart && i < j.channelStart + j.channels.length) {
      return `${j.name} ${j.channels[i - j.channelStart]}`;
    }
  }
  return '?';
}

/** The first position at or after `p` that is not a blank (space, tab, ...) on the current line. */
function skipBlanksAt(s: string, p: number, n: number): number {
  while (p < n && isBlank(s.charCodeAt(p))) p++;
  return p;
}

/**
 * Reads the declared frames: `F` lines of `C` numbers each (blank lines between frames are skipped); returns
 * the values, row-major `[F, C]`. Hot loop: char codes only, no substrings unless a token fails to parse.
 */
function readFrames(sc: Scanner, F: number, C: number, joints: BvhJoint[]): Float64Array {
  const s = sc.s, n = sc.n;
  // Each value needs at least two characters (a digit and a separator), so a declared size beyond that is a
  // truncated file; cap the allocation so a corrupt "Frames:" cannot exhaust memory before we can say so.
  const remaining = n - sc.pos;
  const declared = F * C;
  const cap = Math.min(declared, Math.floor(remaining / 2) + 1);
  const values = new Float64Array(cap);
  const num = new Float64Array(1);
  let p = sc.pos, line = sc.line;

  for (let f = 0; f < F; f++) {
    // Skip blank lines.
    for (;;) {
      while (p < n && isBlank(s.charCodeAt(p))) p++;
      if (p >= n) break;
      const c = s.charCodeAt(p);
      if (c === CH_NL) { p++; line++; continue; }
      if (c === CH_CR) { p += s.charCodeAt(p + 1) === CH_NL ? 2 : 1; line++; continue; }
      break;
    }
    if (p >= n) {
      throw new BvhError(sc.fileName, line, `truncated motion: the file ends after frame ${f} of ${F} ` +
        `(frame ${f + 1} is missing)`);
    }
    const base = f * C;
    let k = 0;
    for (;;) {
      while (p < n && isBlank(s.charCodeAt(p))) p++;
      if (p >= n) break;
      const c0 = s.charCodeAt(p);
      if (c0 === CH_NL || c0 === CH_CR) break;
      const start = p;
      if (k >= C) {
        throw new BvhError(sc.fileName, line, `frame ${f + 1} has more than ${C} values ` +
          '(each frame must be on its own line)');
      }
      // Fast path, fused with the scan: [-+]digits[.digits] with at most 15 significant digits, ended by
      // whitespace or the end of the text. mantissa / 10^frac is then correctly rounded (both exact doubles).
      let i = p, c = s.charCodeAt(i), neg = false;
      if (c === 45) { neg = true; c = s.charCodeAt(++i); } else if (c === 43) c = s.charCodeAt(++i);
      let mant = 0, sig = 0, frac = 0, nd = 0;
      while (c >= 48 && c <= 57) {
        if (sig > 0 || c > 48) { mant = mant * 10 + (c - 48); sig++; }
        nd++; c = s.charCodeAt(++i);
      }
      if (c === 46) {
        c = s.charCodeAt(++i);
        while (c >= 48 && c <= 57) {
          if (sig > 0 || c > 48) { mant = mant * 10 + (c - 48); sig++; }
          frac++; nd++; c = s.charCodeAt(++i);
        }
      }
      let value: number;
      if (nd > 0 && sig <= 15 && frac <= 22 && (i >= n || isSpace(c))) {
        value = frac > 0 ? mant / POW10[frac] : mant;
        if (neg) value = -value;
        p = i;
      } else {
        while (p < n && !isSpace(s.charCodeAt(p))) p++;
        const kind = parseNumber(s, start, p, num);
        if (kind !== NumKind.Ok) {
          const tok = show(s.slice(start, Math.min(p, start + 64)));
          const where = `frame ${f + 1}, value ${k + 1} (${describeChannel(joints, k)})`;
          const what = kind === NumKind.NaN ? `NaN value ${tok}`
            : kind === NumKind.Infinite ? `infinite or out-of-range value ${tok}`
            : `expected a number, found ${tok}`;
          throw new BvhError(sc.fileName, line, `${what} at ${where}`);
        }
        value = num[0];
      }
      if (base + k >= cap) {
        // Only reachable when the declared size exceeds what the text can hold: keep counting, store nothing.
        k++;
        continue;
      }
      values[base + k] = value;
      k++;
    }
    if (k < C) {
      if (p >= n) {
        throw new BvhError(sc.fileName, line, `truncated motion: frame ${f + 1} of ${F} is short, ` +
          `${k} of ${C} values before the end of the file`);
      }
      throw new BvhError(sc.fileName, line, `frame ${f + 1} has ${k} values, expected ${C} ` +
        '(each frame must be on its own line)');
    }
    if (p < n) { p += s.charCodeAt(p) === CH_CR && s.charCodeAt(p + 1) === CH_NL ? 2 : 1; line++; }
  }
  sc.pos = p; sc.line = line;
  if (cap < declared) {
    // Unreachable in practice (a short frame throws first), kept as a guard for the capped allocation.
    throw new BvhError(sc.fileName, line, `truncated motion: fewer values than Frames x channels (${F} x ${C})`);
  }
  return values;
}

/**
 * Reads what follows the declared frames; returns how many frame lines it found. Real files sometimes carry
 * more frame lines than "Frames:" says (Boxing_Toes.bvh from assimp has 3070 for "Frames: 3069"). The header
 * is followed, as three.js does, and the extra lines are counted into a warning, but they must still be
 * well-formed frame lines of `C` numbers: anything else is an error.
 */
function readExtraFrameLines(sc: Scanner, F: number, C: number): number {
  const s = sc.s, n = sc.n;
  const num = new Float64Array(1);
  let p = sc.pos, line = sc.line;
  let extra = 0;
  for (;;) {
    while (p < n) {
      const c = s.charCodeAt(p);
      if (c === CH_NL) { line++; p++; continue; }
      if (c === CH_CR) { line++; p += s.charCodeAt(p + 1) === CH_NL ? 2 : 1; continue; }
      if (isBlank(c)) { p++; continue; }
      break;
    }
    if (p >= n) break;
    let k = 0;
    for (;;) {
      p = skipBlanksAt(s, p, n);
      if (p >= n || s.charCodeAt(p) === CH_NL || s.charCodeAt(p) === CH_CR) break;
      const start = p;
      while (p < n && !isSpace(s.charCodeAt(p))) p++;
      if (parseNumber(s, start, p, num) !== NumKind.Ok || ++k > C) {
        throw new BvhError(sc.fileName, line, `unexpected data after the last frame (Frames: ${F}): ` +
          `found ${show(s.slice(start, Math.min(p, start + 64)))}`);
      }
    }
    if (k !== C) {
      throw new BvhError(sc.fileName, line, `unexpected data after the last frame (Frames: ${F}): a line of ` +
        `${k} values, frames have ${C}`);
    }
    extra++;
  }
  sc.pos = p; sc.line = line;
  return extra;
}
