/**
 * The byte-buffer BVH writer (src/bvh/write.ts, src/bvh/format.ts) and the fused export (src/io.ts exportBvh)
 * give exactly the text of the code they replaced, kept verbatim in tests/helpers/reference-*.ts: every
 * registry clip rewritten, retargeted clips exported onto several presets (with and without position channels,
 * odd channel orders, 1- and 2-channel joints), and random values at the edges of the number rule.
 */
import { describe, expect, it } from 'vitest';
import { parseBvh } from '../src/bvh/parse.js';
import { bvhToMotion, motionToBvh } from '../src/bvh/motion.js';
import type { BvhFile, BvhJoint, ChannelName } from '../src/bvh/types.js';
import { writeBvh } from '../src/bvh/write.js';
import { fixedText, writeFixed, writeFixed6, MAX_FIXED_BYTES } from '../src/bvh/format.js';
import { exportBvh, importParsedBvh, NonFiniteError } from '../src/io.js';
import { presetRig } from '../src/skeleton/presets.js';
import { copyRetarget } from '../src/retarget/copy.js';
import type { CanonicalRig, Motion } from '../src/types.js';
import { writeBvh as refWriteBvh } from './helpers/reference-bvh-writer.js';
import { motionToBvh as refMotionToBvh } from './helpers/reference-bvh-motion.js';
import { exportBvh as refExportBvh } from './helpers/reference-export.js';
import { readData, REAL_BVH_FILES } from './helpers/data.js';
import { rng } from './helpers/random.js';

/** The first line where two texts differ, for a readable failure. */
function firstDiff(a: string, b: string): string {
  if (a === b) return '';
  const la = a.split('\n'), lb = b.split('\n');
  for (let i = 0; i < Math.max(la.length, lb.length); i++) {
    if (la[i] !== lb[i]) return `line ${i + 1}: ${JSON.stringify(la[i]?.slice(0, 200))} vs ${JSON.stringify(lb[i]?.slice(0, 200))}`;
  }
  return 'same lines, different text';
}
const expectSameText = (now: string, before: string) => expect(firstDiff(now, before)).toBe('');

const files = new Map<string, BvhFile>();
const parsed = (name: string): BvhFile => {
  if (!files.has(name)) files.set(name, parseBvh(readData(name), { fileName: name }));
  return files.get(name)!;
};

