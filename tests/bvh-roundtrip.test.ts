import { describe, expect, it } from 'vitest';
import { bvhToMotion, motionToBvh, parseBvh, writeBvh, type BvhFile } from '../src/bvh/index.js';
import type { Motion } from '../src/types.js';
import { forwardKinematics } from '../src/math/fk.js';
import { readData, REAL_BVH_FILES } from './helpers/data.js';
import { rng } from './helpers/random.js';

function maxAbsDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  expect(a.length).toBe(b.length);
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

/** Largest per-quaternion distance, sign-independent (q and -q are the same rotation). */
function maxRotDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  expect(a.length).toBe(b.length);
  let m = 0;
  for (let i = 0; i < a.length; i += 4) {
    let dm = 0, dp = 0;
    for (let k = 0; k < 4; k++) { dm += (a[i + k] - b[i + k]) ** 2; dp += (a[i + k] + b[i + k]) ** 2; }
    m = Math.max(m, Math.sqrt(Math.min(dm, dp)));
  }
  return m;
}

function expectSameFile(a: BvhFile, b: BvhFile, tol: number): void {
  expect(b.joints.map((j) => j.name)).toEqual(a.joints.map((j) => j.name));
  expect(b.joints.map((j) => j.parent)).toEqual(a.joints.map((j) => j.parent));
  expect(b.joints.map((j) => j.channels)).toEqual(a.joints.map((j) => j.channels));
  expect(b.joints.map((j) => j.channelStart)).toEqual(a.joints.map((j) => j.channelStart));
  expect(maxAbsDiff(b.joints.flatMap((j) => j.offset), a.joints.flatMap((j) => j.offset))).toBeLessThan(tol);
  expect(b.joints.map((j) => j.endSites.length)).toEqual(a.joints.map((j) => j.endSites.length));
  expect(maxAbsDiff(b.joints.flatMap((j) => j.endSites.flat()), a.joints.flatMap((j) => j.endSites.flat()))).toBeLessThan(tol);
  expect(b.frameCount).toBe(a.frameCount);
  expect(b.channelCount).toBe(a.channelCount);
  expect(Math.abs(b.frameTime - a.frameTime)).toBeLessThan(1e-12);
  expect(maxAbsDiff(b.values, a.values)).toBeLessThan(tol);
}

describe('writeBvh', () => {
  const small = [
    'HIERARCHY', 'ROOT Hips', '{', 'OFFSET 0 0 0', 'CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
    'JOINT Left Leg', '{', 'OFFSET 1 -2 0', 'CHANNELS 3 Zrotation Xrotation Yrotation', 'End Site', '{', 'OFFSET 0 -3 0', '}', '}',
    '}', 'MOTION', 'Frames: 2', 'Frame Time: 0.0083333', '0 1 2 3 4 5 6 7 8', '-0.0000001 1.23456789 2 3 4 5 6 7 8',
  ].join('\n');

  it('standard layout with tabs and End Site', () => {
    const out = writeBvh(parseBvh(small));
    expect(out).toBe([
      'HIERARCHY', 'ROOT Hips', '{', '\tOFFSET 0.000000 0.000000 0.000000',
      '\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
      '\tJOINT Left Leg', '\t{', '\t\tOFFSET 1.000000 -2.000000 0.000000', '\t\tCHANNELS 3 Zrotation Xrotation Yrotation',
      '\t\tEnd Site', '\t\t{', '\t\t\tOFFSET 0.000000 -3.000000 0.000000', '\t\t}', '\t}', '}',
      'MOTION', 'Frames: 2', 'Frame Time: 0.0083333',
      '0.000000 1.000000 2.000000 3.000000 4.000000 5.000000 6.000000 7.000000 8.000000',
      '0.000000 1.234568 2.000000 3.000000 4.000000 5.000000 6.000000 7.000000 8.000000', '',
    ].join('\n'));
  });

  it('decimals option', () => {
    const out = writeBvh(parseBvh(small), { decimals: 2 });
    expect(out).toContain('\n0.00 1.23 2.00 3.00 4.00 5.00 6.00 7.00 8.00\n');
    expect(out).toContain('\t\tOFFSET 1.00 -2.00 0.00\n');
  });

  it('numbers match toFixed to the last written digit, never print -0, and large values still format', () => {
    const r = rng(7);
    const vals = [0, -0, -4e-7, 4e-7, 0.5, -0.5, 359.9999996, -1e-12, 1e12, -3.5e9, 1e21];
    for (let i = 0; i < 2000; i++) vals.push((r() - 0.5) * 10 ** Math.floor(r() * 8));
    for (const d of [0, 2, 6, 9]) {
      const f: BvhFile = {
        joints: [{ name: 'r', parent: -1, offset: [0, 0, 0], channels: ['Xrotation'], channelStart: 0, endSites: [] }],
        frameCount: vals.length, frameTime: 1 / 30, channelCount: 1, values: Float64Array.from(vals),
      };
      const lines = writeBvh(f, { decimals: d }).trimEnd().split('\n').slice(-vals.length);
      lines.forEach((line, k) => {
        expect(line).not.toMatch(/^-0\.?0*$/);
        expect(line).toMatch(d > 0 ? new RegExp(`^-?\\d+(e\\+\\d+)?\\.?\\d{0,${d}}$`) : /^-?\d+(e\+\d+)?$/);
        expect(Math.abs(Number(line) - vals[k])).toBeLessThanOrEqual(0.5 * 10 ** -d * 1.0001 + Math.abs(vals[k]) * 1e-15);
      });
    }
  });

  it('writes columns by channelStart even when a hand-built file lists joints out of value order', () => {
    const f = parseBvh(small);
    const swapped: BvhFile = { ...f, joints: f.joints.map((j) => ({ ...j })), values: f.values.slice() };
    // Put Left Leg's values first in each row and the root's after them.
    swapped.joints[0].channelStart = 3;
    swapped.joints[1].channelStart = 0;
    for (let r = 0; r < 2; r++) {
      const row = f.values.subarray(r * 9, r * 9 + 9);
      swapped.values.set([...row.subarray(6, 9), ...row.subarray(0, 6)], r * 9);
    }
    expectSameFile(f, parseBvh(writeBvh(swapped)), 1e-6);
  });
});

