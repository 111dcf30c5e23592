/**
 * Cross-language test vectors written by tests/fixtures/make_shared_vectors.py (Python): the TypeScript
 * library must compute the same FK, features, heights, copy retarget, metrics and resampling.
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import {
  CANONICAL_JOINTS, CANONICAL_PARENTS, buildInputFeatures, contactMetrics, copyRetarget, floorHeight, footContacts, footSkate, forwardKinematics,
  height, hipHeight, kneeAngles, kneePop, mseHLong, targetFloor, mseHShort, resampleMotion, rmsError, smoothnessRatio, type Motion, type Skeleton,
  CAPSULES, HAND_CONTACT_PAIRS, PENETRATION_PAIRS, capsuleSegments, handContactMetrics, penetrationDepths, penetrationMetrics, segmentDistance,
} from '../src/index.js';
import { clipLimits } from '../src/model/bundle.js';
import { normaliseFeatures } from '../src/model/features.js';

const V = JSON.parse(readFileSync(join(import.meta.dirname, 'fixtures', 'shared_vectors.json'), 'utf8'));
const flat = (a: unknown) => Float32Array.from((a as number[]).flat(3) as number[]);
const J = 22;
const skeleton = (s: { offsets: number[][] }): Skeleton => ({ names: [...CANONICAL_JOINTS], parents: Int32Array.from(CANONICAL_PARENTS), offsets: flat(s.offsets) });
const A = skeleton(V.skeletonA), B = skeleton(V.skeletonB);
const motion: Motion = { skeleton: A, fps: V.motion.fps, frameCount: V.motion.rotations.length, rotations: flat(V.motion.rotations), rootPositions: flat(V.motion.root) };

function close(a: ArrayLike<number>, b: ArrayLike<number>, tol: number) {
  expect(a.length).toBe(b.length);
  let worst = 0;
  for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
  expect(worst).toBeLessThan(tol);
}

describe('shared test vectors (Python <-> TypeScript)', () => {
  it('joints and parents', () => {
    expect(V.joints).toEqual(CANONICAL_JOINTS);
    expect(V.parents).toEqual(Array.from(CANONICAL_PARENTS));
  });
  it('height and hip height', () => {
    expect(height(A)).toBeCloseTo(V.heightA, 3);
    expect(hipHeight(A)).toBeCloseTo(V.hipHeightA, 3);
    expect(height(B)).toBeCloseTo(V.heightB, 3);
    expect(hipHeight(B)).toBeCloseTo(V.hipHeightB, 3);
  });
  it('forward kinematics', () => {
    close(forwardKinematics(A.parents, A.offsets, motion.rotations, motion.rootPositions).positions, flat(V.motion.positions), 1e-3);
  });
  it('the 223 network input features', () => {
    close(buildInputFeatures(motion, B.offsets).features, flat(V.features), 1e-4);
  });
  it('input normalisation: the floored std, then the clamp of p and s', () => {
    const N = V.normalisation;
    const inputBlocks = [{ name: 'p', size: 66 }, { name: 'q', size: 88 }, { name: 'r', size: 3 }, { name: 's', size: 66 }];
    const limits = clipLimits({ inputBlocks, normalisation: { mean: N.mean, std: N.std, clip: N.clip } });
    const x = normaliseFeatures(buildInputFeatures(motion, B.offsets).features, N.mean, N.std, limits);
    close(x, flat(N.normalised), 1e-3);
    expect(Math.max(...Array.from(x, Math.abs))).toBe(N.clip.limit);
  });
  it('the copy retarget', () => {
    const c = copyRetarget(motion, B);
    close(c.rotations, flat(V.copy.rotations), 1e-6);
    close(c.rootPositions, flat(V.copy.root), 1e-3);
    close(forwardKinematics(B.parents, B.offsets, c.rotations, c.rootPositions).positions, flat(V.copy.positions), 1e-3);
  });
  it('MSE_h long and short', () => {
    const p = flat(V.mseH.positions), r = flat(V.mseH.reference);
    expect(mseHLong(p, r, J, V.mseH.H)).toBeCloseTo(V.mseH.long, 5);
    expect(mseHShort(p, r, J, V.mseH.H, V.mseH.window)).toBeCloseTo(V.mseH.short, 5);
  });
  it('uniform-scale and cycle errors', () => {
    const u = V.uniformScale;
    expect(rmsError(flat(u.perturbedPositions), flat(u.exactPositions), u.H)).toBeCloseTo(u.errorPerturbed, 6);
    expect(rmsError(flat(V.cycle.positions), flat(V.motion.positions), V.cycle.H)).toBeCloseTo(V.cycle.error, 6);
  });
  it('smoothness', () => {
    expect(smoothnessRatio(flat(V.mseH.positions), V.heightB, flat(V.motion.positions), V.heightA, V.motion.fps)).toBeCloseTo(V.smoothness.value, 4);
  });
  it('foot contacts and foot skate', () => {
    const f = V.footSkate;
    const contacts = footContacts(flat(f.source), f.H, f.fps);
    expect(Array.from(contacts)).toEqual((f.contacts as number[][]).flat().map(Number));
    const s = footSkate(flat(f.target), contacts, f.fps);
    expect(s.cmPerS).toBeCloseTo(f.cmPerSecond, 4);
    expect(s.contactFrames).toBe(f.contactFrames);
  });
  it('floor, foot penetration, below-floor fraction and contact height error', () => {
    const c = V.contact, src = flat(V.footSkate.source);
    const contacts = footContacts(src, V.footSkate.H, V.footSkate.fps);
    expect(floorHeight(src)).toBeCloseTo(c.floor, 5);
    expect(targetFloor(src, c.hipRatio)).toBeCloseTo(c.targetFloor, 5);
    const m = contactMetrics(flat(c.target), src, contacts, c.hipRatio);
    expect(m.footPenetrationCm).toBeCloseTo(c.footPenetrationCm, 5);
    expect(m.footPenetrationMaxCm).toBeCloseTo(c.footPenetrationMaxCm, 5);
    expect(m.footBelowFloorFrac).toBeCloseTo(c.footBelowFloorFrac, 9);
    expect(m.contactHeightErrCm).toBeCloseTo(c.contactHeightErrCm, 5);
    expect(m.contactFrames).toBe(c.contactFrames);
  });
  it('knee angles and knee pop', () => {
    const k = V.kneePop;
    close(kneeAngles(flat(V.motion.positions)), (k.anglesMotion as number[][]).flat(), 1e-3);
    close(kneeAngles(flat(V.mseH.positions)), (k.anglesPerturbed as number[][]).flat(), 1e-3);
    expect(kneePop(flat(V.motion.positions))).toBeCloseTo(k.motion, 2);
    expect(kneePop(flat(V.mseH.positions))).toBeCloseTo(k.perturbed, 2);
  });
  it('self-contact: capsules, pairs, segment distances', () => {
    const S = V.selfContact;
    expect(CAPSULES.map((c) => c.name)).toEqual(S.capsules);
    expect(PENETRATION_PAIRS.map((p) => [...p])).toEqual(S.penetrationPairs);
    expect(HAND_CONTACT_PAIRS.map((p) => [...p])).toEqual(S.handContactPairs);
    (S.segments as number[][][]).forEach(([p1, q1, p2, q2], n) => expect(segmentDistance(p1, q1, p2, q2)).toBeCloseTo(S.d[n], 9));
  });
  it('self-contact: limb-body penetration of the motion', () => {
    const m = V.selfContact.motion, pos = flat(V.motion.positions);
    close(capsuleSegments(pos, m.H), (m.capsuleSegments as number[][][][]).flat(3), 1e-3);
    close(penetrationDepths(pos, m.H).depth, m.depths, 1e-3);
    const p = penetrationMetrics(pos, m.H);
    expect(p.meanCm).toBeCloseTo(m.meanCm, 3);
    expect(p.maxCm).toBeCloseTo(m.maxCm, 3);
    expect(p.frameFrac).toBeCloseTo(m.frameFrac, 9);
    expect(p.worstPair).toBe(m.worstPair);
  });
  it('self-contact: hand-contact preservation (a clap onto longer arms; a perturbed copy)', () => {
    const c = V.selfContact.clap;
    const m = handContactMetrics(flat(c.target), c.targetH, c.targetHipHeight, flat(c.source), c.H, c.hipHeight);
    expect(m.error!).toBeCloseTo(c.error, 6);
    expect([m.contactFrames, m.contactPairs]).toEqual([c.contactFrames, c.contactPairs]);
    const p = penetrationMetrics(flat(c.target), c.targetH);
    expect(p.meanCm).toBeCloseTo(c.targetPenetration.meanCm, 4);
    expect(p.maxCm).toBeCloseTo(c.targetPenetration.maxCm, 4);
    expect(p.frameFrac).toBeCloseTo(c.targetPenetration.frameFrac, 9);
    expect(p.worstPair).toBe(c.targetPenetration.worstPair);
    const q = V.selfContact.perturbed;
    const h = handContactMetrics(flat(V.mseH.positions), V.heightB, V.hipHeightB, flat(V.motion.positions), V.heightA, V.hipHeightA);
    expect([h.contactFrames, h.contactPairs]).toEqual([q.contactFrames, q.contactPairs]);
    if (q.error === null) expect(h.error).toBeNull();
    else expect(h.error!).toBeCloseTo(q.error, 5);
  });
  it('resampling', () => {
    const r = V.resample;
    const m: Motion = { skeleton: A, fps: r.fpsSource, frameCount: r.rotations.length, rotations: flat(r.rotations), rootPositions: flat(r.root) };
    const out = resampleMotion(m, r.fps);
    close(out.rootPositions, flat(r.expectedRoot), 1e-4);
    const exp = flat(r.expectedRotations);
    for (let i = 0; i < exp.length; i += 4) {
      const d = Math.abs(exp[i] * out.rotations[i] + exp[i + 1] * out.rotations[i + 1] + exp[i + 2] * out.rotations[i + 2] + exp[i + 3] * out.rotations[i + 3]);
      expect(d).toBeGreaterThan(1 - 1e-6);
    }
  });
});