describe('writeBvh gives the text of the writer it replaced', () => {
  for (const name of REAL_BVH_FILES) {
    it(`${name}, decimals 6 (default), 0, 3, 7 and 15`, () => {
      const f = parsed(name);
      expectSameText(writeBvh(f), refWriteBvh(f));
      for (const d of [0, 3, 7, 15]) expectSameText(writeBvh(f, { decimals: d }), refWriteBvh(f, { decimals: d }));
    });
  }

  /** Values at the edges of the rule: signs of zero, ties, the 1e9 switch, toFixed's exponent form, non-finite. */
  function edgeValues(r: () => number): number[] {
    const out: number[] = [0, -0, 1e-7, -1e-7, 5e-7, -5e-7, 4.9999999e-7, 1e-6, -1e-6, 0.5, -0.5, 1.5, 2.5, 0.0000005,
      0.1234565, 1.0000005, -2.0000015, 123.4567895, 999999.9999995, 1e9, -1e9, 999999999.9999997, 999999999.9999995,
      1e9 - 1e-6, 1e15, 1e20, 1e21, -1e21, 1.5e21, 1e22, 1e100, -1e300, 5e-324, -5e-324, Number.MAX_VALUE,
      Number.MIN_VALUE, Number.EPSILON, 2 ** 31, 2 ** 31 - 0.5, -(2 ** 31), 2 ** 53, 2 ** 53 + 2, NaN, Infinity, -Infinity];
    for (let i = 0; i < 3000; i++) {
      const k = r();
      const s = r() < 0.5 ? -1 : 1;
      if (k < 0.25) {
        // Exact decimal ties at 0..6 decimals and their neighbouring doubles.
        const d = Math.floor(r() * 7), m = Math.floor(r() * 10 ** (1 + Math.floor(r() * 8)));
        const x = (m + 0.5) / 10 ** d;
        out.push(s * x, s * nextUp(x), s * nextDown(x));
      } else if (k < 0.5) out.push(s * (r() - 0.5) * 360);
      else if (k < 0.7) out.push(s * r() * 10 ** Math.floor(r() * 24 - 10));
      else if (k < 0.8) out.push(s * Math.floor(r() * 1e6) / 1e6);
      else if (k < 0.9) out.push(Math.fround(s * r() * 1000));
      else out.push(s * 2 ** Math.floor((r() - 0.5) * 2000) * r());
    }
    return out;
  }

  it('random values at the edges, decimals 0 to 15 (per number and as whole files)', () => {
    const r = rng(7);
    const vals = edgeValues(r);
    const buf = new Uint8Array(MAX_FIXED_BYTES);
    const bad: string[] = [];
    for (let d = 0; d <= 15; d++) {
      for (const x of vals) {
        const n = writeFixed(buf, 0, x, d);
        const got = String.fromCharCode(...buf.subarray(0, n));
        // The reference rule, applied through the reference writer on a one-value file.
        if (got !== fixedText(x, d) && bad.length < 5) bad.push(`${x} d=${d}: ${got} vs ${fixedText(x, d)}`);
      }
    }
    const view = new DataView(buf.buffer);
    for (const x of vals) {
      const got = String.fromCharCode(...buf.subarray(0, writeFixed6(view, buf, 0, x)));
      if (got !== fixedText(x, 6) && bad.length < 5) bad.push(`${x} (writeFixed6): ${got} vs ${fixedText(x, 6)}`);
    }
    expect(bad).toEqual([]);
    // Whole files through both writers: the number rule, the column order and the layout at once.
    const C = 9;
    const F = Math.ceil(vals.length / C);
    const values = new Float64Array(F * C);
    values.set(vals);
    const file = parseBvh(readSmall());
    const big: BvhFile = { ...file, frameCount: F, values };
    for (const d of [0, 1, 2, 4, 6, 7, 10, 15]) expectSameText(writeBvh(big, { decimals: d }), refWriteBvh(big, { decimals: d }));
    // OFFSETs and End Sites take the same rule.
    const odd: BvhFile = {
      ...big,
      joints: big.joints.map((j, i) => ({ ...j, offset: [vals[i], -0, 1e21] as [number, number, number], endSites: j.endSites.map(() => [1e-7, NaN, -5e-7] as [number, number, number]) })),
    };
    expectSameText(writeBvh(odd), refWriteBvh(odd));
  });

  it('a hand-built file whose channelStarts are not in hierarchy order, several roots, no frames', () => {
    const f = parseBvh(readSmall());
    // Swap the two joints' columns: the writer must follow the hierarchy, not the storage order.
    const swapped: BvhFile = {
      ...f,
      joints: [{ ...f.joints[0], channelStart: 3 }, { ...f.joints[1], channelStart: 0 }, ...f.joints.slice(2)],
      values: Float64Array.from({ length: f.values.length }, (_, i) => i * 1.25 - 3),
    };
    expectSameText(writeBvh(swapped), refWriteBvh(swapped));
    const twoRoots: BvhFile = { ...f, joints: f.joints.map((j) => ({ ...j, parent: -1 })) };
    expectSameText(writeBvh(twoRoots), refWriteBvh(twoRoots));
    const empty: BvhFile = { ...f, frameCount: 0, values: new Float64Array(0) };
    expectSameText(writeBvh(empty), refWriteBvh(empty));
    expect(() => writeBvh({ ...f, channelCount: f.channelCount + 1 })).toThrow(/channelCount/);
  });
});

/** A 3-joint file with 6 + 3 + 0 channels. */
function readSmall(): string {
  return [
    'HIERARCHY', 'ROOT Hips', '{', 'OFFSET 0 0 0', 'CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
    'JOINT Left Leg', '{', 'OFFSET 1 -2 0', 'CHANNELS 3 Zrotation Xrotation Yrotation',
    'JOINT Foot', '{', 'OFFSET 0 -3 0', 'CHANNELS 0', 'End Site', '{', 'OFFSET 0 -1 1', '}', '}', '}',
    '}', 'MOTION', 'Frames: 1', 'Frame Time: 0.0083333', '0 1 2 3 4 5 6 7 8',
  ].join('\n');
}

function nextUp(x: number): number {
  const b = new Float64Array([x]), u = new BigUint64Array(b.buffer);
  u[0] += x >= 0 ? 1n : -1n;
  return b[0];
}
function nextDown(x: number): number {
  const b = new Float64Array([x]), u = new BigUint64Array(b.buffer);
  u[0] += x > 0 ? -1n : 1n;
  return b[0];
}

