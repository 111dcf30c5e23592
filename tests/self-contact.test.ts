/**
 * Self-contact metrics (src/metrics/segment-distance.ts, capsules.ts, self-contact.ts) on cases with known answers;
 * tests/python/test_self_contact.py checks training/metrics.py on the same cases, and the shared vectors pin the
 * numbers across the two languages.
 */
import { describe, expect, it } from 'vitest';
import {
  BONE_DIRECTIONS, CANONICAL_JOINTS, CANONICAL_PARENTS, CAPSULES, HAND_CONTACT, HAND_CONTACT_PAIRS, PENETRATION_PAIRS,
  copyRetarget, forwardKinematics, handContactMetrics, height, hipHeight, motionPositions, penetrationDepths, penetrationMetrics,
  segmentDistance, type Motion, type Skeleton,
} from '../src/index.js';

const J = CANONICAL_JOINTS.length;
const ix = (n: string) => CANONICAL_JOINTS.indexOf(n);
/** training/synthetic.py BONE_LENGTHS_CM: the synthetic adult both suites build their test skeleton from. */
const LENGTHS: Record<string, number> = {
  Spine: 10, Spine1: 11, Spine2: 12, Neck: 15, Head: 11, LeftUpLeg: 9, LeftLeg: 44, LeftFoot: 42, LeftToeBase: 15,
  RightUpLeg: 9, RightLeg: 44, RightFoot: 42, RightToeBase: 15, LeftShoulder: 13, LeftArm: 12, LeftForeArm: 28, LeftHand: 25,
  RightShoulder: 13, RightArm: 12, RightForeArm: 28, RightHand: 25,
};
function synthetic(scale: (name: string) => number = () => 1): Skeleton {
  const offsets = new Float32Array(J * 3);
  CANONICAL_JOINTS.forEach((n, j) => {
    const d = BONE_DIRECTIONS[j];
    if (d) for (let c = 0; c < 3; c++) offsets[j * 3 + c] = d[c] * LENGTHS[n] * scale(n);
  });
  return { names: [...CANONICAL_JOINTS], parents: Int32Array.from(CANONICAL_PARENTS), offsets };
}
function tpose(s: Skeleton): Float32Array {
  const rot = new Float32Array(J * 4);
  for (let j = 0; j < J; j++) rot[j * 4] = 1;
  return forwardKinematics(s.parents, s.offsets, rot, Float32Array.from([0, hipHeight(s), 0])).positions;
}
const cap = (name: string) => CAPSULES.find((c) => c.name === name)!;

describe('segment distance', () => {
  const cases: [number[], number[], number[], number[], number, string][] = [
    [[0, 0, 0], [10, 0, 0], [5, 3, 0], [15, 3, 0], 3, 'parallel, overlapping'],
    [[0, 0, 0], [1, 0, 0], [3, 4, 0], [5, 4, 0], Math.sqrt(20), 'parallel, disjoint'],
    [[0, 0, 0], [1, 0, 0], [5, 4, 0], [3, 4, 0], Math.sqrt(20), 'parallel, disjoint, reversed'],
    [[-1, 0, 0], [1, 0, 0], [0, -1, 2], [0, 1, 2], 2, 'skew, crossing'],
    [[0, 0, 0], [0, 0, 0], [3, 4, 0], [3, 4, 0], 5, 'two points'],
    [[0, 5, 0], [0, 5, 0], [-1, 0, 0], [1, 0, 0], 5, 'a point over a segment'],
    [[-1, 0, 0], [1, 0, 0], [4, 4, 0], [4, 4, 0], 5, 'a point beyond the end'],
    [[0, 0, 0], [10, 0, 0], [0, 1, 0], [10, 1 + 1e-9, 0], 1, 'nearly parallel'],
    [[0, 0, 0], [2, 0, 0], [1, 0, 0], [3, 0, 0], 0, 'collinear, overlapping'],
  ];
  it.each(cases)('%j %j / %j %j = %d (%s)', (p1, q1, p2, q2, d) => {
    expect(segmentDistance(p1, q1, p2, q2)).toBeCloseTo(d, 9);
    expect(segmentDistance(p2, q2, p1, q1)).toBeCloseTo(d, 9);
  });
  it('is the minimum over both segments (against sampling)', () => {
    let seed = 7;
    const rnd = () => ((seed = (seed * 16807) % 2147483647) / 2147483647 - 0.5) * 20;
    for (let n = 0; n < 20; n++) {
      const [p1, q1, p2, q2] = [0, 1, 2, 3].map(() => [rnd(), rnd(), rnd()]);
      let brute = Infinity;
      for (let a = 0; a <= 200; a++) for (let b = 0; b <= 200; b++) {
        const u = a / 200, v = b / 200;
        brute = Math.min(brute, Math.hypot(...[0, 1, 2].map((c) => p1[c] + u * (q1[c] - p1[c]) - p2[c] - v * (q2[c] - p2[c]))));
      }
      const d = segmentDistance(p1, q1, p2, q2);
      expect(d).toBeLessThanOrEqual(brute + 1e-9);
      expect(brute - d).toBeLessThan(0.2);
    }
  });
});

