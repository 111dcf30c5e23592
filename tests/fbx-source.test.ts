/**
 * The FBX reader (src/fbx): Blender 3.4 FBX exports of registry BVH clips against the BVH they were made
 * from, animated ASCII FBX files written by tests/helpers/fbx-anim.ts against their motion, and bad input.
 */
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { FbxError, readFbxMotion } from '../src/fbx/index.js';
import { importBvh } from '../src/io.js';
import { motionPositions } from '../src/math/fk.js';
import { qfromAxisAngle, qmul, type Quat } from '../src/math/quat.js';
import { canonicalise } from '../src/skeleton/canonicalise.js';
import { normaliseJointName } from '../src/skeleton/mapping.js';
import type { MotionRead } from '../src/source/reader.js';
import type { Motion } from '../src/types.js';
import { blenderExport } from './helpers/blender.js';
import { dataFile } from './helpers/data.js';
import { makeHumanoidFbx } from './helpers/fbx.js';
import { makeAnimatedFbx } from './helpers/fbx-anim.js';
import { fbx74To75 } from './helpers/fbx-binary.js';
import { mutate } from './helpers/mutations.js';
import { rng } from './helpers/random.js';

const enc = (s: string) => new TextEncoder().encode(s);
const read = (bytes: Uint8Array, fileName = 'clip.fbx', clip?: string | number) => readFbxMotion(bytes, { fileName, clip }) as MotionRead;

/** Largest distance (cm) between joint positions of `a` and `k * b`, joints matched by `nameOf(a's name)`. */
function worstPositionError(a: Motion, b: Motion, k = 1, nameOf = (n: string) => n): { worst: number; matched: number } {
  const pa = motionPositions(a), pb = motionPositions(b);
  const Ja = a.skeleton.names.length, Jb = b.skeleton.names.length;
  let worst = 0, matched = 0;
  a.skeleton.names.forEach((n, ja) => {
    const jb = b.skeleton.names.indexOf(nameOf(n));
    if (jb < 0) return;
    matched++;
    for (let f = 0; f < a.frameCount; f++) {
      for (let c = 0; c < 3; c++) worst = Math.max(worst, Math.abs(pa[(f * Ja + ja) * 3 + c] - k * pb[(f * Jb + jb) * 3 + c]));
    }
  });
  return { worst, matched };
}

describe('Blender FBX exports of registry clips', () => {
  // Blender's BVH import makes one BVH unit `global_scale` metres; its FBX export writes UnitScaleFactor 1
  // (cm) and puts the metre -> cm factor 100 on the armature node, so FBX cm = BVH unit * global_scale * 100.
  const cases = [
    { bvh: 'test.bvh', frames: 300, scale: 0.01, mixamoNames: false, withMesh: false }, // LAFAN1, cm: FBX cm = BVH cm
    { bvh: 'test.bvh', frames: 240, scale: 0.01, mixamoNames: true, withMesh: true }, // skin, clusters, bind pose
    { bvh: '01_01.bvh', frames: 360, scale: 1, mixamoNames: true, withMesh: false }, // CMU units, 120 fps
    { bvh: 'test.bvh', frames: 100, scale: 0.01, mixamoNames: false, withMesh: false, zUp: true }, // UpAxis 2, armature the only root
    { bvh: 'test.bvh', frames: 120, scale: 0.01, mixamoNames: true, withMesh: 2 }, // every bone linked by two skins
  ] as { bvh: string; frames: number; scale: number; mixamoNames: boolean; withMesh: boolean | number; zUp?: boolean }[];
  for (const c of cases) {
    it(`${c.bvh}, ${c.frames} frames${c.mixamoNames ? ', Mixamo names' : ''}${c.withMesh ? `, ${c.withMesh === 2 ? 'two skinned meshes' : 'skinned mesh'}` : ''}${c.zUp ? ', Z up' : ''}: world positions within 0.1 cm of the BVH's`, () => {
      const bvhPath = dataFile(c.bvh);
      const fbxPath = blenderExport(bvhPath, { format: 'fbx', frames: c.frames, scale: c.scale, mixamoNames: c.mixamoNames, withMesh: c.withMesh, zUp: c.zUp });
      const r = read(new Uint8Array(readFileSync(fbxPath)), fbxPath);
      const src = importBvh(readFileSync(bvhPath, 'utf8'), { fileName: c.bvh });
      expect(r.format).toBe('fbx');
      expect(r.unitsChoice).toMatchObject({ units: 'cm', scale: 1, detected: false });
      expect(r.unitsChoice.reason).toMatch(/UnitScaleFactor 1\b/);
      expect(r.motion.frameCount).toBe(c.frames);
      expect(r.motion.fps).toBeCloseTo(src.fileMotion.fps, 4); // Blender: CustomFrameRate = 1 / BVH frame time
      expect(Math.abs(r.motion.fps / src.fileMotion.fps - 1)).toBeLessThan(1e-6);
      expect(r.motion.translations).toBeUndefined();
      const prefix = c.mixamoNames ? 'mixamorig:' : '';
      expect([...r.motion.skeleton.names].sort()).toEqual(src.fileMotion.skeleton.names.map((n) => prefix + n).sort());
      if (c.mixamoNames) expect(normaliseJointName(r.motion.skeleton.names[0])).toBe(normaliseJointName(src.fileMotion.skeleton.names[0]));
      const k = (c.scale * 100) / src.scale; // BVH cm -> FBX cm
      const { worst, matched } = worstPositionError(r.motion, src.fileMotion, k, (n) => n.slice(prefix.length));
      expect(matched).toBe(src.fileMotion.skeleton.names.length);
      expect(worst).toBeLessThan(0.1);
      expect(r.clips.length).toBe(1);
      expect(r.warnings).toEqual([]);
      // what importMotion does next: the FBX rig maps like the BVH's and its canonical clip moves the same
      const fromFbx = canonicalise(r.motion, { name: fbxPath }), fromBvh = src;
      expect(Object.values(fromFbx.rig.report.mapping).map((n) => n && n.slice(prefix.length))).toEqual(Object.values(fromBvh.rig.report.mapping));
      expect(worstPositionError(fromFbx.clip, fromBvh.clip, k).worst).toBeLessThan(0.1);
    }, 120_000);
  }
});