/** A template with other rotation orders (and 1- and 2-channel joints) on the same joints. */
function reorder(file: BvhFile): BvhFile {
  const orders: ChannelName[][] = [
    ['Xrotation', 'Zrotation', 'Yrotation'], ['Yrotation', 'Xrotation', 'Zrotation'], ['Xrotation', 'Yrotation', 'Zrotation'],
    ['Zrotation', 'Xrotation'], ['Yrotation'], ['Yrotation', 'Zrotation', 'Xrotation'],
  ];
  let start = 0;
  const joints: BvhJoint[] = file.joints.map((j, i) => {
    const pos = j.channels.filter((c) => c.endsWith('position'));
    const rot = i === 0 ? ['Yrotation', 'Xrotation', 'Zrotation'] as ChannelName[] : orders[i % orders.length];
    // The root's position channels after its rotations: an odd place they must keep.
    const channels = i === 0 ? [...rot, ...pos] : [...pos, ...rot];
    const out = { ...j, channels, channelStart: start };
    start += channels.length;
    return out;
  });
  return { ...file, joints, channelCount: start, values: new Float64Array(file.frameCount * start) };
}

describe('exportBvh gives the text of the export it replaced', () => {
  const sources = REAL_BVH_FILES.map((n) => ({ name: n, src: importParsedBvh(parsed(n), { fileName: n }) }));
  const presets = ['cmu', 'lafan1', 'rigify', 'child', 'tall'];

  it('every registry clip onto its own rig (position channels where the file has them: test3.bvh everywhere)', () => {
    for (const { name, src } of sources) {
      const clip = firstFrames(src.clip, 1500);
      const rig = src.rig;
      const a = exportBvh(clip, rig), b = refExportBvh(clip, rig);
      expect(firstDiff(a, b), name).toBe('');
    }
  });

  it(`retargeted (copy) onto the presets ${presets.join(', ')}, with their own and with odd channel orders`, () => {
    for (const { name, src } of sources.slice(0, 4)) {
      const clip = firstFrames(src.clip, 600);
      for (const p of presets) {
        const rig: CanonicalRig = presetRig(p);
        const m: Motion = copyRetarget(clip, rig.skeleton);
        expect(firstDiff(exportBvh(m, rig), refExportBvh(m, rig)), `${name} -> ${p}`).toBe('');
        const odd = reorder(rig.source!.bvh);
        expect(firstDiff(exportBvh(m, rig, odd, rig.source!.scale), refExportBvh(m, rig, odd, rig.source!.scale)), `${name} -> ${p} (odd orders)`).toBe('');
      }
    }
  });

  it('motionToBvh gives bit-identical files (Euler angles, unwrapping, varying translations) in any channel order', () => {
    for (const name of REAL_BVH_FILES) {
      const file = parsed(name);
      const { motion, scale } = bvhToMotion(file); // test3.bvh: translations on every joint
      for (const tpl of [file, reorder(file)]) {
        const a = motionToBvh(motion, tpl, scale), b = refMotionToBvh(motion, tpl, scale);
        expect(bitsEqual(a.values, b.values), name).toBe(true);
        expect({ ...a, values: null }).toEqual({ ...b, values: null });
      }
    }
  });

  it('non-finite results fail with the same error (joint, frame) and nothing is written', () => {
    const rig = presetRig('child');
    const src = sources[0].src;
    const m = copyRetarget(src.clip, rig.skeleton);
    const bad = { ...m, rootPositions: Float32Array.from(m.rootPositions) };
    bad.rootPositions[3 * 7 + 1] = Infinity; // frame 8, the root's Y
    const err = (fn: () => unknown): unknown => { try { fn(); } catch (e) { return e; } return null; };
    const a = err(() => exportBvh(bad, rig)), b = err(() => refExportBvh(bad, rig));
    expect(a).toBeInstanceOf(NonFiniteError);
    expect((a as Error).message).toBe((b as Error).message);
    const r = { ...m, rotations: Float32Array.from(m.rotations) };
    r.rotations[(40 * 22 + 5) * 4] = NaN;
    const c = err(() => exportBvh(r, rig)), d = err(() => refExportBvh(r, rig));
    expect((c as Error)?.message).toBe((d as Error)?.message);
    const slow = { ...m, fps: 0 };
    expect((err(() => exportBvh(slow, rig)) as Error)?.message).toBe((err(() => refExportBvh(slow, rig)) as Error)?.message);
  });
});

/** The first `n` frames of a canonical clip. */
function firstFrames(m: Motion, n: number): Motion {
  if (m.frameCount <= n) return m;
  const J = m.skeleton.names.length;
  return { ...m, frameCount: n, rotations: m.rotations.slice(0, n * J * 4), rootPositions: m.rootPositions.slice(0, n * 3) };
}

/** Same bits (so NaN = NaN and 0 != -0). */
function bitsEqual(a: Float64Array | Float32Array, b: Float64Array | Float32Array): boolean {
  if (a.length !== b.length || a.constructor !== b.constructor) return false;
  const x = new Uint8Array(a.buffer, a.byteOffset, a.byteLength), y = new Uint8Array(b.buffer, b.byteOffset, b.byteLength);
  for (let i = 0; i < x.length; i++) if (x[i] !== y[i]) return false;
  return true;
}