describe('limb-body penetration', () => {
  it('tests a limb against the body and the other side, never neighbours', () => {
    const names = PENETRATION_PAIRS.map(([i, k]) => `${CAPSULES[i].name}-${CAPSULES[k].name}`);
    for (const n of ['leftShin-rightShin', 'pelvis-leftForearm', 'leftHand-rightHand', 'head-rightUpperArm']) expect(names).toContain(n);
    for (const n of ['pelvis-leftThigh', 'chest-leftThigh', 'leftThigh-rightThigh', 'leftThigh-rightShin', 'chest-leftUpperArm', 'leftForearm-leftThigh']) {
      expect(names).not.toContain(n);
    }
    expect(HAND_CONTACT_PAIRS[0].map((i) => CAPSULES[i].name)).toEqual(['leftHand', 'rightHand']);
  });
  it('is zero in the T-pose', () => {
    const s = synthetic();
    expect(penetrationMetrics(tpose(s), height(s))).toEqual({ meanCm: 0, maxCm: 0, frameFrac: 0, worstPair: null });
  });
  it('two shins at a known distance: depth 2 r - D', () => {
    // the right leg moved across so its shin is parallel to the left one, D cm away (thigh pairs are neighbours)
    const s = synthetic(), H = height(s), base = tpose(s), Ds = [20, 6, 8];
    const pos = new Float32Array(Ds.length * J * 3);
    Ds.forEach((D, f) => {
      pos.set(base, f * J * 3);
      const dx = base[ix('LeftLeg') * 3] - base[ix('RightLeg') * 3] - D;
      for (const n of ['RightUpLeg', 'RightLeg', 'RightFoot', 'RightToeBase']) pos[(f * J + ix(n)) * 3] += dx;
    });
    const r = cap('leftShin').radius * H;
    const depth = Ds.map((D) => Math.max(0, 2 * r - D));
    expect(depth[0]).toBe(0);
    const got = penetrationDepths(pos, H).depth;
    depth.forEach((d, f) => expect(got[f]).toBeCloseTo(d, 4));
    const m = penetrationMetrics(pos, H);
    expect(m.meanCm).toBeCloseTo((depth[1] + depth[2]) / 3, 4);
    expect(m.maxCm).toBeCloseTo(depth[1], 4);
    expect(m.frameFrac).toBeCloseTo(2 / 3, 9);
    expect(m.worstPair).toBe('leftShin-rightShin');
  });
});

/**
 * A clap (as tests/python/test_self_contact.py clap_case): both arms straight and level, swung forward and in so
 * the tips of the hand capsules are g/2 from the midline (g = 42, 38, ..., 2, ..., 42 cm); the copy onto `target`.
 * The analytic hand-hand surface gap is 2 max(0, x_tip) - 2 r_hand (mirror-image segments in one level plane).
 */
