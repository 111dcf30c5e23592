/**
 * `Math.hypot` of two and four numbers as plain functions the JIT can inline.
 *
 * V8 runs `Math.hypot` as an out-of-line builtin that boxes its arguments (about 50 ns a call in Node 20, three
 * times these functions); the per-frame loops (normalising every quaternion of a clip, the Euler decomposition
 * of every joint of every frame) call it about 10^6 times per 10,000 frames. The result must be the very same
 * double as before, or the written files would change in rare last digits, so these compute what V8's
 * `Math.hypot` computes, in the same order: every magnitude divided by the largest, the squares added with
 * Kahan's compensated summation in argument order, the square root times the largest; an infinite argument
 * gives Infinity, otherwise a NaN gives NaN, all zeros give 0. tests/hypot.test.ts checks them against
 * `Math.hypot` bit for bit (random magnitudes over the whole double range, zeros, subnormals, NaN, infinities).
 */

/** `Math.hypot(a, b)`, the same double (with two terms the compensation is always 0). */
export function hypot2(a: number, b: number): number {
  a = Math.abs(a); b = Math.abs(b);
  let m = 0; // NaN never wins a comparison: m is the largest non-NaN magnitude
  if (a > m) m = a;
  if (b > m) m = b;
  if (m === Infinity) return Infinity;
  if (a !== a || b !== b) return NaN;
  if (m === 0) return 0;
  const x = a / m, y = b / m;
  return Math.sqrt(x * x + y * y) * m;
}

/** `Math.hypot(a, b, c, d)`, the same double. */
export function hypot4(a: number, b: number, c: number, d: number): number {
  a = Math.abs(a); b = Math.abs(b); c = Math.abs(c); d = Math.abs(d);
  let m = 0;
  if (a > m) m = a;
  if (b > m) m = b;
  if (c > m) m = c;
  if (d > m) m = d;
  if (m === Infinity) return Infinity;
  if (a !== a || b !== b || c !== c || d !== d) return NaN;
  if (m === 0) return 0;
  let sum = 0, comp = 0, n: number, s: number, t: number;
  n = a / m; s = n * n - comp; t = sum + s; comp = (t - sum) - s; sum = t;
  n = b / m; s = n * n - comp; t = sum + s; comp = (t - sum) - s; sum = t;
  n = c / m; s = n * n - comp; t = sum + s; comp = (t - sum) - s; sum = t;
  n = d / m; s = n * n - comp; t = sum + s; comp = (t - sum) - s; sum = t;
  return Math.sqrt(sum) * m;
}
