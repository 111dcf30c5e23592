/**
 * cleanFeet (src/retarget/cleanfeet.ts) and the two-bone IK (src/math/ik.ts): known answers on synthetic
 * motions (standing still, a dragged foot, a leg too short, contacts at the ends, no contacts) and a real
 * walking clip (knees never flip, floor and skate, the upper body untouched).
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import {
  CANONICAL_JOINTS, cleanFeet, contactMetrics, copyRetarget, footSkate, height, hipHeight, importBvh, kneePop,
  motionPositions, presetRig, qfromAxisAngle, solveTwoBone, sourceFootContacts, twoBoneLeg, type Motion, type Skeleton,
} from '../src/index.js';
import { envelope } from '../src/retarget/cleanfeet.js';
import { dataFile } from './helpers/data.js';

const J = 22;
const I = (n: string) => CANONICAL_JOINTS.indexOf(n);
const LEG_JOINTS = new Set(['LeftUpLeg', 'LeftLeg', 'LeftFoot', 'RightUpLeg', 'RightLeg', 'RightFoot'].map(I));

/** F frames of a standing pose on `sk`: knees bent by `knee` radians (thigh forward by half), lowest foot joint on y = 0. */
function standing(sk: Skeleton, F: number, knee = 0.2): Motion {
  const rot = new Float32Array(F * J * 4);
  for (let i = 0; i < F * J; i++) rot[i * 4] = 1;
  const thigh = qfromAxisAngle([1, 0, 0], -knee / 2), shin = qfromAxisAngle([1, 0, 0], knee), foot = qfromAxisAngle([1, 0, 0], -knee / 2);
  for (let f = 0; f < F; f++) {
    for (const [n, q] of [['LeftUpLeg', thigh], ['RightUpLeg', thigh], ['LeftLeg', shin], ['RightLeg', shin], ['LeftFoot', foot], ['RightFoot', foot]] as const) {
      rot.set(q, (f * J + I(n)) * 4);
    }
  }
  const m: Motion = { skeleton: sk, fps: 30, frameCount: F, rotations: rot, rootPositions: new Float32Array(F * 3) };
  const p = motionPositions({ ...m, rootPositions: new Float32Array(F * 3) });
  let low = Infinity;
  for (const n of ['LeftFoot', 'LeftToeBase', 'RightFoot', 'RightToeBase']) low = Math.min(low, p[I(n) * 3 + 1]);
  for (let f = 0; f < F; f++) m.rootPositions[f * 3 + 1] = -low;
  return m;
}

const at = (p: Float32Array, f: number, name: string) => Array.from(p.subarray((f * J + I(name)) * 3, (f * J + I(name)) * 3 + 3));

