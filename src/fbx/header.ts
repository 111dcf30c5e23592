/**
 * What three's FBXLoader does not show: the file's kind and version, its GlobalSettings (units, axes, time
 * mode) and a structural check that catches a truncated or damaged file before the loader sees it.
 *
 * Binary FBX 7.x: a 27-byte header ("Kaydara FBX Binary  \0", 0x1A 0x00, u32 version), then node records
 * (u32 end offset, u32 property count, u32 property bytes, u8 name length, name, properties, children, a null
 * record ending the children; u64 for the first three from version 7500). Only the top-level records are
 * walked (their end offsets must chain up to a null record inside the file) and only GlobalSettings is parsed.
 * ASCII FBX: braces must balance outside strings; GlobalSettings' `P:` lines are read with a pattern.
 */
import { FbxError } from './error.js';

/** A GlobalSettings property value (numbers for int/double/enum, text for strings). */
export type FbxSetting = number | string;

/** The file's kind, version and GlobalSettings. */
export interface FbxHeader {
  binary: boolean;
  /** FBXVersion, e.g. 7400. */
  version: number;
  /** GlobalSettings `Properties70` values by name (UnitScaleFactor, UpAxis, TimeMode, CustomFrameRate, ...). */
  settings: Map<string, FbxSetting>;
  /** Names of the top-level sections present (FBXHeaderExtension, GlobalSettings, Objects, Connections, ...). */
  sections: string[];
  /** Binary only: byte offset of each GlobalSettings value (its type byte), for {@link withSetting}. */
  settingAt: Map<string, number>;
}

/**
 * A copy of the file with one integer GlobalSettings value replaced (the bytes themselves when it already
 * has that value or lacks the setting). Binary: the 'I' value in place; ASCII: the number of its `P:` line.
 */
export function withIntSetting(bytes: Uint8Array, header: FbxHeader, name: string, value: number): Uint8Array {
  if (header.settings.get(name) === value || !header.settings.has(name)) return bytes;
  if (header.binary) {
    const at = header.settingAt.get(name);
    if (at === undefined || bytes[at] !== 0x49) return bytes; // 'I'
    const copy = bytes.slice();
    new DataView(copy.buffer, copy.byteOffset, copy.byteLength).setInt32(at + 1, value, true);
    return copy;
  }
  const text = new TextDecoder('utf-8').decode(bytes);
  const line = new RegExp(`(P:\\s*"${name}"\\s*,\\s*"[^"]*"\\s*,\\s*"[^"]*"\\s*,\\s*"[^"]*"\\s*,\\s*)[-+0-9]+`);
  return new TextEncoder().encode(text.replace(line, `$1${value}`));
}

const MAGIC = 'Kaydara FBX Binary  \0';

/** Whether the bytes start like a binary FBX file. */
export function isBinaryFbx(bytes: Uint8Array): boolean {
  if (bytes.length < MAGIC.length) return false;
  for (let i = 0; i < MAGIC.length; i++) if (bytes[i] !== MAGIC.charCodeAt(i)) return false;
  return true;
}

/** Whether the bytes look like an ASCII FBX file (an `FBXHeaderExtension` or `; FBX` comment near the start). */
export function isAsciiFbx(bytes: Uint8Array): boolean {
  const head = new TextDecoder('latin1').decode(bytes.subarray(0, 4096));
  return /^\s*;\s*FBX \d/m.test(head) || /\bFBXHeaderExtension\s*:/.test(head);
}

/**
 * Kind, version, GlobalSettings and a structure check.
 * @throws {FbxError} not FBX, truncated, damaged, or a version below 7000
 */
export function readFbxHeader(bytes: Uint8Array, fileName: string): FbxHeader {
  const header = isBinaryFbx(bytes) ? readBinaryHeader(bytes, fileName)
    : isAsciiFbx(bytes) ? readAsciiHeader(bytes, fileName)
      : null;
  if (!header) throw new FbxError(fileName, 'is not an FBX file (neither the binary header "Kaydara FBX Binary" nor an ASCII FBX header)');
  if (!(header.version >= 7000)) throw new FbxError(fileName, `is FBX version ${header.version || 'unknown'}; only FBX 7.x (7000 and later) is read`);
  return header;
}

// ---- binary ---------------------------------------------------------------------------------------------

