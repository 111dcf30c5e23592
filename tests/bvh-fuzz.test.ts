/**
 * Seeded random mutations of excerpts of the real files. Whatever the damage, parseBvh must either return a
 * consistent file with finite values or throw a BvhError with a line number inside the text; never crash with
 * another error, never hang, never return NaN or Infinity. What parses must also survive bvhToMotion and FK.
 */
import { describe, expect, it } from 'vitest';
import { BvhError, bvhToMotion, parseBvh, type BvhFile } from '../src/bvh/index.js';
import { forwardKinematics } from '../src/math/fk.js';
import { readData, REAL_BVH_FILES } from './helpers/data.js';
import { rng } from './helpers/random.js';
import { excerpt, mutate } from './helpers/mutations.js';

const CASES_PER_FILE = 500; // x 6 files = 3000 mutated files
const EXCERPT_FRAMES = 20;
// A hang bound, not a benchmark: a 20 KB excerpt parses in well under 1 ms, but the test machine is shared and a
// GC pause or a busy core can stretch one parse to tens of milliseconds.
const MAX_PARSE_MS = 1000;


function checkParsed(f: BvhFile): void {
  expect(f.values.length).toBe(f.frameCount * f.channelCount);
  expect(f.frameCount).toBeGreaterThan(0);
  expect(Number.isFinite(f.frameTime) && f.frameTime > 0).toBe(true);
  for (let i = 0; i < f.values.length; i++) if (!Number.isFinite(f.values[i])) throw new Error(`value ${i} is ${f.values[i]}`);
  let start = 0;
  f.joints.forEach((j, i) => {
    expect(j.parent).toBeLessThan(i);
    expect(i === 0 ? j.parent === -1 : j.parent >= 0).toBe(true);
    expect(j.channelStart).toBe(start);
    start += j.channels.length;
    for (const v of [...j.offset, ...j.endSites.flat()]) if (!Number.isFinite(v)) throw new Error(`offset of ${j.name} is ${v}`);
  });
  expect(start).toBe(f.channelCount);
  // What parses must convert and animate without NaN (or refuse absurd lengths with a RangeError).
  let m;
  try {
    m = bvhToMotion(f).motion;
  } catch (e) {
    expect(e).toBeInstanceOf(RangeError);
    return;
  }
  const { positions } = forwardKinematics(m.skeleton.parents, m.skeleton.offsets, m.rotations, m.rootPositions, m.translations);
  for (const a of [m.rotations, positions]) for (let i = 0; i < a.length; i++) if (!Number.isFinite(a[i])) throw new Error('non-finite FK');
}

describe('fuzz: mutated real files never crash, hang or yield non-finite values', () => {
  for (const [fi, name] of REAL_BVH_FILES.entries()) {
    it(`${name}: ${CASES_PER_FILE} mutations`, () => {
      const base = excerpt(readData(name), EXCERPT_FRAMES);
      checkParsed(parseBvh(base, { fileName: name })); // the excerpt itself is valid
      const r = rng(1000 + fi);
      const stats = { parsed: 0, errors: 0 };
      const byKind = new Map<string, number>();
      let slowest = 0;
      for (let n = 0; n < CASES_PER_FILE; n++) {
        const { text, applied } = mutate(base, r);
        const lineCount = text.split(/\r\n|\r|\n/).length;
        const t0 = performance.now();
        let file: BvhFile | undefined;
        try {
          file = parseBvh(text, { fileName: 'fuzz.bvh' });
        } catch (e) {
          if (!(e instanceof BvhError)) {
            throw new Error(`case ${n} (${applied.join(', ')}) threw a non-BvhError: ${String(e)}`);
          }
          expect(e.line, `case ${n} (${applied.join(', ')}): ${e.message}`).toBeGreaterThanOrEqual(1);
          expect(e.line, `case ${n}: ${e.message}`).toBeLessThanOrEqual(lineCount);
          expect(e.message.startsWith(`fuzz.bvh:${e.line}: `)).toBe(true);
          const kind = e.reason.replace(/["(].*$/, '').slice(0, 40);
          byKind.set(kind, (byKind.get(kind) ?? 0) + 1);
          stats.errors++;
        }
        slowest = Math.max(slowest, performance.now() - t0);
        if (file) {
          stats.parsed++;
          checkParsed(file);
        }
      }
      expect(slowest).toBeLessThan(MAX_PARSE_MS);
      expect(stats.parsed + stats.errors).toBe(CASES_PER_FILE);
      // The mutations must exercise the error paths broadly, not just one message.
      expect(stats.errors).toBeGreaterThan(CASES_PER_FILE / 4);
      expect(byKind.size).toBeGreaterThan(8);
    });
  }
});

describe('pathological inputs stay linear and never overflow the stack', () => {
  it('20,000 nested joints', () => {
    const depth = 20000;
    const parts = ['HIERARCHY', 'ROOT J0', '{', 'OFFSET 0 0 0', 'CHANNELS 3 Zrotation Xrotation Yrotation'];
    for (let i = 1; i < depth; i++) parts.push(`JOINT J${i}`, '{', 'OFFSET 0 1 0', 'CHANNELS 1 Xrotation');
    for (let i = 0; i < depth; i++) parts.push('}');
    parts.push('MOTION', 'Frames: 1', 'Frame Time: 0.1', new Array(depth + 2).fill('1').join(' '));
    const t0 = performance.now();
    const f = parseBvh(parts.join('\n'));
    expect(f.joints.length).toBe(depth);
    expect(f.channelCount).toBe(depth + 2);
    expect(performance.now() - t0).toBeLessThan(5000);
    const { motion } = bvhToMotion(f, { units: 'cm' });
    expect(motion.rotations.length).toBe(depth * 4);
  });

  it('unclosed nesting, a megabyte of one token, a million braces', () => {
    const cases = [
      'HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\n' + 'JOINT B\n{\nOFFSET 0 0 0\n'.repeat(50000),
      'HIERARCHY\nROOT ' + 'x'.repeat(1 << 20),
      'HIERARCHY\n' + '{'.repeat(1 << 20),
      'HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\nFrame Time: 1\n' + '7'.repeat(1 << 20),
    ];
    for (const text of cases) {
      const t0 = performance.now();
      let err: unknown;
      try {
        parseBvh(text);
      } catch (e) {
        err = e;
      }
      expect(err).toBeInstanceOf(BvhError);
      expect(performance.now() - t0).toBeLessThan(5000);
    }
  });
});
