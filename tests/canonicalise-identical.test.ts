/**
 * Reading and canonicalising give bit-identical float32 arrays to the code they replaced (kept verbatim in
 * tests/helpers/reference-*.ts): bvhToMotion, canonicalise (rig and clip), canonicalToMotion, on every registry
 * clip and onto several presets; parseBvh gives bit-identical values.
 */
import { describe, expect, it } from 'vitest';
import { parseBvh } from '../src/bvh/parse.js';
import { bvhToMotion } from '../src/bvh/motion.js';
import { canonicalise, canonicalToMotion } from '../src/skeleton/canonicalise.js';
import { presetRig } from '../src/skeleton/presets.js';
import { copyRetarget } from '../src/retarget/copy.js';
import { qnormalizeAll, qtoEulerDegAt } from '../src/math/quat.js';
import type { Motion } from '../src/types.js';
import { parseBvh as refParseBvh } from './helpers/reference-bvh-parse.js';
import { bvhToMotion as refBvhToMotion } from './helpers/reference-bvh-motion.js';
import { canonicalise as refCanonicalise, canonicalToMotion as refCanonicalToMotion } from './helpers/reference-canonicalise.js';
import { qnormalizeAll as refQnormalizeAll, qtoEulerDegAt as refQtoEulerDegAt } from './helpers/reference-quat.js';
import { generateClip, readData, REAL_BVH_FILES } from './helpers/data.js';
import { rng } from './helpers/random.js';

/** Same bits (NaN = NaN, 0 != -0); the index of the first difference, -1 when none. */
function firstBitDiff(a: ArrayLike<number> & ArrayBufferView, b: ArrayLike<number> & ArrayBufferView): number {
  if (a.length !== b.length || a.constructor !== b.constructor) return -2;
  const x = new Uint8Array(a.buffer, a.byteOffset, a.byteLength), y = new Uint8Array(b.buffer, b.byteOffset, b.byteLength);
  const w = a.byteLength / a.length;
  for (let i = 0; i < x.length; i++) if (x[i] !== y[i]) return Math.floor(i / w);
  return -1;
}
const expectBits = (a: Float32Array | Float64Array, b: Float32Array | Float64Array, what: string) => expect(firstBitDiff(a, b), what).toBe(-1);

function expectSameMotion(a: Motion, b: Motion, what: string): void {
  expectBits(a.rotations, b.rotations, `${what}: rotations`);
  expectBits(a.rootPositions, b.rootPositions, `${what}: rootPositions`);
  expect(!!a.translations, `${what}: translations`).toBe(!!b.translations);
  if (a.translations) expectBits(a.translations, b.translations!, `${what}: translations`);
  expectBits(a.skeleton.offsets, b.skeleton.offsets, `${what}: offsets`);
  expect(a.skeleton.names).toEqual(b.skeleton.names);
  expect(a.fps).toBe(b.fps);
  expect(a.frameCount).toBe(b.frameCount);
}

