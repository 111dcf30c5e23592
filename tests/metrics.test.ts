import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import {
  CANONICAL_JOINTS, contactMetrics, copyRetarget, floorHeight, footContacts, footSkate, forwardKinematics, height, importBvh, mseHLong, mseHShort,
  kneeAngles, kneePop, rmsError, shortWindows, smoothnessRatio, type Motion,
} from '../src/index.js';
import { dataFile } from './helpers/data.js';

const J = 22;
const positionsOf = (m: Motion) => forwardKinematics(m.skeleton.parents, m.skeleton.offsets, m.rotations, m.rootPositions).positions;

describe('MSE_h', () => {
  it('is zero for the copy baseline when the target is the source scaled uniformly', () => {
    const src = importBvh(readFileSync(dataFile('01_03.bvh'), 'utf8')).clip;
    for (const s of [0.5, 1.25]) {
      const target = { ...src.skeleton, offsets: src.skeleton.offsets.map((x) => x * s) };
      const copy = copyRetarget(src, target);
      const exact: Motion = { ...src, skeleton: target, rootPositions: src.rootPositions.map((x) => x * s) };
      const H = height(target);
      expect(mseHLong(positionsOf(copy), positionsOf(exact), J, H)).toBeLessThan(1e-8);
      expect(mseHShort(positionsOf(copy), positionsOf(exact), J, H)).toBeLessThan(1e-8);
      expect(rmsError(positionsOf(copy), positionsOf(exact), H)).toBeGreaterThan(0); // not aligned: a constant offset
    }
  });

  it('has the known value for a constant offset and ignores the frame-0 root offset', () => {
    const F = 10;
    const ref = new Float32Array(F * J * 3);
    const pred = ref.map((_, i) => (i % 3 === 0 ? 5 : 0)); // every joint 5 cm along x: removed by the alignment
    expect(mseHLong(pred, ref, J, 100)).toBeCloseTo(0, 10);
    // One joint 10 cm off in every frame after alignment: (100 / J) / H per frame.
    const off = Float32Array.from(ref);
    for (let f = 0; f < F; f++) off[(f * J + 5) * 3 + 1] = 10;
    expect(mseHLong(off, ref, J, 100)).toBeCloseTo(100 / J / 100, 8);
  });

  it('cuts the short protocol into 120-frame windows', () => {
    expect(shortWindows(100)).toEqual([[0, 100]]);
    expect(shortWindows(250)).toEqual([[0, 120], [120, 240]]);
    expect(shortWindows(280)).toEqual([[0, 120], [120, 240], [240, 280]]);
  });
});

describe('foot skate', () => {
  const F = 60, fps = 30, H = 100;
  const clip = (footX: (f: number) => number) => {
    const p = new Float32Array(F * J * 3);
    for (let f = 0; f < F; f++) {
      for (const name of ['LeftFoot', 'LeftToeBase', 'RightFoot', 'RightToeBase']) {
        const j = CANONICAL_JOINTS.indexOf(name);
        p[(f * J + j) * 3] = footX(f);
        p[(f * J + j) * 3 + 1] = 2;
      }
    }
    return p;
  };
  it('a foot held still has no skate', () => {
    const still = clip(() => 0);
    const contacts = footContacts(still, H, fps);
    expect(contacts.every((c) => c === 1)).toBe(true);
    expect(footSkate(still, contacts, fps).cmPerS).toBe(0);
  });
  it('a sliding foot has the speed it slides at', () => {
    const contacts = footContacts(clip(() => 0), H, fps); // contacts from a planted source
    const sliding = clip((f) => (f * 12) / fps); // 12 cm/s
    expect(footSkate(sliding, contacts, fps).cmPerS).toBeCloseTo(12, 4);
    // A fast foot (far above the speed threshold) is not in contact.
    const fast = footContacts(clip((f) => f * 10), H, fps);
    expect(fast.some((c) => c === 1)).toBe(false);
  });
});

