/**
 * VRM Animation files as motion sources (readVrmaMotion): a VRMA built in the test from a registry BVH clip
 * (three's BVHLoader -> GLTFExporter GLB, the VRMC_vrm_animation extension added to its JSON, with an
 * expression and a lookAt track), read back and compared by forward kinematics with the BVH (0.1 cm per joint
 * and frame); the humanoid map; only hips translate; bad files.
 */
import { describe, expect, it } from 'vitest';
import { AnimationClip, Object3D, QuaternionKeyframeTrack, VectorKeyframeTrack } from 'three';
import { GltfError, motionPositions, readGltf, type GltfJson, type Motion } from '../src/index.js';
import { isVrma, readVrmaMotion } from '../src/vrma/read.js';
import { readGltfMotion } from '../src/gltf/motion.js';
import { bvhPair, editGlb, exportGlb } from './helpers/gltf-clips.js';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { VRMAnimationLoaderPlugin, type VRMAnimation } from '@pixiv/three-vrm-animation';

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
  // lookAt is a rotation track (the head's gaze), expressions a translation track whose x is the weight.
  tracks.push(new QuaternionKeyframeTrack('lookAtTarget.quaternion', times, times.flatMap((t) => [0, Math.sin(t / 4), 0, Math.cos(t / 4)])));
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
    expect(isVrma(readGltf(vrma).json)).toBe(true);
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

  it('rotations and hips path equal @pixiv/three-vrm-animation\'s humanoid tracks (world-aligned rest frames)', async () => {
    const { vrma } = await makeVrma({ frames: 60 });
    const read = await readVrmaMotion(vrma, { fileName: 'walk.vrma' });
    const loader = new GLTFLoader();
    loader.register((parser) => new VRMAnimationLoaderPlugin(parser));
    const warn = console.warn;
    console.warn = () => {}; // it warns about BVHLoader's non-hips position tracks, which it ignores as the reader does
    let va: VRMAnimation;
    try {
      const gltf = await loader.parseAsync(vrma.buffer.slice(vrma.byteOffset, vrma.byteOffset + vrma.byteLength) as ArrayBuffer, '');
      va = gltf.userData.vrmAnimations[0];
    } finally { console.warn = warn; }
    const J = read.motion.skeleton.names.length, F = read.motion.frameCount;
    let worstDot = 1;
    for (const [joint, bone] of Object.entries(LAFAN_VRM)) {
      const track = va.humanoidTracks.rotation.get(bone as never)!;
      expect(track.times.length, bone).toBe(F);
      const j = read.motion.skeleton.names.indexOf(joint);
      for (let f = 0; f < F; f++) {
        const q = read.motion.rotations.subarray((f * J + j) * 4, (f * J + j) * 4 + 4); // (w, x, y, z)
        const t = track.values.subarray(f * 4, f * 4 + 4); // (x, y, z, w)
        worstDot = Math.min(worstDot, Math.abs(q[0] * t[3] + q[1] * t[0] + q[2] * t[1] + q[3] * t[2]));
      }
    }
    expect(worstDot).toBeGreaterThan(1 - 1e-6);
    const hips = va.humanoidTracks.translation.get('hips' as never)!;
    let worst = 0;
    for (let i = 0; i < F * 3; i++) worst = Math.max(worst, Math.abs(hips.values[i] * 100 - read.motion.rootPositions[i]));
    expect(worst).toBeLessThan(0.01);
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

  it('bad files: no humanoid bones, no extension, no animation, no bone moved, zero length, NaN keys, truncated', async () => {
    const { vrma } = await makeVrma({ frames: 10 });
    const noBones = editGlb(vrma, (json) => { json.extensions!.VRMC_vrm_animation.humanoid.humanBones = {}; });
    await expect(readVrmaMotion(noBones, { fileName: 'a.vrma' })).rejects.toThrow(/^a\.vrma: is a VRM Animation without humanoid bones/);
    const noExt = editGlb(vrma, (json) => { delete json.extensions!.VRMC_vrm_animation; });
    await expect(readVrmaMotion(noExt, { fileName: 'b.vrma' })).rejects.toThrow(/^b\.vrma: is not a VRM Animation/);
    const noAnim = editGlb(vrma, (json) => { delete json.animations; });
    await expect(readVrmaMotion(noAnim, { fileName: 'c.vrma' })).rejects.toThrow(/^c\.vrma: has no animation/);
    const onlyFace = editGlb(vrma, (json) => {
      const happy = json.extensions!.VRMC_vrm_animation.expressions.preset.happy.node;
      json.animations![0].channels = json.animations![0].channels.filter((c: { target: { node: number } }) => c.target.node === happy);
    });
    await expect(readVrmaMotion(onlyFace, { fileName: 'e.vrma' })).rejects.toThrow(/^e\.vrma: animation 'vrma' moves none of the skeleton's nodes/);
    const zero = editGlb(vrma, (json) => {
      for (const s of json.animations![0].samplers) { json.accessors![s.input].count = 1; json.accessors![s.output].count = 1; }
    });
    await expect(readVrmaMotion(zero, { fileName: 'f.vrma' })).rejects.toThrow(/^f\.vrma: animation 'vrma' has zero length/);
    const nan = editGlb(vrma, (json, bin) => {
      const acc = json.accessors![json.animations![0].samplers[0].output];
      new DataView(bin.buffer).setFloat32((json.bufferViews![acc.bufferView].byteOffset ?? 0) + (acc.byteOffset ?? 0), NaN, true);
    });
    await expect(readVrmaMotion(nan, { fileName: 'g.vrma' })).rejects.toThrow(/^g\.vrma: animation 'vrma' channel 0: .*value 0 is NaN/);
    const err = await readVrmaMotion(vrma.subarray(0, 100), { fileName: 'd.vrma' }).catch((e: unknown) => e);
    expect(err).toBeInstanceOf(GltfError);
    expect((err as Error).message).toMatch(/^d\.vrma: truncated GLB/);
  });
});