describe('binary FBX 7.5 (64-bit record heads)', () => {
  it('reads the same motion as the 7.4 file it was re-encoded from; a truncated 7.5 file is one line', () => {
    const b74 = new Uint8Array(readFileSync(blenderExport(dataFile('test.bvh'), { format: 'fbx', frames: 240, scale: 0.01, mixamoNames: true, withMesh: true })));
    const b75 = fbx74To75(b74);
    expect(new DataView(b75.buffer).getUint32(23, true)).toBe(7500);
    const r74 = read(b74), r75 = read(b75);
    expect(r75.motion.skeleton).toEqual(r74.motion.skeleton);
    expect(r75.motion.rotations).toEqual(r74.motion.rotations);
    expect(r75.motion.rootPositions).toEqual(r74.motion.rootPositions);
    expect(r75.unitsChoice).toEqual(r74.unitsChoice);
    expect(() => read(b75.subarray(0, b75.length - 5000), 'cut75.fbx')).toThrow(/^cut75\.fbx: is truncated/);
  });
});

/** A 7-joint test motion: sinusoidal rotations on every joint, a moving root, `frames` at `fps`. */
function testMotion(frames: number, fps: number, animatedTranslation = false): Motion {
  const names = ['Hips', 'Spine', 'Neck', 'Head', 'LeftUpLeg', 'LeftLeg', 'RightUpLeg'];
  const parents = Int32Array.from([-1, 0, 1, 2, 0, 4, 0]);
  const offsets = Float32Array.from([0, 95, 0, 0, 12, 0, 0, 30, 2, 0, 10, 3, 9, -6, 0, 0, -44, 1, -9, -6, 0]);
  const J = names.length;
  const rotations = new Float32Array(frames * J * 4), rootPositions = new Float32Array(frames * 3);
  const translations = animatedTranslation ? new Float32Array(frames * J * 3) : undefined;
  for (let f = 0; f < frames; f++) {
    const t = f / fps;
    for (let j = 0; j < J; j++) {
      const a: Quat = qfromAxisAngle([1, 0, 0], 0.6 * Math.sin(1.3 * t + j));
      const b: Quat = qfromAxisAngle([0, 1, 0], 0.4 * Math.sin(0.7 * t + 2 * j));
      const c: Quat = qfromAxisAngle([0, 0, 1], 0.5 * Math.cos(1.1 * t + j));
      rotations.set(qmul(qmul(a, b), c), (f * J + j) * 4);
      if (translations) {
        for (let k = 0; k < 3; k++) translations[(f * J + j) * 3 + k] = offsets[j * 3 + k];
        if (j === 2) translations[(f * J + j) * 3 + 1] += 3 * Math.sin(2 * t); // the neck stretches
      }
    }
    rootPositions.set([20 * Math.sin(t), 95 + 2 * Math.cos(3 * t), 40 * t], f * 3);
  }
  return { skeleton: { names, parents, offsets }, fps, frameCount: frames, rotations, rootPositions, translations };
}

