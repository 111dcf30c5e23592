/**
 * The BVH writer's number rule, as text and as ASCII bytes (one rule, two outputs that must never differ).
 *
 * The rule (unchanged since the writer's integer formatting, commit f358977):
 * - `|x| < 1e9` and `d <= 6` (every motion value): `n = Math.round(|x| * 10^d)` (a double product, rounded half
 *   up), written as the integer part `floor(n / 10^d)`, a point and the `d` digits of the rest, zero-padded;
 *   `-` in front when `x < 0` and `n > 0`. So `n === 0` (zero, `-0`, `-1e-7`) gives `0.000000`, never
 *   `-0.000000`. This can differ from `toFixed` in the last digit of an exact decimal tie (`toFixed` rounds the
 *   exact binary value, `Math.round` the rounded product); the written files have always followed this rule.
 * - otherwise (`d > 6`, `|x| >= 1e9`, NaN, infinities): `x.toFixed(d)` (exponent form from 1e21 on), with a
 *   leading `-` dropped when every digit is zero.
 *
 * The byte form exists because building ~10^6 small strings per clip (and joining them) was most of the
 * writer's time: {@link writeFixed} puts the digits straight into a byte buffer with integer arithmetic.
 */

const POW10 = [1, 10, 100, 1e3, 1e4, 1e5, 1e6];
const ZEROS = ['', '0', '00', '000', '0000', '00000', '000000'];
/** ASCII of 00..99: PAIRS[2i], PAIRS[2i + 1] are the two digits of i. */
const PAIRS = new Uint8Array(200);
for (let i = 0; i < 100; i++) { PAIRS[2 * i] = 48 + ((i / 10) | 0); PAIRS[2 * i + 1] = 48 + (i % 10); }

