/**
 * addAnimationToGltf (and gltfNodeTracks under it) give byte-identical GLBs to the code they replaced (kept
 * verbatim in tests/helpers/reference-gltf-animation.ts): generated humanoids (plain, rotated bone frames, a
 * centimetre armature, VRM) and the avatars of ../shared/characters/valid where present, with a real clip.
 */
import { describe, expect, it } from 'vitest';
import { rigFromGltf } from '../src/gltf/rig.js';
import { addAnimationToGltf, gltfNodeTracks } from '../src/gltf/animation.js';
import { importParsedBvh } from '../src/io.js';
import { parseBvh } from '../src/bvh/parse.js';
import { copyRetarget } from '../src/retarget/copy.js';
import type { Motion } from '../src/types.js';
import { addAnimationToGltf as refAddAnimationToGltf, gltfNodeTracks as refGltfNodeTracks } from './helpers/reference-gltf-animation.js';
import { avatarFiles, makeHumanoidGlb, readAvatar, type HumanoidOptions } from './helpers/characters.js';
import { readData } from './helpers/data.js';

function sameBytes(a: Uint8Array, b: Uint8Array): number {
  if (a.length !== b.length) return -2;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return i;
  return -1;
}
const view = (a: Float32Array) => new Uint8Array(a.buffer, a.byteOffset, a.byteLength);

describe('addAnimationToGltf writes the bytes of the code it replaced', () => {
  const src = importParsedBvh(parseBvh(readData('01_01.bvh')), { fileName: '01_01.bvh' }).clip;
  const clip: Motion = { ...src, frameCount: 700, rotations: src.rotations.slice(0, 700 * 22 * 4), rootPositions: src.rootPositions.slice(0, 2100) };
  const humanoids: HumanoidOptions[] = [{}, { rotatedFrames: true }, { centimetreArmature: true, aPose: true }, { naming: 'vrm', vrm: 1 }];
  const cases: { name: string; bytes: () => Promise<Uint8Array> }[] = [
    ...humanoids.map((o) => ({ name: `humanoid ${JSON.stringify(o)}`, bytes: () => makeHumanoidGlb(o) })),
    ...avatarFiles().slice(0, 2).map((f) => ({ name: f, bytes: async () => readAvatar(f) })),
  ];
  for (const c of cases) {
    it(c.name, async () => {
      const bytes = await c.bytes();
      const rig = await rigFromGltf(bytes, { fileName: c.name });
      const m = copyRetarget(clip, rig.skeleton);
      const a = gltfNodeTracks(m, rig), b = refGltfNodeTracks(m, rig);
      expect(sameBytes(view(a.times), view(b.times))).toBe(-1);
      expect(a.tracks.map((t) => [t.node, t.path])).toEqual(b.tracks.map((t) => [t.node, t.path]));
      a.tracks.forEach((t, i) => expect(sameBytes(view(t.values), view(b.tracks[i].values)), `track ${i}`).toBe(-1));
      expect(sameBytes(addAnimationToGltf(bytes, m, rig, { name: 'x' }), refAddAnimationToGltf(bytes, m, rig, { name: 'x' }))).toBe(-1);
    });
  }
});