/** Largest |q_a - (+-q_b)| over every frame and joint. */
function worstRotationError(a: Motion, b: Motion): number {
  let worst = 0;
  for (let i = 0; i < a.rotations.length; i += 4) {
    let plus = 0, minus = 0;
    for (let k = 0; k < 4; k++) { plus = Math.max(plus, Math.abs(a.rotations[i + k] - b.rotations[i + k])); minus = Math.max(minus, Math.abs(a.rotations[i + k] + b.rotations[i + k])); }
    worst = Math.max(worst, Math.min(plus, minus));
  }
  return worst;
}

describe('animated ASCII FBX (written from a motion)', () => {
  const rig = {
    preRotation: { Spine: [20, -35, 10] as [number, number, number], LeftUpLeg: [0, 0, 90] as [number, number, number] },
    postRotation: { LeftLeg: [15, 25, -40] as [number, number, number] },
    rotationOrder: { Head: 4, LeftLeg: 2, Spine: 5 },
  };

  it('pre- and post-rotations, rotation orders, inches, an animated translation: FK equals the motion', () => {
    const src = testMotion(45, 30, true);
    const r = read(enc(makeAnimatedFbx(src, { ...rig, unitScaleFactor: 2.54 })), 'inches.fbx');
    expect(r.unitsChoice).toMatchObject({ units: 'inch', scale: 2.54, detected: false });
    expect(r.unitsChoice.reason).toContain('UnitScaleFactor 2.54');
    expect(r.motion.fps).toBe(30);
    expect(r.motion.frameCount).toBe(45);
    expect(r.motion.skeleton.names).toEqual(src.skeleton.names);
    expect(Array.from(r.motion.skeleton.parents)).toEqual(Array.from(src.skeleton.parents));
    for (let i = 3; i < src.skeleton.offsets.length; i++) expect(r.motion.skeleton.offsets[i]).toBeCloseTo(src.skeleton.offsets[i], 3);
    expect(worstPositionError(r.motion, src).worst).toBeLessThan(1e-3);
    expect(worstRotationError(r.motion, src)).toBeLessThan(1e-4);
    expect(r.motion.translations).toBeDefined();
    expect(r.warnings).toEqual([]);
    // the user's units override the file's: read as cm, every length is 2.54 times smaller
    const asCm = readFbxMotion(enc(makeAnimatedFbx(src, { ...rig, unitScaleFactor: 2.54 })), { fileName: 'inches.fbx', units: 'cm' }) as MotionRead;
    expect(asCm.unitsChoice).toMatchObject({ units: 'cm', scale: 1, detected: false, reason: 'given (cm, 1 cm per file unit)' });
    expect(worstPositionError(asCm.motion, src, 1 / 2.54).worst).toBeLessThan(1e-3);
  });

  it('a Z-up file (UpAxis 2, FrontAxis -Y) reads as the same Y-up motion', () => {
    const src = testMotion(30, 30);
    const r = read(enc(makeAnimatedFbx(src, { ...rig, upAxis: 'Z' })), 'zup.fbx');
    expect(worstPositionError(r.motion, src).worst).toBeLessThan(1e-3);
    expect(worstRotationError(r.motion, src)).toBeLessThan(1e-4);
    expect(r.warnings).toEqual([]);
  });

  it('rest pose: from the BindPose node where the file has one, else the node pose (Lcl values)', () => {
    const src = testMotion(20, 30);
    const nodePose = { LeftUpLeg: [0, 0, -40] as [number, number, number], Spine: [25, 0, 0] as [number, number, number] };
    const bound = read(enc(makeAnimatedFbx(src, { ...rig, nodePose, bindPose: true })));
    expect(Array.from(bound.motion.skeleton.offsets.subarray(3))).toEqual(Array.from(src.skeleton.offsets.subarray(3)).map((v) => expect.closeTo(v, 3)));
    expect(worstRotationError(bound.motion, src)).toBeLessThan(1e-4);
    expect(worstPositionError(bound.motion, src).worst).toBeLessThan(1e-3);
    const unbound = read(enc(makeAnimatedFbx(src, { ...rig, nodePose })));
    const leftLeg = 5; // child of LeftUpLeg: its rest offset turns with the node pose
    expect(Math.abs(unbound.motion.skeleton.offsets[leftLeg * 3] - src.skeleton.offsets[leftLeg * 3])).toBeGreaterThan(10);
    expect(worstPositionError(unbound.motion, src).worst).toBeLessThan(1e-3);
    expect(unbound.motion.translations).toBeUndefined();
  });

  it('sets no translations when only rotations and the root move; TimeMode 24 fps and CustomFrameRate', () => {
    for (const fps of [24, 50]) {
      const src = testMotion(30, fps);
      const r = read(enc(makeAnimatedFbx(src, rig)));
      expect(r.motion.fps).toBe(fps);
      expect(r.motion.frameCount).toBe(30);
      expect(r.motion.translations).toBeUndefined();
      expect(r.unitsChoice).toMatchObject({ units: 'cm', scale: 1 });
      expect(worstPositionError(r.motion, src).worst).toBeLessThan(1e-3);
      expect(worstRotationError(r.motion, src)).toBeLessThan(1e-4);
    }
  });

  it('warns about pivots, which three\'s FBXLoader ignores while animating', () => {
    const text = makeAnimatedFbx(testMotion(10, 30)).replace('"Model::LeftLeg", "LimbNode" {\n\t\tVersion: 232\n\t\tProperties70:  {',
      '"Model::LeftLeg", "LimbNode" {\n\t\tVersion: 232\n\t\tProperties70:  {\n\t\t\tP: "RotationPivot", "Vector3D", "Vector", "",1,2,3');
    expect(text).toContain('RotationPivot');
    expect(read(enc(text)).warnings).toEqual([
      "joints LeftLeg have rotation/scaling pivots or offsets, or a non-default InheritType, which three's FBXLoader ignores while animating; positions below them may be off"]);
  });

  it('a skeleton of Null models (no LimbNode) is read, with a warning', () => {
    const src = testMotion(15, 30);
    const r = read(enc(makeAnimatedFbx(src, rig).replace(/"LimbNode"/g, '"Null"')));
    expect(r.motion.skeleton.names).toEqual(src.skeleton.names);
    expect(r.warnings).toEqual(['the file has no LimbNode bones; its Null models were read as the skeleton']);
    expect(worstPositionError(r.motion, src).worst).toBeLessThan(1e-3);
  });

  it('a file without TimeMode: the frame rate of its keys, with a warning', () => {
    const src = testMotion(25, 50);
    const text = makeAnimatedFbx(src).replace(/\n\t\tP: "TimeMode"[^\n]*/, '').replace(/\n\t\tP: "CustomFrameRate"[^\n]*/, '');
    const r = read(enc(text));
    expect(r.motion.fps).toBe(50);
    expect(r.motion.frameCount).toBe(25);
    expect(r.warnings).toEqual(['the file declares no frame rate (GlobalSettings TimeMode); sampled at 50 fps, the spacing of its keys']);
    expect(worstPositionError(r.motion, src).worst).toBeLessThan(1e-3);
  });

  it('keeps Mixamo names as in the file; the mapping normalises every prefix', () => {
    for (const prefix of ['mixamorig:', 'mixamorig1:', 'mixamorig']) {
      const r = read(enc(makeAnimatedFbx(testMotion(10, 30), { prefix })));
      expect(r.motion.skeleton.names[0]).toBe(`${prefix}Hips`);
      expect(r.motion.skeleton.names.map(normaliseJointName)).toEqual(testMotion(2, 30).skeleton.names.map(normaliseJointName));
    }
  });

  it('lists every animation stack and reads the one chosen by name or index', () => {
    const bytes = enc(makeAnimatedFbx(testMotion(12, 30), { stacks: ['Walk', 'Run'] }));
    expect(read(bytes).clips).toEqual(['Walk', 'Run']);
    expect(read(bytes).clipIndex).toBe(0);
    expect(read(bytes, 'two.fbx', 'Run').clipIndex).toBe(1);
    expect(read(bytes, 'two.fbx', 1).clipIndex).toBe(1);
    expect(() => read(bytes, 'two.fbx', 'Jump')).toThrow('two.fbx: has no animation "Jump"; its animation stacks are 0: "Walk", 1: "Run"');
    expect(() => read(bytes, 'two.fbx', 2)).toThrow(/has no animation number 2/);
  });
});

