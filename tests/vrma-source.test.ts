/**
 * VRM Animation files as motion sources (readVrmaMotion): a VRMA built in the test from a registry BVH clip
 * (three's BVHLoader -> GLTFExporter GLB, the VRMC_vrm_animation extension added to its JSON, with an
 * expression and a lookAt track), read back and compared by forward kinematics with the BVH (0.1 cm per joint
 * and frame); the humanoid map; only hips translate; bad files.
 */
import { describe, expect, it } from 'vitest';
import { Object3D, VectorKeyframeTrack, AnimationClip } from 'three';
import { GltfError, motionPositions, type GltfJson, type Motion } from '../src/index.js';
import { readVrmaMotion } from '../src/vrma/read.js';
import { readGltfMotion } from '../src/gltf/motion.js';
import { bvhPair, editGlb, exportGlb } from './helpers/gltf-clips.js';

/** LAFAN1 joint -> VRM 1.0 humanoid bone. */
const LAFAN_VRM: Record<string, string> = {
  Hips: 'hips', Spine: 'spine', Spine1: 'chest', Spine2: 'upperChest', Neck: 'neck', Head: 'head',
  LeftUpLeg: 'leftUpperLeg', LeftLeg: 'leftLowerLeg', LeftFoot: 'leftFoot', LeftToe: 'leftToes',
  RightUpLeg: 'rightUpperLeg', RightLeg: 'rightLowerLeg', RightFoot: 'rightFoot', RightToe: 'rightToes',
  LeftShoulder: 'leftShoulder', LeftArm: 'leftUpperArm', LeftForeArm: 'leftLowerArm', LeftHand: 'leftHand',
  RightShoulder: 'rightShoulder', RightArm: 'rightUpperArm', RightForeArm: 'rightLowerArm', RightHand: 'rightHand',
};

function worstVs(read: Motion, ref: Motion): number {
  const a = motionPositions(read), b = motionPositions(ref);
  const Ja = read.skeleton.names.length, Jb = ref.skeleton.names.length;
  let worst = 0;
  ref.skeleton.names.forEach((n, k) => {
    const j = read.skeleton.names.indexOf(n);
    expect(j, n).toBeGreaterThanOrEqual(0);
    for (let f = 0; f < ref.frameCount; f++) {
      worst = Math.max(worst, Math.hypot(...[0, 1, 2].map((c) => a[(f * Ja + j) * 3 + c] - b[(f * Jb + k) * 3 + c])));
    }
  });
  return worst;
}

/** A VRMA of `frames` frames of LAFAN1 test.bvh; `bones` edits the humanBones map; a LeftArm translation when `armShift`. */
async function makeVrma(options: { frames?: number; bones?: (b: Record<string, { node: number }>) => void; armShift?: boolean } = {}) {
  const pair = bvhPair('test.bvh', 1200, options.frames ?? 90, 'vrma');
  const happy = new Object3D(); happy.name = 'happy';
  const look = new Object3D(); look.name = 'lookAtTarget';
  const times = Array.from(pair.clip.tracks[0].times);
  const tracks = pair.clip.tracks.map((t) => {
    if (!options.armShift || t.name !== 'LeftArm.position') return t;
    return new VectorKeyframeTrack(t.name, times, Array.from(t.values, (v, i) => (i % 3 === 1 ? v + 0.1 : v)));
  });
  tracks.push(new VectorKeyframeTrack('happy.position', times, times.flatMap((t) => [Math.min(1, t), 0, 0])));
  tracks.push(new VectorKeyframeTrack('lookAtTarget.position', times, times.flatMap((t) => [0, 1.5, 1 + t])));
  const clip = new AnimationClip('vrma', -1, tracks);
  const glb = await exportGlb(pair.bones, [clip], false, [happy, look]);
  const vrma = editGlb(glb, (json: GltfJson) => {
    const nodeOf = (n: string) => json.nodes!.findIndex((x) => x.name === n);
    const humanBones: Record<string, { node: number }> = {};
    for (const [joint, bone] of Object.entries(LAFAN_VRM)) humanBones[bone] = { node: nodeOf(joint) };
    options.bones?.(humanBones);
    json.extensionsUsed = [...(json.extensionsUsed ?? []), 'VRMC_vrm_animation'];
    json.extensions = {
      ...(json.extensions ?? {}),
      VRMC_vrm_animation: {
        specVersion: '1.0', humanoid: { humanBones },
        expressions: { preset: { happy: { node: nodeOf('happy') } } }, lookAt: { node: nodeOf('lookAtTarget') },
      },
    };
  });
  return { pair, vrma };
}