describe('reading and canonicalising are bit-identical to the code they replaced', () => {
  const texts = [...REAL_BVH_FILES.map((n) => ({ name: n, text: readData(n) })), { name: 'generateClip(3000)', text: generateClip(3000).text }];

  for (const { name, text } of texts) {
    it(`${name}: parseBvh, bvhToMotion, canonicalise, canonicalToMotion`, () => {
      const f = parseBvh(text), g = refParseBvh(text);
      expectBits(f.values, g.values, 'values');
      expect({ ...f, values: null }).toEqual({ ...g, values: null });
      const a = bvhToMotion(f), b = refBvhToMotion(f);
      expect(a.units).toBe(b.units);
      expectSameMotion(a.motion, b.motion, 'bvhToMotion');
      const ca = canonicalise(a.motion), cb = refCanonicalise(b.motion);
      expectBits(ca.rig.restAlign, cb.rig.restAlign, 'restAlign');
      expect(ca.rig.fileJoint).toEqual(cb.rig.fileJoint);
      expectBits(ca.rig.fileSkeleton.offsets, cb.rig.fileSkeleton.offsets, 'file rest offsets');
      expectSameMotion(ca.clip, cb.clip, 'motionToCanonical');
      // Back onto the rig itself and onto presets (copy retarget), as export does.
      expectSameMotion(canonicalToMotion(ca.clip, ca.rig), refCanonicalToMotion(ca.clip, ca.rig), 'canonicalToMotion (own rig)');
      for (const p of ['cmu', 'lafan1', 'rigify', 'child']) {
        const rig = presetRig(p);
        const m = copyRetarget(ca.clip, rig.skeleton);
        expectSameMotion(canonicalToMotion(m, rig), refCanonicalToMotion(m, rig), `canonicalToMotion (${p})`);
      }
    });
  }

  it('parseBvh: the same values, position, line count and errors on odd motion blocks', () => {
    const head = ['HIERARCHY', 'ROOT Hips', '{', 'OFFSET 0 0 0', 'CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
      'JOINT Leg', '{', 'OFFSET 1 -2 0', 'CHANNELS 3 Zrotation Xrotation Yrotation', 'End Site', '{', 'OFFSET 0 -3 0', '}', '}', '}', 'MOTION'].join('\n');
    const rows = ['0 1 2 3 4 5 6 7 8', '-0.0000001 1.23456789 +2 3e2 .5 5. -0 1234567890123456 0.0000000000001234',
      '\t1\t2  3 4 5 6 7 8 9 ', '1.5e-3 -2E+2 3 4 5 6 7 8 9'];
    const r = rng(11);
    const rand = () => Array.from({ length: 9 }, () => ((r() - 0.5) * 10 ** Math.floor(r() * 8)).toFixed(Math.floor(r() * 9))).join(' ');
    const body = (nl: string, extra = '') => `Frames: ${rows.length + 40}${nl}Frame Time: 0.0083333${nl}${[...rows, ...Array.from({ length: 40 }, rand)].join(nl)}${extra}`;
    const texts = [
      `${head}\n${body('\n')}\n`, `${head}\r\n${body('\r\n')}\r\n`, `${head}\r${body('\r')}`, `${head}\n${body('\n')}`,
      `${head}\n${body('\n\n \t\n')}\n\n`, `${head}\n${body('\n', '\n1 2 3 4 5 6 7 8 9\n')}`, // an extra frame line
      `${head}\n${body('\n').replace('3 4 5', '3 4 é')}`, `${head}\n${body('\n').replace('3 4 5', '3 4 NaN')}`,
      `${head}\n${body('\n').replace('3 4 5', '3 4 inf')}`, `${head}\n${body('\n').replace('3 4 5', '3 4 5 6')}`,
      `${head}\n${body('\n').replace('3 4 5', '3 4')}`, `${head}\n${body('\n').slice(0, -30)}`, `${head}\n${body('\n').replace('7 8', '7 8\u2028')}`,
      `${head}\n${body('\n').replace('0 1 2', '0 1{ 2')}`, `${head}\n${body('\n', '\nrubbish')}`,
    ];
    for (const [t, text] of texts.entries()) {
      const run = (fn: () => ReturnType<typeof parseBvh>) => { try { return fn(); } catch (e) { return (e as Error).message; } };
      const a = run(() => parseBvh(text)), b = run(() => refParseBvh(text));
      if (typeof a === 'string' || typeof b === 'string') { expect(a, `text ${t}`).toBe(b); continue; }
      expectBits(a.values, b.values, `text ${t}: values`);
      expect({ ...a, values: null }, `text ${t}`).toEqual({ ...b, values: null });
    }
  });

  it('qnormalizeAll and qtoEulerDegAt: the same bits on random, scaled, tiny, zero and non-finite quaternions', () => {
    const r = rng(3);
    const N = 50_000;
    const q = new Float32Array(N * 4);
    for (let i = 0; i < q.length; i++) {
      const k = r();
      q[i] = k < 0.02 ? 0 : k < 0.03 ? -0 : k < 0.04 ? 1e-30 * r() : k < 0.045 ? NaN : k < 0.05 ? Infinity : (r() - 0.5) * 10 ** Math.floor(r() * 6 - 3);
    }
    expectBits(qnormalizeAll(Float32Array.from(q)), refQnormalizeAll(Float32Array.from(q)), 'qnormalizeAll');
    const orders = [[0, 1, 2], [2, 1, 0], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1]];
    const a = new Float64Array(N * 3), b = new Float64Array(N * 3);
    for (let i = 0; i < N; i++) {
      const [x, y, z] = orders[i % 6];
      qtoEulerDegAt(a, i * 3, q, i * 4, x, y, z);
      refQtoEulerDegAt(b, i * 3, q, i * 4, x, y, z);
    }
    expectBits(a, b, 'qtoEulerDegAt');
  });
});