describe('round trips on the real files', () => {
  for (const name of REAL_BVH_FILES) {
    it(`${name}: parse(write(x)) equals x to 1e-4`, () => {
      const a = parseBvh(readData(name), { fileName: name });
      const b = parseBvh(writeBvh(a), { fileName: `${name} (rewritten)` });
      expectSameFile(a, b, 1e-4);
      expect(b.warnings).toBeUndefined();
    });

    it(`${name}: bvhToMotion(motionToBvh(m)) gives m's world positions and rotations (1e-4), in every reading`, () => {
      const file = parseBvh(readData(name), { fileName: name });
      const { motion: m, scale } = bvhToMotion(file);
      const back = motionToBvh(m, file, scale);
      expect(back.frameCount).toBe(file.frameCount);
      expect(Math.abs(back.frameTime - file.frameTime)).toBeLessThan(1e-12);
      // The writing rule: position channels (with a zero OFFSET) on the root and on joints that move.
      const J = m.skeleton.names.length;
      back.joints.forEach((j, i) => {
        const moves = i === 0 || (m.translations !== undefined && Array.from({ length: m.frameCount }, (_, f) =>
          [0, 1, 2].some((k) => m.translations![(f * J + i) * 3 + k] !== m.translations![i * 3 + k])).some(Boolean));
        expect(j.channels.filter((c) => c.endsWith('position')).length, j.name).toBe(moves ? 3 : 0);
        if (moves) expect(j.offset).toEqual([0, 0, 0]);
        expect(j.channels.filter((c) => c.endsWith('rotation')), j.name).toEqual(file.joints[i].channels.filter((c) => c.endsWith('rotation')));
      });
      const world = (x: Motion) => forwardKinematics(x.skeleton.parents, x.skeleton.offsets, x.rotations, x.rootPositions, x.translations).positions;
      const want = world(m);
      // Through the text as well, as a user would save it; and in both readings of position channels.
      const text = writeBvh(back);
      for (const m2 of [bvhToMotion(back).motion, ...(['auto', 'absolute', 'relative'] as const).map((mode) =>
        bvhToMotion(parseBvh(text), { positionChannels: mode }).motion)]) {
        expect(m2.skeleton.names).toEqual(m.skeleton.names);
        expect(Array.from(m2.skeleton.parents)).toEqual(Array.from(m.skeleton.parents));
        expect(maxRotDiff(m2.rotations, m.rotations)).toBeLessThan(1e-4);
        expect(maxAbsDiff(world(m2), want)).toBeLessThan(1e-4 * Math.max(1, scale));
        expect(m2.fps).toBeCloseTo(m.fps, 9);
      }
      // Euler curves are unwrapped: no jump of more than 180 degrees between frames on any rotation channel.
      const C = back.channelCount;
      let jump = 0;
      for (const j of back.joints) {
        j.channels.forEach((ch, c) => {
          if (!ch.endsWith('rotation')) return;
          for (let f = 1; f < back.frameCount; f++) {
            jump = Math.max(jump, Math.abs(back.values[f * C + j.channelStart + c] - back.values[(f - 1) * C + j.channelStart + c]));
          }
        });
      }
      expect(jump).toBeLessThanOrEqual(180);
    });
  }
});