describe('readVrmaMotion', () => {
  it('reads the humanoid bones as the BVH moves them (0.1 cm), with the humanoid map; expressions and lookAt ignored', async () => {
    const { pair, vrma } = await makeVrma();
    const read = await readVrmaMotion(vrma, { fileName: 'walk.vrma' });
    expect(read.format).toBe('vrma');
    expect(read.clips).toEqual(['vrma']);
    expect(read.unitsChoice.units).toBe('m');
    expect(read.motion.frameCount).toBe(90);
    expect(read.motion.fps).toBeCloseTo(pair.motion.fps, 3);
    expect(read.motion.skeleton.names).toEqual(pair.motion.skeleton.names);
    expect(read.warnings).toEqual(["animation 'vrma': expression and lookAt tracks are ignored"]);
    expect(worstVs(read.motion, pair.motion)).toBeLessThan(0.1);
    expect(read.humanoid).toMatchObject({
      Hips: 'Hips', Spine: 'Spine', Spine1: 'Spine1', Spine2: 'Spine2', Neck: 'Neck', Head: 'Head',
      LeftToeBase: 'LeftToe', RightToeBase: 'RightToe', LeftArm: 'LeftArm', LeftForeArm: 'LeftForeArm', RightHand: 'RightHand',
    });
    expect(Object.keys(read.humanoid!).length).toBe(22);
  });

  it('only hips translate: a translation track on another bone is ignored (the glTF reader keeps it)', async () => {
    const { pair, vrma } = await makeVrma({ armShift: true, frames: 30 });
    const read = await readVrmaMotion(vrma, { fileName: 'shift.vrma' });
    expect(read.motion.translations).toBeUndefined();
    expect(worstVs(read.motion, pair.motion)).toBeLessThan(0.1);
    const asGltf = await readGltfMotion(vrma, { fileName: 'shift.vrma' });
    expect(asGltf.motion.translations).toBeDefined();
    expect(worstVs(asGltf.motion, pair.motion)).toBeGreaterThan(5);
  });

  it('chest without upperChest is Spine2 (the in-between node stays in the tree)', async () => {
    const { vrma } = await makeVrma({ frames: 10, bones: (b) => { b.chest = b.upperChest; delete b.upperChest; } });
    const read = await readVrmaMotion(vrma, { fileName: 'chest.vrma' });
    expect(read.humanoid!.Spine2).toBe('Spine2');
    expect(read.humanoid!.Spine1).toBeUndefined();
    expect(read.motion.skeleton.names).toContain('Spine1');
  });

  it('bad files: no humanoid bones, no extension, no animation, truncated', async () => {
    const { vrma } = await makeVrma({ frames: 10 });
    const noBones = editGlb(vrma, (json) => { json.extensions!.VRMC_vrm_animation.humanoid.humanBones = {}; });
    await expect(readVrmaMotion(noBones, { fileName: 'a.vrma' })).rejects.toThrow(/^a\.vrma: is a VRM Animation without humanoid bones/);
    const noExt = editGlb(vrma, (json) => { delete json.extensions!.VRMC_vrm_animation; });
    await expect(readVrmaMotion(noExt, { fileName: 'b.vrma' })).rejects.toThrow(/^b\.vrma: is not a VRM Animation/);
    const noAnim = editGlb(vrma, (json) => { delete json.animations; });
    await expect(readVrmaMotion(noAnim, { fileName: 'c.vrma' })).rejects.toThrow(/^c\.vrma: has no animation/);
    const err = await readVrmaMotion(vrma.subarray(0, 100), { fileName: 'd.vrma' }).catch((e: unknown) => e);
    expect(err).toBeInstanceOf(GltfError);
    expect((err as Error).message).toMatch(/^d\.vrma: truncated GLB/);
  });
});