describe('bad input: one FbxError line each', () => {
  const blenderFile = () => new Uint8Array(readFileSync(blenderExport(dataFile('test.bvh'), { format: 'fbx', frames: 300, scale: 0.01 })));
  const expectLine = (bytes: Uint8Array, pattern: RegExp, fileName = 'bad.fbx') => {
    let err: unknown;
    try { read(bytes, fileName); } catch (e) { err = e; }
    expect(err).toBeInstanceOf(FbxError);
    const msg = (err as Error).message;
    expect(msg).toMatch(pattern);
    expect(msg.startsWith(`${fileName}: `)).toBe(true);
    expect(msg).not.toContain('\n');
  };

  it('truncated binary and ASCII files', () => {
    const b = blenderFile();
    expectLine(b.subarray(0, Math.floor(b.length / 2)), /is truncated/);
    expectLine(b.subarray(0, 40), /is truncated/);
    const text = makeAnimatedFbx(testMotion(10, 30));
    expectLine(enc(text.slice(0, Math.floor(text.length * 0.6))), /is truncated/);
  });

  it('no animation: the file is a skeleton', () => {
    expectLine(enc(makeHumanoidFbx()), /has no animation stack; as a target it is a skeleton$/);
  });

  it('no skeleton', () => {
    const humanoid = makeHumanoidFbx(); // keep its mesh, drop the bones and the skin
    const text = `${humanoid.slice(0, humanoid.indexOf('\tModel: 1000'))}}\nConnections:  {\n\tC: "OO",200,0\n\tC: "OO",100,200\n}\n`;
    expectLine(enc(text), /has no skeleton/);
  });

  it('a zero-length clip', () => {
    expectLine(enc(makeAnimatedFbx(testMotion(10, 30), { frames: 1 })), /animation "Take 001" has zero length/);
  });

  it('NaN keys', () => {
    expectLine(enc(makeAnimatedFbx(testMotion(10, 30), { nanKey: true })), /has a non-numeric key \(NaN or infinite\) in animation curve \d+ \(KeyValueFloat key 5\)$/);
  });

  it('a key of 1e20 degrees (three would subdivide that step until memory runs out)', () => {
    const text = makeAnimatedFbx(testMotion(10, 30), { nanKey: true }).replace(',nan,', ',1e20,');
    expectLine(enc(text), /has animation curve \d+ with key values jumping by up to 1\.00e\+20 between neighbours \(key 5\); not a motion$/);
  });

  it('not FBX: a BVH, random bytes, an empty file, FBX 6', () => {
    expectLine(enc(readFileSync(dataFile('test.bvh'), 'utf8').slice(0, 5000)), /is not an FBX file/);
    expectLine(Uint8Array.from({ length: 1000 }, (_, i) => (i * 7919) % 251), /is not an FBX file/);
    expectLine(new Uint8Array(0), /is not an FBX file/);
    expectLine(enc(makeHumanoidFbx().replace('FBXVersion: 7400', 'FBXVersion: 6100')), /is FBX version 6100; only FBX 7.x/);
  });

  it('a damaged binary record', () => {
    const b = blenderFile().slice();
    new DataView(b.buffer).setUint32(27, 12, true); // first record's end offset points inside its own head
    expectLine(b, /is damaged/);
  });

  it('seeded fuzz: mutated binary and ASCII files read or fail with one FbxError line, never crash or hang', () => {
    const outcome = (bytes: Uint8Array) => {
      try { read(bytes, 'fuzz.fbx'); return 'read'; } catch (e) {
        expect(e).toBeInstanceOf(FbxError);
        expect((e as Error).message).toMatch(/^fuzz\.fbx: [^\n]+$/);
        return 'error';
      }
    };
    const warn = console.warn;
    console.warn = () => {}; // FBXLoader's own warnings about damaged data
    try {
      const r = rng(5);
      const bin = new Uint8Array(readFileSync(blenderExport(dataFile('test.bvh'), { format: 'fbx', frames: 60, scale: 0.01, withMesh: true })));
      const seen = new Set<string>();
      for (let i = 0; i < 50; i++) {
        const b = bin.slice();
        for (let k = 0, n = 1 + Math.floor(r() * 4); k < n; k++) b[Math.floor(r() * b.length)] = Math.floor(r() * 256);
        seen.add(outcome(b));
      }
      const text = makeAnimatedFbx(testMotion(20, 30), { preRotation: { Spine: [10, 20, 30] } });
      for (let i = 0; i < 100; i++) seen.add(outcome(enc(mutate(text, r).text)));
      expect([...seen].sort()).toEqual(['error', 'read']);
    } finally {
      console.warn = warn;
    }
  }, 120_000);
});