describe('motionToBvh with fewer than three rotation channels', () => {
  const text = [
    'HIERARCHY', 'ROOT R', '{', 'OFFSET 0 0 0', 'CHANNELS 4 Yposition Xposition Yrotation Zposition',
    'JOINT Hinge', '{', 'OFFSET 0 10 0', 'CHANNELS 1 Xrotation',
    'JOINT Saddle', '{', 'OFFSET 0 10 0', 'CHANNELS 2 Zrotation Xrotation', 'End Site', '{', 'OFFSET 0 5 0', '}', '}', '}', '}',
    'MOTION', 'Frames: 4', 'Frame Time: 0.1',
    '1 2 30 3 170 10 20', '1 2 -179 3 -170 -100 80', '1 2 0 3 45 179 -80', '1 2 90 3 0 0 0',
  ].join('\n');

  it('expressible rotations come back exactly (values up to 360-degree unwrapping)', () => {
    const file = parseBvh(text);
    const { motion, scale } = bvhToMotion(file, { units: 'cm' });
    const back = motionToBvh(motion, file, scale);
    expect(maxRotDiff(bvhToMotion(back, { units: 'cm' }).motion.rotations, motion.rotations)).toBeLessThan(1e-6);
    expect(maxAbsDiff(back.values.subarray(0, 4), [1, 2, 30, 3])).toBeLessThan(1e-5); // root: positions in any order
    // Hinge X: 170, -170 (unwrapped to 190), 45, 0 (unwrapped to 45 -> 0).
    const hinge = [0, 1, 2, 3].map((f) => back.values[f * 7 + 4]);
    [170, 190, 45, 0].forEach((want, f) => expect(hinge[f]).toBeCloseTo(want, 3));
  });

  it('a rotation the channels cannot hold is approximated (hinge keeps the twist about its axis)', () => {
    const file = parseBvh(text);
    const { motion } = bvhToMotion(file, { units: 'cm' });
    // Joint 1 (Hinge): replace by a rotation of 40 degrees about X followed by 25 about Y (not expressible).
    const s = Math.sin, c = Math.cos, a = (40 * Math.PI) / 360, b = (25 * Math.PI) / 360;
    const q = [c(a) * c(b), s(a) * c(b), c(a) * s(b), s(a) * s(b)]; // Rx(40) * Ry(25)
    motion.rotations.set(q, 4);
    const back = motionToBvh(motion, file, 1);
    const twist = (2 * Math.atan2(q[1], q[0]) * 180) / Math.PI;
    expect(back.values[4]).toBeCloseTo(twist, 4);
    expect(back.values[4]).toBeCloseTo(40, 4); // the twist of Rx(40) Ry(25) about X is exactly 40 degrees
  });

  it('rejects a motion on another skeleton', () => {
    const file = parseBvh(text);
    const { motion } = bvhToMotion(file, { units: 'cm' });
    const renamed: Motion = { ...motion, skeleton: { ...motion.skeleton, names: ['R', 'Hinge', 'Other'] } };
    expect(() => motionToBvh(renamed, file, 1)).toThrow(/joint 2 is 'Other' in the motion but 'Saddle' in the template/);
    const fewer: Motion = { ...motion, skeleton: { ...motion.skeleton, names: ['R', 'Hinge'] } };
    expect(() => motionToBvh(fewer, file, 1)).toThrow(/motion has 2 joints, the BVH template has 3/);
    expect(() => motionToBvh(motion, file, 0)).toThrow(/scale must be a positive number/);
  });
});
