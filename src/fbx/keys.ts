/**
 * Checks of the raw animation keys that FBXLoader cannot make, run before it sees the file:
 * - every AnimationCurve's KeyValueFloat and KeyTime value is finite (the loader's rotation curves silently
 *   drop NaN keys);
 * - no curve makes the loader subdivide without end: it splits every step of 180 degrees or more between
 *   neighbouring rotation keys into |step| / 180 pieces, so a value like 1e20 would grow arrays until the
 *   process dies. Every curve (rotation or not) is held to at most MAX_SUBDIVISIONS such pieces.
 * Binary: Objects/AnimationCurve/KeyValueFloat arrays ('f' or 'd', zlib-compressed when encoding is 1, inflated
 * with the fflate copy three ships). ASCII: the numbers of each `KeyValueFloat: *N { a: ... }` block.
 */
import { unzlibSync } from 'three/examples/jsm/libs/fflate.module.js';
import { FbxError } from './error.js';
import { binaryCursor, readRecordHead, type FbxHeader } from './header.js';

/** Most pieces one curve's steps of 180 or more may make (a turn per frame for an hour at 120 fps: 864,000). */
export const MAX_SUBDIVISIONS = 1_000_000;

type Visit = (curve: string, field: string, values: ArrayLike<number>) => void;

/**
 * @throws {FbxError} naming the first curve (its object id and the key) with a NaN or infinite key value or
 *   time, or with steps that would make the loader subdivide without end; a damaged key array
 */
export function checkCurveKeys(bytes: Uint8Array, header: FbxHeader, fileName: string): void {
  const visit: Visit = (curve, field, values) => {
    let pieces = 0;
    for (let i = 0; i < values.length; i++) {
      const v = values[i];
      if (!Number.isFinite(v)) throw new FbxError(fileName, `has a non-numeric key (NaN or infinite) in animation curve ${curve} (${field} key ${i})`);
      if (field === 'KeyValueFloat' && i > 0) {
        const step = Math.abs(v - values[i - 1]);
        if (step >= 180) pieces += Math.ceil(step / 180);
        if (pieces > MAX_SUBDIVISIONS) {
          throw new FbxError(fileName, `has animation curve ${curve} with key values jumping by up to ${step.toPrecision(3)} between neighbours (key ${i}); not a motion`);
        }
      }
    }
  };
  if (header.binary) binaryCurves(bytes, header.version, fileName, visit);
  else asciiCurves(bytes, visit);
}

function asciiCurves(bytes: Uint8Array, visit: Visit): void {
  const text = new TextDecoder('utf-8').decode(bytes);
  const field = /\b(KeyValueFloat|KeyTime):\s*\*\d+\s*\{\s*a:\s*([^}]*)\}/g;
  const owner = /AnimationCurve:\s*(-?\d+)/g;
  let id = 'of unknown id', next = owner.exec(text);
  for (let m = field.exec(text); m; m = field.exec(text)) {
    while (next && next.index < m.index) { id = next[1]; next = owner.exec(text); }
    visit(id, m[1], m[2].split(',').map((v) => (v.trim() === '' ? NaN : Number(v))));
  }
}

function binaryCurves(bytes: Uint8Array, version: number, fileName: string, visit: Visit): void {
  const wide = version >= 7500;
  const c = binaryCursor(bytes, fileName);
  for (let top = readRecordHead(c, wide); top; top = readRecordHead(c, wide)) {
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
          const values = floatArray(bytes, c.at, fileName);
          if (values) visit(id, field.name, values);
        }
        c.at = field.end;
      }
      c.at = obj.end;
    }
    return;
  }
}

/** The values of the 'f' or 'd' array property at `at` (null for other types: integers are finite). */
function floatArray(bytes: Uint8Array, at: number, fileName: string): Float32Array | Float64Array | null {
  const type = String.fromCharCode(bytes[at]);
  if (type !== 'f' && type !== 'd') return null;
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (at + 13 > bytes.length) throw new FbxError(fileName, `is truncated (a key array at byte ${at})`);
  const n = view.getUint32(at + 1, true), encoding = view.getUint32(at + 5, true), len = view.getUint32(at + 9, true);
  let data = bytes.subarray(at + 13, at + 13 + len);
  if (encoding === 1) {
    try { data = unzlibSync(data); } catch { throw new FbxError(fileName, `is damaged (a compressed key array at byte ${at} does not inflate)`); }
  }
  const size = type === 'f' ? 4 : 8;
  if (data.length !== n * size) throw new FbxError(fileName, `is damaged (a key array at byte ${at} holds ${data.length} bytes for ${n} values)`);
  const copy = data.slice(); // aligned
  return size === 4 ? new Float32Array(copy.buffer, 0, n) : new Float64Array(copy.buffer, 0, n);
}