/** Reads little-endian values from the bytes, throwing a truncation FbxError past the end. */
export class Cursor {
  readonly view: DataView;
  constructor(readonly bytes: Uint8Array, public at: number, readonly fileName: string) {
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  }
  need(n: number): void {
    if (this.at + n > this.bytes.length) throw new FbxError(this.fileName, `is truncated (binary FBX ends at byte ${this.bytes.length} inside a record at byte ${this.at})`);
  }
  u8(): number { this.need(1); return this.bytes[this.at++]; }
  u32(): number { this.need(4); const v = this.view.getUint32(this.at, true); this.at += 4; return v; }
  /** u64 as a number (exact below 2^53, plenty for offsets). */
  u64(): number { this.need(8); const lo = this.view.getUint32(this.at, true), hi = this.view.getUint32(this.at + 4, true); this.at += 8; return hi * 2 ** 32 + lo; }
  text(n: number): string { this.need(n); const s = new TextDecoder('latin1').decode(this.bytes.subarray(this.at, this.at + n)); this.at += n; return s; }
}

/** A record name fit for a one-line message: control and non-ASCII bytes as '?', at most 40 characters. */
function printable(name: string): string {
  const clean = name.replace(/[^\x20-\x7e]/g, '?');
  return clean.length > 40 ? `${clean.slice(0, 40)}...` : clean;
}

/** One node record's head: where it ends, its property count and bytes, its name. */
export interface RecordHead { end: number; propCount: number; propBytes: number; name: string; start: number }

/** A cursor just past the binary header (byte 27), for walking the top-level records. */
export function binaryCursor(bytes: Uint8Array, fileName: string): Cursor {
  return new Cursor(bytes, 27, fileName);
}

/** The head of the node record at the cursor (null for a null record); checks its end offset. */
export function readRecordHead(c: Cursor, wide: boolean): RecordHead | null {
  const start = c.at;
  const end = wide ? c.u64() : c.u32();
  const propCount = wide ? c.u64() : c.u32();
  const propBytes = wide ? c.u64() : c.u32();
  const nameLen = c.u8();
  if (end === 0 && propCount === 0 && propBytes === 0 && nameLen === 0) return null; // null record
  const name = printable(c.text(nameLen));
  if (end <= c.at || end > c.bytes.length) {
    throw new FbxError(c.fileName, end > c.bytes.length
      ? `is truncated (record "${name}" at byte ${start} ends at byte ${end}, the file has ${c.bytes.length})`
      : `is damaged (record "${name}" at byte ${start} has end offset ${end})`);
  }
  return { end, propCount, propBytes, name, start };
}

/** Scalar and string properties of a record (arrays and raw data are skipped and read as NaN). */
function readProperties(c: Cursor, head: RecordHead, at?: number[]): FbxSetting[] {
  const out: FbxSetting[] = [];
  const stop = c.at + head.propBytes;
  for (let i = 0; i < head.propCount; i++) {
    at?.push(c.at);
    const type = String.fromCharCode(c.u8());
    switch (type) {
      case 'Y': c.need(2); out.push(c.view.getInt16(c.at, true)); c.at += 2; break;
      case 'C': out.push(c.u8()); break;
      case 'I': c.need(4); out.push(c.view.getInt32(c.at, true)); c.at += 4; break;
      case 'F': c.need(4); out.push(c.view.getFloat32(c.at, true)); c.at += 4; break;
      case 'D': c.need(8); out.push(c.view.getFloat64(c.at, true)); c.at += 8; break;
      case 'L': c.need(8); out.push(Number(c.view.getBigInt64(c.at, true))); c.at += 8; break;
      case 'S': case 'R': { const n = c.u32(); if (type === 'S') out.push(c.text(n)); else { c.need(n); c.at += n; out.push(NaN); } break; }
      case 'f': case 'd': case 'l': case 'i': case 'b': {
        c.u32(); c.u32(); const n = c.u32(); c.need(n); c.at += n; out.push(NaN); break;
      }
      default: throw new FbxError(c.fileName, `is damaged (unknown property type ${printable(JSON.stringify(type))} in record "${head.name}" at byte ${head.start})`);
    }
  }
  if (c.at !== stop) throw new FbxError(c.fileName, `is damaged (record "${head.name}" at byte ${head.start}: properties do not fill their ${head.propBytes} bytes)`);
  return out;
}