describe('cleanFeet: known answers', () => {
  const sk = presetRig('cmu').skeleton;

  it('leaves a standing pose with both feet on the floor unchanged (to 1e-6)', () => {
    const m = standing(sk, 40);
    const c = sourceFootContacts(m);
    expect(Array.from(c.contacts).every((x) => x === 1)).toBe(true);
    const out = cleanFeet(m, c);
    for (let i = 0; i < m.rotations.length; i++) expect(Math.abs(out.rotations[i] - m.rotations[i])).toBeLessThan(1e-6);
    for (let i = 0; i < m.rootPositions.length; i++) expect(Math.abs(out.rootPositions[i] - m.rootPositions[i])).toBeLessThan(1e-6);
  });

  it('brings a foot dragged during a contact to rest at its pin; the hips do not move horizontally', () => {
    const F = 60, src = standing(sk, F);
    const dragged: Motion = { ...src, rotations: Float32Array.from(src.rotations) };
    for (let f = 0; f < F; f++) { // the left thigh swings forward, pulling the planted foot along
      const q = qfromAxisAngle([1, 0, 0], -0.1 - (0.3 * f) / F);
      dragged.rotations.set(q, (f * J + I('LeftUpLeg')) * 4);
    }
    const c = sourceFootContacts(src);
    const out = cleanFeet(dragged, c);
    const before = motionPositions(dragged), after = motionPositions(out);
    const pin = at(before, 0, 'LeftFoot');
    const driftBefore = Math.hypot(at(before, F - 1, 'LeftFoot')[0] - pin[0], at(before, F - 1, 'LeftFoot')[2] - pin[2]);
    expect(driftBefore).toBeGreaterThan(10);
    for (let f = 0; f < F; f++) {
      const a = at(after, f, 'LeftFoot');
      expect(Math.hypot(a[0] - pin[0], a[1] - pin[1], a[2] - pin[2])).toBeLessThan(0.01);
      expect(out.rootPositions[f * 3]).toBe(dragged.rootPositions[f * 3]);
      expect(out.rootPositions[f * 3 + 2]).toBe(dragged.rootPositions[f * 3 + 2]);
    }
    expect(footSkate(after, c.contacts, 30).cmPerS).toBeLessThan(0.01);
  });

  it('lowers the hips (vertically, smoothly) where a leg is too short to reach its pin, without NaN', () => {
    const F = 60, src = standing(sk, F, 0);
    const high: Motion = { ...src, rootPositions: Float32Array.from(src.rootPositions) };
    for (let f = 20; f < 40; f++) high.rootPositions[f * 3 + 1] += 8; // the hips jump up 8 cm, straight legs
    const c = sourceFootContacts(src);
    const out = cleanFeet(high, c);
    const p = motionPositions(out);
    expect(p.every(Number.isFinite)).toBe(true);
    expect(out.rotations.every(Number.isFinite)).toBe(true);
    for (let f = 20; f < 40; f++) expect(out.rootPositions[f * 3 + 1]).toBeLessThan(high.rootPositions[f * 3 + 1] - 7.9);
    for (let f = 0; f < F; f++) {
      expect(out.rootPositions[f * 3]).toBe(high.rootPositions[f * 3]);
      expect(at(p, f, 'LeftFoot')[1]).toBeCloseTo(at(motionPositions(src), f, 'LeftFoot')[1], 1);
    }
    // The drop itself is smooth (an envelope spread over frames), not a step of 8 cm.
    const drop = (f: number) => high.rootPositions[f * 3 + 1] - out.rootPositions[f * 3 + 1];
    let step = 0;
    for (let f = 1; f < F; f++) step = Math.max(step, Math.abs(drop(f) - drop(f - 1)));
    expect(step).toBeLessThan(3);
    expect(drop(10)).toBe(0);
  });

  it('handles contacts at the first and the last frame', () => {
    const F = 30, src = standing(sk, F);
    const c = sourceFootContacts(src);
    c.contacts.fill(0);
    for (const f of [0, 1, F - 2, F - 1]) c.contacts[f * 4] = 1; // LeftFoot planted at both ends only
    const moving: Motion = { ...src, rootPositions: Float32Array.from(src.rootPositions) };
    for (let f = 0; f < F; f++) moving.rootPositions[f * 3 + 2] += f * 0.5; // the whole body glides forward
    const out = cleanFeet(moving, c);
    const p = motionPositions(out), q = motionPositions(moving);
    expect(p.every(Number.isFinite)).toBe(true);
    expect(at(p, 1, 'LeftFoot')[2]).toBeCloseTo(at(q, 0, 'LeftFoot')[2], 2); // held at its frame-0 point
    expect(at(p, F - 1, 'LeftFoot')[2]).toBeCloseTo(at(q, F - 2, 'LeftFoot')[2], 2);
  });

  it('leaves a clip without contacts (and with every foot above the floor) unchanged', () => {
    const F = 30, src = standing(sk, F);
    const c = sourceFootContacts(src);
    c.contacts.fill(0);
    const up: Motion = { ...src, rootPositions: src.rootPositions.map((v, i) => (i % 3 === 1 ? v + 5 : v)) };
    const out = cleanFeet(up, c);
    expect(Array.from(out.rotations)).toEqual(Array.from(up.rotations));
    expect(Array.from(out.rootPositions)).toEqual(Array.from(up.rootPositions));
  });

  it('rejects contacts of another length and non-canonical motions with a clear message', () => {
    const src = standing(sk, 10);
    const c = sourceFootContacts(standing(sk, 12));
    expect(() => cleanFeet(src, c)).toThrow("cleanFeet: the source's contacts have 12 frames, the motion has 10");
    expect(() => cleanFeet(src, sourceFootContacts(src), { blendSeconds: -1 })).toThrow('option blendSeconds');
  });
});

