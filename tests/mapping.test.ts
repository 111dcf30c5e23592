import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { importBvh, mapJoints, MappingError, normaliseJointName, CANONICAL_JOINTS } from '../src/index.js';
import { humanoid, rigBvh, RIG_FAMILIES, type RigNode } from './helpers/rigs.js';
import { dataFile } from './helpers/data.js';


describe('joint-name normalisation', () => {
  it('strips prefixes, namespaces and separators', () => {
    expect(normaliseJointName('mixamorig:LeftUpLeg')).toBe('leftupleg');
    expect(normaliseJointName('Bip01 L Thigh')).toBe('lthigh');
    expect(normaliseJointName('DEF-upper_arm.L')).toBe('upperarml');
    expect(normaliseJointName('Character1_LeftArm')).toBe('leftarm');
  });
});

describe('automatic mapping of rig families', () => {
  for (const fam of RIG_FAMILIES) {
    it(fam.name, () => {
      const imp = importBvh(rigBvh(humanoid(fam.rig, fam.side)), { fileName: `${fam.name}.bvh` });
      for (const [canon, file] of Object.entries(fam.expect)) expect(imp.rig.report.mapping[canon], canon).toBe(file);
      const virtual = Object.entries(fam.expect).filter(([, v]) => v === null).map(([k]) => k);
      for (const v of virtual) expect(imp.rig.report.virtual).toContain(v);
    });
  }

  it('a manual override replaces the automatic choice and can force a virtual joint', () => {
    const text = rigBvh(humanoid({ hips: 'Hips', spine: ['Spine', 'Spine1', 'Spine2'], neck: ['Neck'], head: 'Head', upLeg: '{S}UpLeg', leg: '{S}Leg', foot: '{S}Foot', toe: '{S}ToeBase', shoulder: '{S}Shoulder', arm: '{S}Arm', foreArm: '{S}ForeArm', hand: '{S}Hand' }, { L: 'Left', R: 'Right' }));
    const imp = importBvh(text, { mappingOverride: { Spine1: null, LeftToeBase: null } });
    expect(imp.rig.report.mapping.Spine1).toBeNull();
    expect(imp.rig.report.virtual).toEqual(expect.arrayContaining(['Spine1', 'LeftToeBase']));
    expect(() => importBvh(text, { fileName: 'x.bvh', mappingOverride: { Spine1: 'NoSuchJoint' } })).toThrow(/x\.bvh: mapping override: file joint 'NoSuchJoint'/);
    expect(() => importBvh(text, { mappingOverride: { LeftHand: 'RightArm' } })).toThrow(MappingError);
  });

  it('a rig without legs is refused with a clear error', () => {
    const noLegs: Parameters<typeof rigBvh>[0] = ['Hips', [0, 90, 0], [['Spine', [0, 10, 0], [['Head', [0, 30, 0]]]]]];
    expect(() => importBvh(rigBvh(noLegs), { fileName: 'torso.bvh' })).toThrow(/torso\.bvh: no left knee found/);
  });
});

describe('mapping of the real training rigs', () => {
  const read = (f: string) => importBvh(readFileSync(dataFile(f), 'utf8'), { fileName: f }).rig.report;
  it('LAFAN1 maps all 22 joints one to one', () => {
    for (const f of ['test.bvh', 'test2.bvh']) {
      const r = read(f);
      expect(r.virtual).toEqual([]);
      expect(r.collapsed).toEqual([]);
      expect(r.ignored).toEqual([]);
      expect(r.mapping.LeftToeBase).toBe('LeftToe');
      expect(r.lossy).toEqual([]);
    }
  });
  it('CMU folds the hip and neck joints and ignores the fingers', () => {
    for (const f of ['01_01.bvh', '01_03.bvh']) {
      const r = read(f);
      expect(r.virtual).toEqual([]);
      expect(r.mapping).toMatchObject({ Spine: 'LowerBack', Spine1: 'Spine', Spine2: 'Spine1', Neck: 'Neck', Head: 'Head' });
      expect(r.collapsed).toEqual(['LHipJoint', 'RHipJoint', 'Neck1']);
      expect(r.ignored).toEqual(['LeftFingerBase', 'LFingers', 'LThumb', 'RightFingerBase', 'RFingers', 'RThumb']);
      expect(r.lossy.map((l) => l.joint)).toEqual(['Neck1']);
    }
  });
  it('the Rigify rig gets virtual Spine1, toes and hands', () => {
    const r = read('test3.bvh');
    expect(r.virtual).toEqual(['Spine1', 'LeftToeBase', 'RightToeBase', 'LeftHand', 'RightHand']);
    expect(r.mapping).toMatchObject({ Hips: 'pelvis', Spine: 'spine', Spine2: 'spine.001', Neck: 'neck', Head: 'face', LeftUpLeg: 'thigh.L', LeftArm: 'upper_arm.L', LeftShoulder: 'shoulder.L' });
    expect(r.ignored).toEqual(['pelvis.L', 'pelvis.R']);
    expect(r.lossy.map((l) => l.joint)).toEqual(['thigh.L', 'thigh.R']);
  });
});

