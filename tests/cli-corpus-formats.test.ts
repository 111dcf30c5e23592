/**
 * The malformed-input corpus for the FBX and glTF sources, through the command line (`inspect` and `retarget
 * ... --method copy`): truncated, no animation, no skeleton, a zero-length clip, NaN keys, and a VRMA without
 * humanoid bones. Each gives exactly one line on stderr naming the file, exit code 1, no stack trace, and
 * nothing written.
 */
import { beforeAll, describe, expect, it } from 'vitest';
import { existsSync, mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { importBvh } from '../src/index.js';
import { cliMain } from './helpers/cli.js';
import { makeHumanoidFbx } from './helpers/fbx.js';
import { makeAnimatedFbx } from './helpers/fbx-anim.js';
import { bvhPair, editGlb, exportGlb } from './helpers/gltf-clips.js';
import { installFileReader, makeHumanoidGlb } from './helpers/characters.js';
import { readData } from './helpers/data.js';
import { bvhFrames } from './helpers/gltf-clips.js';

interface Kind {
  name: string; file: string; bytes: () => Promise<Uint8Array> | Uint8Array; says: RegExp;
  /** A file that is a valid target but no source (a character): `inspect` reports it, only `retarget` refuses it. */
  targetOnly?: boolean;
}

const enc = (s: string) => new TextEncoder().encode(s);
const motion = () => importBvh(bvhFrames(readData('test.bvh'), 0, 12), { fileName: 'test.bvh' }).fileMotion;
const smallGlb = async () => { const p = bvhPair('test.bvh', 0, 20); return exportGlb(p.bones, [p.clip]); };
/** The test humanoid FBX with its mesh kept and its bones and skin dropped. */
const noSkeletonFbx = () => {
  const h = makeHumanoidFbx();
  return enc(`${h.slice(0, h.indexOf('\tModel: 1000'))}}\nConnections:  {\n\tC: "OO",200,0\n\tC: "OO",100,200\n}\n`);
};

const KINDS: Kind[] = [
  { name: 'FBX truncated', file: 'cut.fbx', bytes: () => { const t = makeAnimatedFbx(motion()); return enc(t.slice(0, Math.floor(t.length * 0.6))); }, says: /cut\.fbx: is truncated/ },
  { name: 'FBX without animation', file: 'still.fbx', bytes: () => enc(makeHumanoidFbx()), says: /still\.fbx: has no animation stack; as a target it is a skeleton/ },
  { name: 'FBX without skeleton', file: 'mesh.fbx', bytes: noSkeletonFbx, says: /mesh\.fbx: has no skeleton/ },
  { name: 'FBX zero-length clip', file: 'zero.fbx', bytes: () => enc(makeAnimatedFbx(motion(), { frames: 1 })), says: /zero\.fbx: animation "Take 001" has zero length/ },
  { name: 'FBX NaN key', file: 'nan.fbx', bytes: () => enc(makeAnimatedFbx(motion(), { nanKey: true })), says: /nan\.fbx: has a non-numeric key \(NaN or infinite\)/ },
  { name: 'GLB truncated', file: 'cut.glb', bytes: async () => { const g = await smallGlb(); return g.subarray(0, Math.floor(g.length / 2)); }, says: /cut\.glb: truncated GLB/ },
  { name: 'GLB without animation', file: 'char.glb', bytes: () => makeHumanoidGlb(), says: /char\.glb: has no animation; as a target it is a character/, targetOnly: true },
  {
    name: 'GLB animation on no node', file: 'nodes.glb', says: /nodes\.glb: has no skeleton: animation 'clip' targets no node/,
    bytes: async () => editGlb(await smallGlb(), (json) => { for (const c of json.animations![0].channels) delete c.target.node; }),
  },
  {
    name: 'GLB zero-length clip', file: 'zero.glb', says: /zero\.glb: animation 'clip' has zero length/,
    bytes: async () => editGlb(await smallGlb(), (json) => {
      for (const s of json.animations![0].samplers) { json.accessors![s.input].count = 1; json.accessors![s.output].count = 1; }
    }),
  },
  {
    name: 'GLB NaN key', file: 'nan.glb', says: /nan\.glb: animation 'clip' channel 1: .*NaN/,
    bytes: async () => editGlb(await smallGlb(), (json, bin) => {
      const acc = json.accessors![json.animations![0].samplers[1].output];
      const view = json.bufferViews![acc.bufferView!];
      new DataView(bin.buffer).setFloat32((view.byteOffset ?? 0) + (acc.byteOffset ?? 0) + 4, NaN, true);
    }),
  },
  {
    name: 'VRMA without humanoid bones', file: 'empty.vrma', says: /empty\.vrma: .*humanoid/,
    bytes: async () => editGlb(await smallGlb(), (json) => {
      json.extensionsUsed = ['VRMC_vrm_animation'];
      json.extensions = { VRMC_vrm_animation: { specVersion: '1.0', humanoid: { humanBones: {} } } };
    }),
  },
];

let dir: string;
beforeAll(() => { installFileReader(); dir = mkdtempSync(join(tmpdir(), 'tdcn-corpus-formats-')); });

describe('a corpus of malformed FBX and glTF sources through the CLI', () => {
  for (const kind of KINDS) {
    it(kind.name, async () => {
      const path = join(dir, kind.file);
      writeFileSync(path, await kind.bytes());
      const commands = [['inspect', path], ['retarget', path, '--target', 'child', '-o', join(dir, `${kind.file}.bvh`), '--method', 'copy']];
      for (const args of kind.targetOnly ? commands.slice(1) : commands) {
        const r = await cliMain(...args);
        expect(r.code, `${args[0]}: ${r.stderr}`).toBe(1);
        const lines = r.stderr.trim().split('\n');
        expect(lines, r.stderr).toHaveLength(1);
        expect(lines[0]).toMatch(kind.says);
        expect(lines[0]).toContain(path);
        expect(lines[0]).not.toMatch(/\bat .*\.ts:\d+|error: /);
      }
      expect(existsSync(join(dir, `${kind.file}.bvh`))).toBe(false);
    });
  }
});
