import { describe, expect, it } from 'vitest';
import { hypot2, hypot4 } from '../src/math/hypot.js';
import { rng } from './helpers/random.js';

/** The same double: Object.is (so -0 differs from 0, and NaN equals NaN). */
const same = (a: number, b: number) => Object.is(a, b);

describe('hypot2 / hypot4 are Math.hypot, bit for bit', () => {
  const r = rng(20);
  // Magnitudes over the whole double range, quaternion-like values, exact ties of squares, both signs.
  const draw = (): number => {
    const k = r();
    if (k < 0.05) return 0;
    if (k < 0.07) return -0;
    if (k < 0.09) return 5e-324 * Math.floor(r() * 1000);
    if (k < 0.4) return (r() - 0.5) * 2; // unit-quaternion components
    if (k < 0.5) return Math.fround((r() - 0.5) * 2); // float32 storage
    if (k < 0.6) return Math.floor((r() - 0.5) * 20);
    return (r() < 0.5 ? -1 : 1) * r() * 2 ** Math.floor((r() - 0.5) * 2090);
  };
  it('random arguments', () => {
    let n = 0;
    for (let i = 0; i < 400_000; i++) {
      const a = draw(), b = draw(), c = draw(), d = draw();
      if (!same(hypot4(a, b, c, d), Math.hypot(a, b, c, d))) n++;
      if (!same(hypot2(a, b), Math.hypot(a, b))) n++;
    }
    expect(n).toBe(0);
  });
  it('NaN, infinities, zeros', () => {
    const special = [NaN, Infinity, -Infinity, 0, -0, 1, -1, 1e308, 1e-308, 5e-324];
    for (const a of special) for (const b of special) {
      expect(same(hypot2(a, b), Math.hypot(a, b))).toBe(true);
      for (const c of special) for (const d of [NaN, Infinity, 0, 2]) {
        expect(same(hypot4(a, b, c, d), Math.hypot(a, b, c, d))).toBe(true);
      }
    }
  });
});