describe('contact metrics', () => {
  const F = 31;
  /** Body at 90 cm; the toes at 2 cm and the feet at 8 cm, still: all in contact, floor 2 cm. */
  const feet = () => {
    const p = new Float32Array(F * J * 3);
    for (let f = 0; f < F; f++) {
      for (let j = 0; j < J; j++) p[(f * J + j) * 3 + 1] = 90;
      ['LeftFoot', 'LeftToeBase', 'RightFoot', 'RightToeBase'].forEach((n, k) => {
        const o = (f * J + CANONICAL_JOINTS.indexOf(n)) * 3;
        p[o] = 10 * (k - 1.5); p[o + 1] = k % 2 === 0 ? 8 : 2;
      });
    }
    return p;
  };
  it('has the known values for a lowered body and a uniform scaling', () => {
    const src = feet();
    const c = footContacts(src, 150, 30);
    expect(floorHeight(src)).toBeCloseTo(2, 6);
    const scaled = contactMetrics(src.map((x) => x * 1.5), src, c, 1.5);
    expect(scaled.footPenetrationCm).toBe(0);
    expect(scaled.footBelowFloorFrac).toBe(0);
    expect(scaled.contactHeightErrCm).toBeCloseTo(0, 5);
    expect(scaled.contactFrames).toBe(124);
    const low = src.map((x, i) => (i % 3 === 1 ? x - 3 : x));
    const m = contactMetrics(low, src, c, 1);
    expect(m.footPenetrationCm).toBeCloseTo(3, 5);
    expect(m.footPenetrationMaxCm).toBeCloseTo(3, 5);
    expect(m.footBelowFloorFrac).toBeCloseTo(0.5, 9); // the toes; the feet are still 3 cm above
    expect(m.contactHeightErrCm).toBeCloseTo(0, 5);
    const none = contactMetrics(src, src, new Uint8Array(F * 4), 1);
    expect([none.footBelowFloorFrac, none.contactHeightErrCm, none.contactFrames]).toEqual([0, 0, 0]);
  });
  it('knee angles: straight is 180, a right angle 90; knee pop is the largest step', () => {
    const p = new Float32Array(3 * J * 3);
    const set = (f: number, n: string, v: number[]) => p.set(v, (f * J + CANONICAL_JOINTS.indexOf(n)) * 3);
    for (let f = 0; f < 3; f++) {
      for (const side of ['Left', 'Right']) { set(f, `${side}UpLeg`, [0, 90, 0]); set(f, `${side}Leg`, [0, 50, 0]); set(f, `${side}Foot`, [0, 10, 0]); }
    }
    set(1, 'LeftFoot', [0, 50, -40]);
    set(2, 'LeftFoot', [0, 50 - 40 * Math.cos(Math.PI / 6), -40 * Math.sin(Math.PI / 6)]);
    const a = kneeAngles(p);
    [180, 180, 90, 180, 150, 180].forEach((v, i) => expect(a[i]).toBeCloseTo(v, 3));
    expect(kneePop(p)).toBeCloseTo(90, 3);
    expect(kneePop(p.subarray(0, J * 3))).toBe(0);
  });
});

describe('smoothness', () => {
  it('is 1 for the source itself and grows with jitter', () => {
    const src = importBvh(readFileSync(dataFile('test2.bvh'), 'utf8')).clip;
    const short: Motion = { ...src, frameCount: 300, rotations: src.rotations.slice(0, 300 * J * 4), rootPositions: src.rootPositions.slice(0, 900) };
    const p = positionsOf(short);
    const H = height(short.skeleton);
    expect(smoothnessRatio(p, H, p, H, 30)).toBeCloseTo(1, 6);
    const jitter = p.map((x, i) => x + (Math.floor(i / (J * 3)) % 2 ? 1 : -1));
    expect(smoothnessRatio(jitter, H, p, H, 30)).toBeGreaterThan(2);
  });
});