function clap(armScale: number, uniform = 1, frames = 21) {
  const src = synthetic();
  const tgt = synthetic((n) => (/^(Left|Right)(Arm|ForeArm|Hand)$/.test(n) ? armScale : 1));
  tgt.offsets = tgt.offsets.map((v) => v * uniform);
  const H = height(src), Ht = height(tgt), hand = cap('leftHand');
  const rest = tpose(src), restT = tpose(tgt);
  const reachOf = (p: Float32Array, h: number) => Math.hypot(...[0, 1, 2].map((c) => p[ix('LeftHand') * 3 + c] - p[ix('LeftArm') * 3 + c])) + hand.extend * h;
  const sx = rest[ix('LeftArm') * 3], reach = reachOf(rest, H);
  const rot = new Float32Array(frames * J * 4), root = new Float32Array(frames * 3);
  const gapS: number[] = [], gapT: number[] = [];
  for (let f = 0; f < frames; f++) {
    for (let j = 0; j < J; j++) rot[(f * J + j) * 4] = 1;
    const g = Math.abs(f - Math.floor(frames / 2)) * 4 + 2;
    const cosPhi = (g / 2 - sx) / reach, phi = Math.acos(cosPhi);
    // about +y by theta: +x -> (cos theta, 0, -sin theta); the left arm turns by -phi, the right by +phi
    rot.set([Math.cos(-phi / 2), 0, Math.sin(-phi / 2), 0], (f * J + ix('LeftArm')) * 4);
    rot.set([Math.cos(phi / 2), 0, Math.sin(phi / 2), 0], (f * J + ix('RightArm')) * 4);
    root.set([0, hipHeight(src), 0], f * 3);
    gapS.push(g - 2 * hand.radius * H);
    gapT.push(2 * Math.max(0, restT[ix('LeftArm') * 3] + reachOf(restT, Ht) * cosPhi) - 2 * hand.radius * Ht);
  }
  const motion: Motion = { skeleton: src, fps: 30, frameCount: frames, rotations: rot, rootPositions: root };
  const out = motionPositions(copyRetarget(motion, tgt));
  return { src: motionPositions(motion), out, H, Ht, hs: hipHeight(src), ht: hipHeight(tgt), gapS, gapT };
}

describe('hand-contact preservation', () => {
  it('a clap copied onto a same-proportion target keeps the contact exactly', () => {
    const c = clap(1, 1.2);
    const m = handContactMetrics(c.out, c.Ht, c.ht, c.src, c.H, c.hs);
    const contact = c.gapS.filter((g) => g < HAND_CONTACT * c.H).length;
    expect(contact).toBeGreaterThan(0);
    expect(m.contactFrames).toBe(contact);
    expect(m.contactPairs).toBe(contact); // only the hands come close
    expect(m.error!).toBeLessThan(1e-6);
  });
  it('a clap copied onto a longer-armed target breaks it by the known amount', () => {
    const c = clap(1.3);
    const m = handContactMetrics(c.out, c.Ht, c.ht, c.src, c.H, c.hs);
    const idx = c.gapS.map((g, f) => (g < HAND_CONTACT * c.H ? f : -1)).filter((f) => f >= 0);
    const expected = idx.reduce((a, f) => a + Math.abs(c.gapT[f] / c.ht - c.gapS[f] / c.hs), 0) / idx.length;
    expect(m.contactFrames).toBe(idx.length);
    expect(expected).toBeGreaterThan(0.01);
    expect(m.error!).toBeCloseTo(expected, 5);
    expect(penetrationMetrics(c.out, c.Ht).maxCm).toBeGreaterThan(penetrationMetrics(c.src, c.H).maxCm);
  });
  it('is null when the source has no hand contact', () => {
    const s = synthetic(), p = tpose(s);
    expect(handContactMetrics(p, height(s), hipHeight(s), p, height(s), hipHeight(s))).toEqual({ error: null, contactFrames: 0, contactPairs: 0 });
  });
});
