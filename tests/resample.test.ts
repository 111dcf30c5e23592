/** Frame-rate conversion: slerp rotations, linear root, frame counts, round trips. */
import { describe, expect, it } from 'vitest';
import { qfromAxisAngle, type Quat } from '../src/math/quat.js';
import { resampleMotion, resampledFrameCount } from '../src/retarget/resample.js';
import type { Motion } from '../src/types.js';

function clip(F: number, J: number, fps: number, withTranslations = false): Motion {
  const rotations = new Float32Array(F * J * 4);
  const rootPositions = new Float32Array(F * 3);
  const translations = withTranslations ? new Float32Array(F * J * 3) : undefined;
  for (let f = 0; f < F; f++) {
    for (let j = 0; j < J; j++) {
      const axis: [number, number, number] = [Math.sin(j + 1), Math.cos(j), 0.5];
      const n = Math.hypot(...axis);
      rotations.set(qfromAxisAngle([axis[0] / n, axis[1] / n, axis[2] / n], 0.3 * Math.sin(0.4 * f + j)), (f * J + j) * 4);
      translations?.set([f, j, f * j], (f * J + j) * 3);
    }
    rootPositions.set([f * 2, 90 + Math.sin(f), -f], f * 3);
  }
  const parents = Int32Array.from({ length: J }, (_, j) => j - 1);
  const names = Array.from({ length: J }, (_, j) => `j${j}`);
  const m: Motion = { skeleton: { names, parents, offsets: new Float32Array(J * 3) }, fps, frameCount: F, rotations, rootPositions };
  if (translations) m.translations = translations;
  return m;
}

describe('resampleMotion', () => {
  it('30 -> 120 -> 30 fps gives back the original samples', () => {
    const src = clip(25, 4, 30, true);
    const up = resampleMotion(src, 120);
    expect(up.fps).toBe(120);
    expect(up.frameCount).toBe(24 * 4 + 1);
    // Every 4th frame of the 120 fps clip is an original frame.
    for (let f = 0; f < 25; f++) {
      expect(Array.from(up.rotations.subarray(f * 4 * 16, f * 4 * 16 + 16))).toEqual(Array.from(src.rotations.subarray(f * 16, f * 16 + 16)));
    }
    const back = resampleMotion(up, 30, 25);
    expect(back.frameCount).toBe(25);
    expect(Array.from(back.rotations)).toEqual(Array.from(src.rotations));
    expect(Array.from(back.rootPositions)).toEqual(Array.from(src.rootPositions));
    expect(Array.from(back.translations!)).toEqual(Array.from(src.translations!));
    // The default count covers the same duration.
    expect(resampleMotion(up, 30).frameCount).toBe(25);
  });

  it('slerps rotations and interpolates the root linearly at a midpoint', () => {
    const m = clip(2, 1, 30);
    const a = qfromAxisAngle([0, 1, 0], 0);
    const b = qfromAxisAngle([0, 1, 0], Math.PI / 2);
    m.rotations.set([...a, ...b]);
    m.rootPositions.set([0, 90, 0, 10, 100, -4]);
    const r = resampleMotion(m, 60);
    expect(r.frameCount).toBe(3);
    const mid = qfromAxisAngle([0, 1, 0], Math.PI / 4);
    for (let k = 0; k < 4; k++) expect(r.rotations[4 + k]).toBeCloseTo(mid[k], 6);
    expect(Array.from(r.rootPositions.subarray(3, 6))).toEqual([5, 95, -2]);
    expect(Array.from(r.rotations.subarray(8, 12))).toEqual(Array.from(m.rotations.subarray(4, 8)));
  });

  it('takes the shortest path for opposite-sign quaternions', () => {
    const m = clip(2, 1, 10);
    const a = qfromAxisAngle([1, 0, 0], 0.2);
    const b = qfromAxisAngle([1, 0, 0], 0.6);
    const nb: Quat = [-b[0], -b[1], -b[2], -b[3]];
    m.rotations.set([...a, ...nb]);
    const r = resampleMotion(m, 20);
    const mid = qfromAxisAngle([1, 0, 0], 0.4);
    const s = Math.sign(r.rotations[4]);
    for (let k = 0; k < 4; k++) expect(s * r.rotations[4 + k]).toBeCloseTo(mid[k], 6);
  });

  it('handles non-integer ratios, explicit counts and holds the last frame', () => {
    const m = clip(31, 2, 30); // 1 s
    const r = resampleMotion(m, 24);
    expect(r.frameCount).toBe(25);
    // Frame 4 of 24 fps is at t = 1/6 s = source frame 5.
    expect(Array.from(r.rootPositions.subarray(12, 15))).toEqual(Array.from(m.rootPositions.subarray(15, 18)));
    // Frame 1 at t = 1/24 s = source frame 1.25.
    expect(r.rootPositions[3]).toBeCloseTo(2 * 1.25, 5);
    const long = resampleMotion(m, 30, 40);
    expect(long.frameCount).toBe(40);
    expect(Array.from(long.rootPositions.subarray(39 * 3))).toEqual(Array.from(m.rootPositions.subarray(30 * 3)));
    expect(resampledFrameCount(1, 30, 120)).toBe(1);
    expect(resampleMotion(clip(1, 2, 30), 120).frameCount).toBe(1);
    expect(() => resampleMotion(m, 0)).toThrow(/fps/);
  });
});
