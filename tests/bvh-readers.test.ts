/**
 * Every BVH the library writes reads the same in every common reader (issue 9, section 2; the writing rule
 * in docs/ARCHITECTURE.md, "Writing BVH"). For every preset and every rig the tests know as the target, with
 * both methods (copy and the shipped network), the written file read by three.js' BVHLoader (which adds
 * position channels to the OFFSET) and by the library's own reader in each of its modes (auto, absolute =
 * Blender/bvhio/bvhTools, relative = three.js) gives the library's own FK of the output, on every file joint,
 * to 0.01 cm, with no fitted offset. tests/python/test_bvh_readers.py does the same with bvhio.
 */
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { Vector3, type QuaternionKeyframeTrack, type VectorKeyframeTrack } from 'three';
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';
import {
  bvhToMotion, canonicalToMotion, copyRetarget, createRetargeter, exportBvh, forwardKinematics, importParsedBvh,
  loadBundle, parseBvh, presetRig, rigFromBvh, TARGET_PRESETS, type CanonicalRig, type Motion, type Retargeter,
} from '../src/index.js';
import { portableJointName } from '../src/bvh/motion.js';
import { dataFile } from './helpers/data.js';
import { rigCorpus } from './helpers/rig-corpus.js';
import { firstFrames } from './helpers/rigs.js';

const FRAMES = 30;
const TOL_CM = 0.01;
const MODEL = join(import.meta.dirname, '..', 'public', 'models', 'default');

/** World positions `[F, J, 3]` (file units) of every joint of a BVH text as three.js' BVHLoader + Bones see it. */
function threePositions(text: string): { names: string[]; positions: Float64Array; frames: number } {
  const { skeleton, clip } = new BVHLoader().parse(text);
  const bones = skeleton.bones.filter((b) => b.name !== 'ENDSITE');
  const byName = new Map<string, { pos?: VectorKeyframeTrack; rot?: QuaternionKeyframeTrack }>();
  for (const t of clip.tracks) {
    const dot = t.name.lastIndexOf('.');
    const entry = byName.get(t.name.slice(0, dot)) ?? {};
    if (t.name.endsWith('.position')) entry.pos = t as VectorKeyframeTrack; else entry.rot = t as QuaternionKeyframeTrack;
    byName.set(t.name.slice(0, dot), entry);
  }
  const frames = clip.tracks[0].times.length;
  const out = new Float64Array(frames * bones.length * 3);
  const w = new Vector3();
  const root = bones[0];
  for (let f = 0; f < frames; f++) {
    for (const b of bones) {
      const tracks = byName.get(b.name)!;
      if (tracks.pos) b.position.fromArray(tracks.pos.values, f * 3);
      if (tracks.rot) b.quaternion.fromArray(tracks.rot.values, f * 4);
    }
    root.updateMatrixWorld(true);
    bones.forEach((b, i) => { b.getWorldPosition(w); out.set([w.x, w.y, w.z], (f * bones.length + i) * 3); });
  }
  return { names: bones.map((b) => b.name), positions: out, frames };
}

/** The library's FK of a result on the rig's own file joints `[F, J, 3]` cm. */
function libraryPositions(motion: Motion, rig: CanonicalRig): Float32Array {
  const m = canonicalToMotion(motion, rig);
  return forwardKinematics(m.skeleton.parents, m.skeleton.offsets, m.rotations, m.rootPositions, m.translations).positions;
}

function worst(a: ArrayLike<number>, b: ArrayLike<number>, scaleA = 1): number {
  expect(a.length).toBe(b.length);
  let w = 0;
  for (let i = 0; i < a.length; i++) w = Math.max(w, Math.abs(a[i] * scaleA - b[i]));
  return w;
}

describe('written BVH files read the same in three.js, Blender-style readers and the library', () => {
  const source = importParsedBvh(firstFrames(parseBvh(readFileSync(dataFile('test2.bvh'), 'utf8')), FRAMES), { fileName: 'test2.bvh' }).clip;
  const targets: { name: string; rig: CanonicalRig }[] = [
    ...TARGET_PRESETS.map((p) => ({ name: `preset ${p.name}`, rig: presetRig(p.name) })),
    ...rigCorpus(2).map((c) => ({ name: c.name, rig: rigFromBvh(c.bvh, { fileName: c.name }) })),
  ];
  let retargeter: Retargeter;
  beforeAll(async () => { retargeter = await createRetargeter(await loadBundle(MODEL), { executionProviders: ['wasm'], numThreads: 1 }); });
  afterAll(async () => { await retargeter.dispose(); });
  for (const { name, rig } of targets) {
    for (const method of ['copy', 'tdcn'] as const) {
      it(`${name}, ${method}`, async () => {
        const motion = method === 'copy' ? copyRetarget(source, rig.skeleton) : (await retargeter.retarget(source, rig.skeleton)).motion;
        const text = exportBvh(motion, rig);
        const want = libraryPositions(motion, rig);
        const scale = rig.source!.scale;
        const three = threePositions(text);
        expect(three.names).toEqual(rig.fileSkeleton.names.map(portableJointName));
        expect(worst(three.positions, want, scale), 'three.js BVHLoader (cm)').toBeLessThan(TOL_CM);
        for (const mode of ['auto', 'absolute', 'relative'] as const) {
          const back = bvhToMotion(parseBvh(text), { positionChannels: mode, units: rig.source!.units as never }).motion;
          const got = forwardKinematics(back.skeleton.parents, back.skeleton.offsets, back.rotations, back.rootPositions, back.translations).positions;
          expect(worst(got, want), `library reader, ${mode} (cm)`).toBeLessThan(TOL_CM);
        }
        // The library reads its own file back as this rig without being told the units.
        expect(bvhToMotion(parseBvh(text)).scale).toBe(scale);
      });
    }
  }
});
