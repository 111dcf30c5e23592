import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { importBvh, mapJoints, MappingError, normaliseJointName, CANONICAL_JOINTS } from '../src/index.js';
import { humanoid, rigBvh, RIG_FAMILIES } from './helpers/rigs.js';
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