/** The `P` records under GlobalSettings/Properties70: name -> value (the 5th property). */
function readBinarySettings(c: Cursor, settingsHead: RecordHead, wide: boolean, into: Map<string, FbxSetting>, valueAt: Map<string, number>): void {
  c.at += settingsHead.propBytes;
  while (c.at < settingsHead.end) {
    const child = readRecordHead(c, wide);
    if (!child) break;
    if (child.name !== 'Properties70') { c.at = child.end; continue; }
    c.at += child.propBytes;
    while (c.at < child.end) {
      const p = readRecordHead(c, wide);
      if (!p) break;
      const at: number[] = [];
      const props = readProperties(c, p, at);
      if (p.name === 'P' && typeof props[0] === 'string' && props.length >= 5) { into.set(props[0], props[4]); valueAt.set(props[0], at[4]); }
      c.at = p.end;
    }
    c.at = child.end;
  }
}

function readBinaryHeader(bytes: Uint8Array, fileName: string): FbxHeader {
  const c = new Cursor(bytes, 23, fileName);
  const version = c.u32();
  const wide = version >= 7500;
  const settings = new Map<string, FbxSetting>();
  const settingAt = new Map<string, number>();
  const sections: string[] = [];
  for (;;) {
    const head = readRecordHead(c, wide);
    if (!head) break;
    sections.push(head.name);
    if (head.name === 'GlobalSettings') readBinarySettings(c, head, wide, settings, settingAt);
    c.at = head.end;
  }
  if (!sections.includes('Objects') || !sections.includes('Connections')) {
    throw new FbxError(fileName, `is truncated or incomplete (binary FBX without ${sections.includes('Objects') ? 'Connections' : 'Objects'})`);
  }
  return { binary: true, version, settings, sections, settingAt };
}

// ---- ASCII ----------------------------------------------------------------------------------------------

/** Top-level section names, checking that braces balance outside strings and comments. */
function asciiSections(text: string, fileName: string): string[] {
  const sections: string[] = [];
  let depth = 0, line = 1;
  const nameAt = /([A-Za-z_][A-Za-z0-9_]*)\s*:/y;
  for (let i = 0; i < text.length; i++) {
    const ch = text.charCodeAt(i);
    if (ch === 10) line++;
    else if (ch === 34) { // string
      const close = text.indexOf('"', i + 1);
      if (close < 0) throw new FbxError(fileName, `is truncated (ASCII FBX string opened on line ${line} never closes)`);
      for (let k = i; k < close; k++) if (text.charCodeAt(k) === 10) line++;
      i = close;
    } else if (ch === 59) { const nl = text.indexOf('\n', i); i = nl < 0 ? text.length : nl - 1; } // ; comment
    else if (ch === 123) depth++;
    else if (ch === 125) { depth--; if (depth < 0) throw new FbxError(fileName, `is damaged (ASCII FBX has an unmatched "}" on line ${line})`); }
    else if (depth === 0 && (ch >= 65 && ch <= 90 || ch >= 97 && ch <= 122)) {
      nameAt.lastIndex = i;
      const m = nameAt.exec(text);
      if (m) { sections.push(m[1]); i += m[0].length - 1; }
    }
  }
  if (depth !== 0) throw new FbxError(fileName, `is truncated (ASCII FBX ends inside ${depth} open block${depth > 1 ? 's' : ''})`);
  return sections;
}

function readAsciiHeader(bytes: Uint8Array, fileName: string): FbxHeader {
  const text = new TextDecoder('utf-8').decode(bytes);
  const sections = asciiSections(text, fileName);
  const version = Number(/FBXVersion:\s*(\d+)/.exec(text)?.[1] ?? NaN);
  const settings = new Map<string, FbxSetting>();
  const g = /^GlobalSettings:\s*\{/m.exec(text);
  if (g) {
    const end = text.indexOf('\n}', g.index);
    const block = text.slice(g.index, end < 0 ? text.length : end);
    for (const m of block.matchAll(/P:\s*"([^"]*)"\s*,\s*"[^"]*"\s*,\s*"[^"]*"\s*,\s*"[^"]*"\s*,\s*("[^"]*"|[-+0-9.eE]+)/g)) {
      settings.set(m[1], m[2].startsWith('"') ? m[2].slice(1, -1) : Number(m[2]));
    }
  }
  if (!sections.includes('Objects')) throw new FbxError(fileName, 'is incomplete (ASCII FBX without an Objects section)');
  return { binary: false, version, settings, sections, settingAt: new Map() };
}