describe('mapping of Acclaim ASF bone names (CMU ASF/AMC)', () => {
  /** The CMU ASF layout: a joint per bone at the bone's start (src/asf/read.ts), lower-case Acclaim names. */
  function acclaimRig(): RigNode {
    const leg = (s: 'l' | 'r', x: number): RigNode => [`${s}hipjoint`, [0, 0, 0], [[`${s}femur`, [x, -10, 5], [[`${s}tibia`, [0, -40, 0], [[`${s}foot`, [0, -40, 0], [[`${s}toes`, [0, -5, 12]]]]]]]]]];
    const arm = (s: 'l' | 'r', x: number): RigNode => [`${s}clavicle`, [0, 12, 0], [[`${s}humerus`, [15 * x, 5, 0], [[`${s}radius`, [28 * x, 0, 0], [[`${s}wrist`, [20 * x, 0, 0], [[`${s}hand`, [10 * x, 0, 0], [[`${s}fingers`, [4 * x, 0, 0]], [`${s}thumb`, [3 * x, 0, 3]]]]]]]]]]]];
    return ['root', [0, 95, 0], [leg('l', 8), leg('r', -8), ['lowerback', [0, 0, 0], [['upperback', [0, 12, 0], [['thorax', [0, 12, 0], [
      ['lowerneck', [0, 12, 0], [['upperneck', [0, 10, 0], [['head', [0, 10, 0]]]]]], arm('l', 1), arm('r', -1)]]]]]]]];
  }
  it('tibia is the knee, radius the elbow, and the wrist (not the palm joint `hand`) the hand', () => {
    const r = importBvh(rigBvh(acclaimRig()), { fileName: 'acclaim.bvh', units: 'cm' }).rig.report;
    expect(r.virtual).toEqual([]);
    expect(r.mapping).toMatchObject({
      Hips: 'root', Spine: 'lowerback', Spine1: 'upperback', Spine2: 'thorax', Neck: 'lowerneck', Head: 'head',
      LeftUpLeg: 'lfemur', LeftLeg: 'ltibia', LeftFoot: 'lfoot', LeftToeBase: 'ltoes', RightLeg: 'rtibia',
      LeftShoulder: 'lclavicle', LeftArm: 'lhumerus', LeftForeArm: 'lradius', LeftHand: 'lwrist', RightHand: 'rwrist',
    });
    expect(r.collapsed).toEqual(['lhipjoint', 'rhipjoint', 'upperneck']);
    expect(r.ignored).toEqual(['lhand', 'lfingers', 'lthumb', 'rhand', 'rfingers', 'rthumb']);
  });
  it('the wrist rule is for radius arms only: forearm -> wrist -> hand keeps the joint named hand', () => {
    const text = rigBvh(acclaimRig()).replace(/radius/g, 'forearm');
    const r = importBvh(text, { fileName: 'x.bvh', units: 'cm' }).rig.report;
    expect(r.mapping).toMatchObject({ LeftForeArm: 'lforearm', LeftHand: 'lhand', RightHand: 'rhand' });
  });
});

describe('mapping is linear in the number of joints', () => {
  /** A humanoid whose spine is a chain of `depth` joints (the arms and head hang from its top), as a Skeleton. */
  function deepSpine(depth: number) {
    const names: string[] = [], parents: number[] = [], offsets: number[] = [];
    const add = (name: string, parent: number, o: [number, number, number]) => { names.push(name); parents.push(parent); offsets.push(...o); return names.length - 1; };
    const hips = add('Hips', -1, [0, 0, 0]);
    for (const [s, x] of [['Left', 10], ['Right', -10]] as const) {
      add(`${s}Foot`, add(`${s}Leg`, add(`${s}UpLeg`, hips, [x, -5, 0]), [0, -40, 0]), [0, -40, 0]);
    }
    let top = hips;
    for (let i = 0; i < depth; i++) top = add(`Spine${i}`, top, [0, 50 / depth, 0]);
    for (const [s, x] of [['Left', 12], ['Right', -12]] as const) {
      add(`${s}Hand`, add(`${s}ForeArm`, add(`${s}Arm`, top, [x, 0, 0]), [2 * x, 0, 0]), [2 * x, 0, 0]);
    }
    add('Head', top, [0, 20, 0]);
    return { names, parents: Int32Array.from(parents), offsets: Float32Array.from(offsets), endSites: names.map(() => null) };
  }

  it('a 200,000-joint spine maps (the parser refuses such files; mapJoints itself must not be quadratic)', () => {
    // A hang bound, not a benchmark: the linear walk takes about 0.6 s on this shared 2-core machine, the old
    // quadratic one 11 s.
    const t0 = performance.now();
    const m = mapJoints(deepSpine(200_000), { fileName: 'deep.bvh' });
    expect(performance.now() - t0).toBeLessThan(4_000);
    expect(m.report.mapping.Spine).toBe('Spine0');
    expect(m.report.mapping.Spine2).toBe('Spine199999');
    expect(m.report.mapping.Head).toBe('Head');
    expect(m.report.collapsed.length).toBe(200_000 - 3);
  });
});