describe('cleanFeet on a walking clip', () => {
  const src = importBvh(readFileSync(dataFile('test.bvh'), 'utf8')).clip;
  const F = 900;
  const clip: Motion = { ...src, frameCount: F, rotations: src.rotations.slice(0, F * J * 4), rootPositions: src.rootPositions.slice(0, F * 3) };
  const target = presetRig('long-legs').skeleton;
  const copy = copyRetarget(clip, target);
  const c = sourceFootContacts(clip);
  const out = cleanFeet(copy, c);
  const pc = motionPositions(copy), po = motionPositions(out), ps = motionPositions(clip);

  it('keeps every foot and toe joint on or above the target floor and lowers foot skate below the copy\'s', () => {
    const k = hipHeight(target) / hipHeight(clip.skeleton);
    const m = contactMetrics(po, ps, c.contacts, k);
    expect(m.footPenetrationMaxCm).toBeLessThan(1e-3);
    expect(m.footBelowFloorFrac).toBe(0);
    const skate = footSkate(po, c.contacts, clip.fps).cmPerS;
    expect(skate).toBeLessThan(0.6 * footSkate(pc, c.contacts, clip.fps).cmPerS);
    expect(kneePop(po)).toBeLessThan(1.5 * kneePop(ps));
  });

  it('never flips a knee across the leg plane', () => {
    // The side of the leg plane a knee is on: the sign of (thigh x shin) . the thigh's x axis (rotated by the
    // pose), the same in the copy and the cleaned output wherever the knee is bent by more than 2 degrees in both.
    for (const side of ['Left', 'Right']) {
      const [h, kn, a] = [`${side}UpLeg`, `${side}Leg`, `${side}Foot`].map(I);
      const flex = (p: Float32Array, f: number) => {
        const o = (j: number) => (f * J + j) * 3;
        const u = [0, 1, 2].map((i) => p[o(kn) + i] - p[o(h) + i]), s = [0, 1, 2].map((i) => p[o(a) + i] - p[o(kn) + i]);
        const n = [u[1] * s[2] - u[2] * s[1], u[2] * s[0] - u[0] * s[2], u[0] * s[1] - u[1] * s[0]];
        const lu = Math.hypot(...u), ls = Math.hypot(...s);
        return { n: n.map((x) => x / (lu * ls)), sin: Math.hypot(...n) / (lu * ls) };
      };
      let compared = 0;
      for (let f = 0; f < F; f++) {
        const x = flex(pc, f), y = flex(po, f);
        if (x.sin < Math.sin((2 * Math.PI) / 180) || y.sin < Math.sin((2 * Math.PI) / 180)) continue;
        expect(x.n[0] * y.n[0] + x.n[1] * y.n[1] + x.n[2] * y.n[2], `${side} knee, frame ${f}`).toBeGreaterThan(0);
        compared++;
      }
      expect(compared).toBeGreaterThan(F / 2);
    }
  });

  it('barely moves a copy onto the source scaled uniformly (RMS / height below 0.1 %)', () => {
    for (const sc of [0.8, 1.25]) {
      const sk = { ...clip.skeleton, offsets: clip.skeleton.offsets.map((v) => v * sc) };
      const cp = copyRetarget(clip, sk);
      const a = motionPositions(cleanFeet(cp, c)), b = motionPositions(cp);
      let e = 0;
      for (let i = 0; i < a.length; i++) e += (a[i] - b[i]) ** 2;
      expect(Math.sqrt(e / (a.length / 3)) / height(sk), `x${sc}`).toBeLessThan(1e-3);
    }
  });

  it('leaves the upper body and the root rotation as they were', () => {
    for (let f = 0; f < F; f++) {
      for (let j = 0; j < J; j++) {
        if (LEG_JOINTS.has(j)) continue;
        for (let i = 0; i < 4; i++) expect(out.rotations[(f * J + j) * 4 + i]).toBe(copy.rotations[(f * J + j) * 4 + i]);
      }
      expect(out.rootPositions[f * 3]).toBe(copy.rootPositions[f * 3]);
      expect(out.rootPositions[f * 3 + 2]).toBe(copy.rootPositions[f * 3 + 2]);
    }
  });
});

describe('envelope and two-bone IK', () => {
  it('the envelope is never below the signal and zero away from it', () => {
    const x = new Float64Array(50);
    x[20] = 3; x[21] = 1; x[35] = 2;
    const e = envelope(x, 6);
    for (let i = 0; i < 50; i++) expect(e[i]).toBeGreaterThanOrEqual(x[i] - 1e-12);
    expect(e[5]).toBe(0);
    expect(e[49]).toBe(0);
  });

  it('reaches a reachable target exactly, keeping the knee plane', () => {
    const leg = twoBoneLeg();
    leg.hip.set([0, 100, 0]); leg.knee.set([0, 55, 5]); leg.ankle.set([0, 10, 0]);
    leg.thigh.set([1, 0, 0, 0]); leg.shin.set([1, 0, 0, 0]); leg.hinge.set([1, 0, 0]);
    const miss = solveTwoBone(leg, 0, 30, 10);
    expect(miss).toBeLessThan(1e-9);
    expect(Math.abs(leg.knee[0])).toBeLessThan(1e-9); // still in the x = 0 plane
    expect(Math.hypot(leg.knee[0] - 0, leg.knee[1] - 100, leg.knee[2])).toBeCloseTo(Math.hypot(45, 5), 9);
    // out of reach: straight towards the target
    const far = solveTwoBone(leg, 0, -100, 0);
    expect(far).toBeGreaterThan(0);
    expect(Number.isFinite(leg.ankle[1])).toBe(true);
  });
});