/** Text of `x` with `d` decimals (the module's rule); the hierarchy and the rare values use it. */
export function fixedText(x: number, d: number): string {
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

/** Most bytes {@link writeFixed} writes for one number (`-` + 22 digits + `.` + 15 decimals, or exponent form). */
export const MAX_FIXED_BYTES = 40;

/**
 * Write `x` with `d` decimals (the module's rule) as ASCII into `buf` from `pos`; returns the position after it.
 * The caller guarantees {@link MAX_FIXED_BYTES} bytes of room. Non-finite values are written as `toFixed` writes
 * them (`NaN`, `Infinity`); callers that must refuse them check first (the BVH writer does, per value).
 */
export function writeFixed(buf: Uint8Array, pos: number, x: number, d: number): number {
  const a = x < 0 ? -x : x;
  if (!(d <= 6 && a < 1e9)) return writeAscii(buf, pos, fixedText(x, d));
  const n = Math.round(a * POW10[d]);
  if (n === 0) return writeZero(buf, pos, d);
  if (x < 0) buf[pos++] = 45; // '-'
  // Split n = ip * 10^d + fp without a division: floor(a) * 10^d is an exact double <= the rounded product,
  // so n - floor(a) * 10^d lies in [0, 10^d] (10^d when rounding carried into the integer part).
  const scale = POW10[d];
  let ip = a | 0; // a < 1e9 < 2^31
  let rest = n - ip * scale;
  if (rest >= scale) { ip++; rest -= scale; }
  let fp = rest | 0;
  const len = ip < 10 ? 1 : ip < 100 ? 2 : ip < 1e3 ? 3 : ip < 1e4 ? 4 : ip < 1e5 ? 5 : ip < 1e6 ? 6 : ip < 1e7 ? 7
    : ip < 1e8 ? 8 : ip < 1e9 ? 9 : 10;
  // Digits from the right, two at a time from a table (half the divisions).
  let q = pos + len;
  while (ip >= 100) {
    const t = (ip / 100) | 0, r = (ip - t * 100) << 1;
    buf[--q] = PAIRS[r + 1]; buf[--q] = PAIRS[r]; ip = t;
  }
  if (ip >= 10) { buf[--q] = PAIRS[(ip << 1) + 1]; buf[--q] = PAIRS[ip << 1]; } else buf[--q] = 48 + ip;
  pos += len;
  if (d > 0) {
    buf[pos] = 46; // '.'
    let k = pos + d, left = d;
    for (; left >= 2; left -= 2) {
      const t = (fp / 100) | 0, r = (fp - t * 100) << 1;
      buf[k--] = PAIRS[r + 1]; buf[k--] = PAIRS[r]; fp = t;
    }
    if (left === 1) buf[k] = 48 + fp;
    pos += d + 1;
  }
  return pos;
}

/** ASCII of 0000..9999 as little-endian uint32 (four digit bytes in one store), and of 00..99 as uint16. */
const QUAD = new Uint32Array(10000);
const PAIR16 = new Uint16Array(100);
for (let i = 0; i < 10000; i++) {
  const a = 48 + ((i / 1000) | 0), b = 48 + (((i / 100) | 0) % 10), c = 48 + (((i / 10) | 0) % 10), e = 48 + (i % 10);
  QUAD[i] = (a | (b << 8) | (c << 16) | (e << 24)) >>> 0;
  if (i < 100) PAIR16[i] = c | (e << 8);
}

/**
 * {@link writeFixed} for 6 decimals (the default, and every export), writing 2 and 4 digits per store through
 * `view` (a DataView over `buf`'s bytes): about 1.7x the byte-at-a-time version. Same rule, same bytes.
 */
export function writeFixed6(view: DataView, buf: Uint8Array, pos: number, x: number): number {
  const a = x < 0 ? -x : x;
  if (!(a < 1e9)) return writeAscii(buf, pos, fixedText(x, 6));
  const n = Math.round(a * 1e6);
  if (n === 0) return writeZero(buf, pos, 6);
  if (x < 0) buf[pos++] = 45; // '-'
  let ip = a | 0; // as in writeFixed: n = ip * 10^6 + fp without a division
  let rest = n - ip * 1e6;
  if (rest >= 1e6) { ip++; rest -= 1e6; }
  const fp = rest | 0;
  if (ip < 10) buf[pos++] = 48 + ip;
  else if (ip < 100) { view.setUint16(pos, PAIR16[ip], true); pos += 2; }
  else if (ip < 1000) {
    const h = (ip / 100) | 0;
    buf[pos] = 48 + h; view.setUint16(pos + 1, PAIR16[ip - h * 100], true); pos += 3;
  } else if (ip < 10000) { view.setUint32(pos, QUAD[ip], true); pos += 4; }
  else pos = writeInteger(buf, pos, ip);
  buf[pos] = 46; // '.'
  const hi = (fp / 100) | 0;
  view.setUint32(pos + 1, QUAD[hi], true);
  view.setUint16(pos + 5, PAIR16[fp - hi * 100], true);
  return pos + 7;
}

/** The digits of a non-negative int32 (no sign, no padding). */
function writeInteger(buf: Uint8Array, pos: number, ip: number): number {
  let len = 1;
  for (let t = ip; t >= 10; t = (t / 10) | 0) len++;
  for (let q = pos + len - 1; q >= pos; q--) { const t = (ip / 10) | 0; buf[q] = 48 + ip - t * 10; ip = t; }
  return pos + len;
}

/** `0` with `d` zero decimals (rare paths out of {@link writeFixed}, so V8 inlines the common one). */
function writeZero(buf: Uint8Array, pos: number, d: number): number {
  buf[pos++] = 48; // '0'
  if (d > 0) { buf[pos++] = 46; for (let k = 0; k < d; k++) buf[pos++] = 48; }
  return pos;
}

/** Copy an ASCII string (one byte per character) into `buf` at `pos`; returns the position after it. */
export function writeAscii(buf: Uint8Array, pos: number, s: string): number {
  for (let i = 0; i < s.length; i++) buf[pos++] = s.charCodeAt(i);
  return pos;
}
