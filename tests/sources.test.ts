/**
 * The format-neutral source: content sniffing (a file is read by what it is, not by its name), the one
 * import path every format takes, and one clear line for a file that is no motion format.
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import {
  SourceError, importBvh, importMotion, motionPositions, sniffFormat, type MotionReader,
} from '../src/index.js';
import { dataFile } from './helpers/data.js';
import { humanoid, rigBvh } from './helpers/rigs.js';

const NAMES = { hips: 'Hips', spine: ['Spine', 'Spine1', 'Spine2'], neck: ['Neck'], head: 'Head', upLeg: '{S}UpLeg', leg: '{S}Leg',
  foot: '{S}Foot', toe: '{S}ToeBase', shoulder: '{S}Shoulder', arm: '{S}Arm', foreArm: '{S}ForeArm', hand: '{S}Hand' };
const BVH = rigBvh(humanoid(NAMES, { L: 'Left', R: 'Right' }), 4, (f, c) => (c === 1 ? 95 : c < 3 ? f : (f + c) % 7));
const bytes = (s: string) => new TextEncoder().encode(s);

function glb(json: object): Uint8Array {
  const text = new TextEncoder().encode(JSON.stringify(json));
  const pad = (4 - (text.length % 4)) % 4;
  const out = new Uint8Array(20 + text.length + pad);
  const v = new DataView(out.buffer);
  v.setUint32(0, 0x46546c67, true); v.setUint32(4, 2, true); v.setUint32(8, out.length, true);
  v.setUint32(12, text.length + pad, true); v.setUint32(16, 0x4e4f534a, true);
  out.set(text, 20);
  out.fill(0x20, 20 + text.length);
  return out;
}

describe('sniffFormat', () => {
  it('names every motion format by its content', () => {
    expect(sniffFormat(bytes(BVH)).format).toBe('bvh');
    const fbx = new Uint8Array(40);
    fbx.set(bytes('Kaydara FBX Binary  \0\x1a\0'));
    new DataView(fbx.buffer).setUint32(23, 7400, true);
    expect(sniffFormat(fbx)).toMatchObject({ format: 'fbx', what: 'binary FBX 7.4' });
    expect(sniffFormat(bytes('; FBX 7.4.0 project file\nFBXHeaderExtension:  {\n}'))).toMatchObject({ format: 'fbx', what: 'ASCII FBX' });
    expect(sniffFormat(glb({ asset: { version: '2.0' }, animations: [{}] }))).toMatchObject({ format: 'gltf', gltf: { glb: true, animations: 1 } });
    expect(sniffFormat(glb({ asset: { version: '2.0' }, extensionsUsed: ['VRMC_vrm_animation'] })).format).toBe('vrma');
    expect(sniffFormat(glb({ asset: { version: '2.0' }, extensionsUsed: ['VRMC_vrm'] }))).toMatchObject({ format: 'gltf', what: 'a VRM character (GLB)' });
    expect(sniffFormat(bytes('{"asset": {"version": "2.0"}, "animations": []}'))).toMatchObject({ format: 'gltf', gltf: { glb: false, animations: 0 } });
  });

  it('a UTF-16 BVH is BVH text, and binary FBX is not mistaken for UTF-16 text', () => {
    const u16 = new Uint8Array(BVH.length * 2);
    for (let i = 0; i < BVH.length; i++) u16[i * 2] = BVH.charCodeAt(i);
    expect(sniffFormat(u16).format).toBe('bvh');
    const fbx = new Uint8Array(64);
    fbx.set(bytes('Kaydara FBX Binary  \0'));
    expect(sniffFormat(fbx).format).toBe('fbx');
  });

  it('says what a file that is no motion format is', () => {
    expect(sniffFormat(new Uint8Array(0)).what).toMatch(/empty/);
    expect(sniffFormat(new Uint8Array([0x89, 0x50, 0x4e, 0x47, 13, 10, 26, 10])).what).toBe('a PNG image');
    expect(sniffFormat(new Uint8Array([0xff, 0xd8, 0xff, 0xe0])).what).toBe('a JPEG image');
    expect(sniffFormat(new Uint8Array([0x50, 0x4b, 3, 4, 0, 0])).what).toMatch(/ZIP/);
    expect(sniffFormat(bytes('{"name": "x"}')).what).toMatch(/JSON file that is not glTF/);
    expect(sniffFormat(new Uint8Array([0, 1, 2, 3, 200, 201, 5, 6, 7])).what).toMatch(/binary data .*first bytes 00 01 02 03/);
    expect(sniffFormat(bytes('<?xml version="1.0"?><COLLADA>')).what).toMatch(/COLLADA/);
  });
});

describe('importMotion', () => {
  it('reads a BVH exactly as importBvh does, as a neutral source', async () => {
    const text = readFileSync(dataFile('test3.bvh'), 'utf8');
    const a = importBvh(text, { fileName: 'test3.bvh' });
    const b = await importMotion(bytes(text), { fileName: 'test3.bvh' });
    expect(b.format).toBe('bvh');
    expect(b.clips).toEqual(['test3.bvh']);
    expect(b.units).toBe(a.units);
    expect(b.unitsChoice).toEqual(a.unitsChoice);
    expect(Array.from(b.clip.rotations)).toEqual(Array.from(a.clip.rotations));
    expect(Array.from(motionPositions(b.fileMotion))).toEqual(Array.from(motionPositions(a.fileMotion)));
    expect(b.rig.report).toEqual(a.rig.report);
    expect(b.bvh).toBeDefined();
  });

  it('gives one line naming the file and what it is for a file of no motion format', async () => {
    const png = new Uint8Array([0x89, 0x50, 0x4e, 0x47, 13, 10, 26, 10, 0, 0]);
    const err = await importMotion(png, { fileName: 'photo.bvh' }).catch((e) => e);
    expect(err).toBeInstanceOf(SourceError);
    expect(err.message).toBe('photo.bvh: is a PNG image, not a motion file (readable: BVH, FBX (binary or ASCII), glTF/GLB with animations, VRM Animation (.vrma), ASF/AMC pairs)');
    expect(err.message).not.toMatch(/\n/);
  });

  it('takes a reader given for a format, and maps and canonicalises its output like any other', async () => {
    const base = importBvh(BVH, { fileName: 'x.bvh' });
    const reader: MotionReader = (_b, o) => ({
      format: 'fbx', motion: base.fileMotion, unitsChoice: { units: 'cm', scale: 1, detected: false, reason: 'the file declares cm' },
      warnings: [`${o.fileName}: read by the test's reader`], clips: ['Take 001', 'Take 002'], clipIndex: 1,
    });
    const fbx = new Uint8Array(64);
    fbx.set(bytes('Kaydara FBX Binary  \0'));
    const src = await importMotion(fbx, { fileName: 'walk.fbx', readers: { fbx: reader } });
    expect(src).toMatchObject({ format: 'fbx', clips: ['Take 001', 'Take 002'], clipIndex: 1, units: 'cm', warnings: ["walk.fbx: read by the test's reader"] });
    expect(Array.from(src.clip.rotations)).toEqual(Array.from(base.clip.rotations));
    // A BVH template of the file skeleton lets the source rig be a BVH target too.
    expect(src.rig.source?.bvh.joints.map((j) => j.name)).toEqual(base.fileMotion.skeleton.names);
    // Units the user gives rescale from what the file declares.
    const inM = await importMotion(fbx, { fileName: 'walk.fbx', units: 'm', readers: { fbx: reader } });
    expect(inM.unitsChoice).toMatchObject({ units: 'm', scale: 100, detected: false });
    expect(inM.fileMotion.skeleton.offsets[7]).toBeCloseTo(src.fileMotion.skeleton.offsets[7] * 100, 3);
  });
});
