/**
 * A check FBXLoader cannot make: its rotation curves silently drop NaN keys, so the raw key values are
 * scanned here. Every AnimationCurve's KeyValueFloat (and KeyTime) must be finite.
 * Binary: Objects/AnimationCurve/KeyValueFloat arrays ('f' or 'd', zlib-compressed when encoding is 1, inflated
 * with the fflate copy three ships). ASCII: the numbers of each `KeyValueFloat: *N { a: ... }` block.
 */
import { unzlibSync } from 'three/examples/jsm/libs/fflate.module.js';
import { FbxError } from './error.js';
import { binaryCursor, readRecordHead, type FbxHeader } from './header.js';

/**
 * @throws {FbxError} naming the first curve (its object id) with a NaN or infinite key value or time
 */
export function checkCurveKeys(bytes: Uint8Array, header: FbxHeader, fileName: string): void {
  const bad = header.binary ? binaryBadCurve(bytes, header.version, fileName) : asciiBadCurve(bytes);
  if (bad) throw new FbxError(fileName, `has a non-numeric key (NaN or infinite) in animation curve ${bad}`);
}

function asciiBadCurve(bytes: Uint8Array): string | null {
  const text = new TextDecoder('utf-8').decode(bytes);
  const field = /\b(KeyValueFloat|KeyTime):\s*\*\d+\s*\{\s*a:\s*([^}]*)\}/g;
  for (let m = field.exec(text); m; m = field.exec(text)) {
    const i = m[2].split(',').findIndex((v) => !Number.isFinite(Number(v.trim())));
    if (i < 0) continue;
    const owner = /AnimationCurve:\s*(-?\d+)/g;
    let id = 'of unknown id';
    for (let o = owner.exec(text); o && o.index < m.index; o = owner.exec(text)) id = o[1];
    return `${id} (${m[1]} key ${i})`;
  }
  return null;
}

function binaryBadCurve(bytes: Uint8Array, version: number, fileName: string): string | null {
  const wide = version >= 7500;
  const c = binaryCursor(bytes, fileName);
  for (;;) {
    const top = readRecordHead(c, wide);
    if (!top) return null;
    if (top.name !== 'Objects') { c.at = top.end; continue; }
    c.at += top.propBytes;
    while (c.at < top.end) {
      const obj = readRecordHead(c, wide);
      if (!obj) break;
      if (obj.name !== 'AnimationCurve') { c.at = obj.end; continue; }
      const id = obj.propCount > 0 && bytes[c.at] === 0x4c ? String(c.view.getBigInt64(c.at + 1, true)) : `at byte ${obj.start}`;
      c.at += obj.propBytes;
      while (c.at < obj.end) {
        const field = readRecordHead(c, wide);
        if (!field) break;
        if ((field.name === 'KeyValueFloat' || field.name === 'KeyTime') && field.propCount === 1) {
          const i = firstNonFinite(c.bytes, c.at, fileName);
          if (i >= 0) return `${id} (${field.name} key ${i})`;
        }
        c.at = field.end;
      }
      c.at = obj.end;
    }
    return null;
  }
}

/** Index of the first non-finite value of the array property at `at` ('f' or 'd'; others are finite), or -1. */
function firstNonFinite(bytes: Uint8Array, at: number, fileName: string): number {
  const type = String.fromCharCode(bytes[at]);
  if (type !== 'f' && type !== 'd') return -1;
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const n = view.getUint32(at + 1, true), encoding = view.getUint32(at + 5, true), len = view.getUint32(at + 9, true);
  let data = bytes.subarray(at + 13, at + 13 + len);
  if (encoding === 1) {
    try { data = unzlibSync(data); } catch { throw new FbxError(fileName, `is damaged (a compressed key array at byte ${at} does not inflate)`); }
  }
  const size = type === 'f' ? 4 : 8;
  if (data.length < n * size) throw new FbxError(fileName, `is damaged (a key array at byte ${at} holds ${data.length} bytes for ${n} values)`);
  const dv = new DataView(data.buffer, data.byteOffset, data.byteLength);
  for (let i = 0; i < n; i++) {
    const v = size === 4 ? dv.getFloat32(i * 4, true) : dv.getFloat64(i * 8, true);
    if (!Number.isFinite(v)) return i;
  }
  return -1;
}
