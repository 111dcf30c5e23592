/**
 * writeVrma: a retargeted motion as a VRM Animation (VRMC_vrm_animation 1.0), checked with an independent
 * reader and player: three.js's GLTFLoader with pixiv's VRMAnimationLoaderPlugin, createVRMAnimationClip on a
 * VRM 1.0 model built here with the target's T-pose proportions (three-vrm's VRMLoaderPlugin), AnimationMixer.
 * At every frame the model's humanoid joints sit where the library's FK of the motion puts them (0.1 cm; the
 * measured worst is printed): for the child and long-legs presets (the VRM with identity and with rotated bone
 * frames), every preset, a BVH rig with virtual joints, and the VRM 1.0 character the motion was retargeted
 * onto (rigFromGltf; its toes excepted, see there). The file validates structurally (required bones, T-pose
 * rest, only the hips translated, no scale, LINEAR), and bad input is refused by name.
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import {
  CANONICAL_JOINTS, copyRetarget, GltfError, hipHeight, importBvh, motionPositions, NonFiniteError, presetRig,
  readGltf, rigFromGltf, TARGET_PRESETS, type CanonicalRig, type Motion,
} from '../src/index.js';
import { writeVrma, VRM_REQUIRED_BONES } from '../src/vrma/write.js';
import { dataFile } from './helpers/data.js';
import type { VRM } from '@pixiv/three-vrm';
import { makeHumanoidGlb } from './helpers/characters.js';
import { loadVrm, loadVrma, makeVrm1Glb, playVrma, VRM_BONE_ORDER } from './helpers/vrm.js';

const FRAMES = 100;
const TOLERANCE_CM = 0.1;

function crop(clip: Motion, frames: number): Motion {
  const F = Math.min(frames, clip.frameCount), J = clip.skeleton.names.length;
  return { ...clip, frameCount: F, rotations: clip.rotations.slice(0, F * J * 4), rootPositions: clip.rootPositions.slice(0, F * 3) };
}

/** The first FRAMES frames of LAFAN1 test.bvh as a canonical clip. */
function sourceClip(): Motion {
  return crop(importBvh(readFileSync(dataFile('test.bvh'), 'utf8'), { fileName: 'test.bvh' }).clip, FRAMES);
}

/** Write the VRMA of `motion`, play it on a VRM 1.0 of `rig.skeleton`, return the worst distance to FK (cm). */
async function playedVsFk(motion: Motion, rig: CanonicalRig, rotatedFrames = false) {
  const vrma = writeVrma(motion, rig, { name: 'walk' });
  const { animations, warnings: vrmaWarnings } = await loadVrma(vrma);
  expect(vrmaWarnings).toEqual([]);
  expect(animations.length).toBe(1);
  const { vrm, warnings: vrmWarnings } = await loadVrm(await makeVrm1Glb(rig.skeleton, hipHeight(rig.skeleton), { rotatedFrames }));
  expect(vrmWarnings).toEqual([]);
  // The rotated model really has rotated bone frames (three-vrm's normalized rig must hide them).
  if (rotatedFrames) expect(Math.abs(vrm.humanoid.rawRestPose.hips!.rotation![3])).toBeLessThan(0.99);
  return playOn(vrm, motion, vrma);
}

/**
 * Play `vrma` on `vrm` at every frame of `motion`; the worst distance (cm) of the humanoid joints to FK, over all
 * joints (`worst`) and per joint (`perJoint`, canonical order).
 */
async function playOn(vrm: VRM, motion: Motion, vrma: Uint8Array) {
  const { animations } = await loadVrma(vrma);
  const frames = Array.from({ length: motion.frameCount }, (_, f) => f);
  const { positions, warnings, duration } = playVrma(vrm, animations[0], frames.map((f) => f / motion.fps));
  expect(warnings).toEqual([]);
  expect(duration).toBeCloseTo((motion.frameCount - 1) / motion.fps, 5);
  const fk = motionPositions(motion);
  const perJoint = new Float64Array(22);
  for (let i = 0; i < frames.length * 22 * 3; i++) {
    const j = Math.floor(i / 3) % 22;
    perJoint[j] = Math.max(perJoint[j], Math.abs(positions[i] - fk[i]));
  }
  return { worst: Math.max(...perJoint), perJoint, vrma };
}

describe('writeVrma played by three-vrm-animation on a VRM 1.0 of the target', () => {
  const source = sourceClip();

  it('child preset: every joint at every frame equals the library\'s FK (0.1 cm), identity and rotated bone frames', async () => {
    const rig = presetRig('child');
    const motion = copyRetarget(source, rig.skeleton);
    for (const rotated of [false, true]) {
      const { worst } = await playedVsFk(motion, rig, rotated);
      console.log(`vrma child (${rotated ? 'rotated' : 'identity'} VRM bone frames): worst ${worst.toExponential(2)} cm over ${motion.frameCount} frames x 22 joints`);
      expect(worst).toBeLessThan(TOLERANCE_CM);
    }
  });

  it('long-legs preset (other proportions than the child): same on a VRM of its own skeleton', async () => {
    const rig = presetRig('long-legs');
    const motion = copyRetarget(source, rig.skeleton);
    const { worst } = await playedVsFk(motion, rig);
    console.log(`vrma long-legs: worst ${worst.toExponential(2)} cm`);
    expect(worst).toBeLessThan(TOLERANCE_CM);
  });

  it('every target preset: the VRMA plays on a VRM of the preset\'s skeleton as FK (0.1 cm)', async () => {
    const worst: string[] = [];
    for (const { name } of TARGET_PRESETS) {
      const rig = presetRig(name);
      const r = await playedVsFk(copyRetarget(source, rig.skeleton), rig);
      worst.push(`${name} ${r.worst.toExponential(1)}`);
      expect(r.worst, name).toBeLessThan(TOLERANCE_CM);
    }
    console.log(`vrma presets, worst cm: ${worst.join(', ')}`);
  });

  it('a BVH rig with virtual joints (FreeMoCap Rigify, 19 joints): all 22 bones go out and play as FK', async () => {
    const rig = importBvh(readFileSync(dataFile('test3.bvh'), 'utf8'), { fileName: 'test3.bvh' }).rig;
    expect(rig.report.virtual.length).toBeGreaterThan(0);
    const motion = copyRetarget(source, rig.skeleton);
    const { worst, vrma } = await playedVsFk(motion, rig);
    console.log(`vrma test3 rig (virtual: ${rig.report.virtual.join(', ')}): worst ${worst.toExponential(2)} cm`);
    expect(worst).toBeLessThan(TOLERANCE_CM);
    expect(Object.keys(readGltf(vrma).json.extensions!.VRMC_vrm_animation.humanoid.humanBones).length).toBe(22);
  });

  it('played on a VRM of other proportions, the hips path is scaled by the ratio of rest hip heights (the file\'s rest is the real T-pose)', async () => {
    const rig = presetRig('child'), other = presetRig('long-legs');
    const motion = copyRetarget(source, rig.skeleton);
    const { animations } = await loadVrma(writeVrma(motion, rig));
    const { vrm } = await loadVrm(await makeVrm1Glb(other.skeleton, hipHeight(other.skeleton)));
    const frames = [0, 40, FRAMES - 1];
    const { positions } = playVrma(vrm, animations[0], frames.map((f) => f / motion.fps));
    const ratio = hipHeight(other.skeleton) / hipHeight(rig.skeleton);
    frames.forEach((f, i) => {
      for (let k = 0; k < 3; k++) expect(positions[i * 22 * 3 + k]).toBeCloseTo(motion.rootPositions[f * 3 + k] * ratio, 2);
    });
  });
});

describe('writeVrma on a VRM 1.0 character rig (rigFromGltf), played back on that same character', () => {
  it('character -> rig -> copyRetarget -> VRMA -> three-vrm on the character: FK to 0.1 cm but the toes', async () => {
    const bytes = await makeHumanoidGlb({ naming: 'vrm', vrm: 1 }); // a T-pose VRM 1.0, as the spec asks
    const rig = await rigFromGltf(bytes, { fileName: 'made.vrm' });
    expect(rig.character!.humanoid).toBe('vrm1');
    const motion = copyRetarget(sourceClip(), rig.skeleton);
    const { vrm, warnings } = await loadVrm(bytes);
    expect(warnings).toEqual([]);
    const vrma = writeVrma(motion, rig);
    // The rest hips stand at the character's own hips height (95 cm), so three-vrm does not rescale the path.
    expect(readGltf(vrma).json.nodes![0].translation![1]).toBeCloseTo(0.95, 6);
    const { perJoint } = await playOn(vrm, motion, vrma);
    const toes = [CANONICAL_JOINTS.indexOf('LeftToeBase'), CANONICAL_JOINTS.indexOf('RightToeBase')];
    const body = Math.max(...perJoint.filter((_, j) => !toes.includes(j)));
    const toe = Math.max(...toes.map((j) => perJoint[j]));
    console.log(`vrma on the VRM character itself: worst ${body.toExponential(2)} cm (21 joints), toes ${toe.toFixed(2)} cm`);
    expect(body).toBeLessThan(TOLERANCE_CM);
    // The character's toes point 23.2 degrees below the horizontal, the canonical T-pose's 26.6: VRMA rotations
    // are relative to the T-pose, so a model whose rest toes differ from the file's puts them elsewhere (15 cm
    // toe, 3.4 degrees: at most 0.9 cm).
    expect(toe).toBeLessThan(1.5);
  });
});

describe('writeVrma file structure (VRMC_vrm_animation 1.0)', () => {
  const rig = presetRig('child');
  const motion = copyRetarget(sourceClip(), rig.skeleton);
  const doc = readGltf(writeVrma(motion, rig, { name: 'walk' }));
  const json = doc.json;

  it('declares the extension with every canonical joint as a VRM bone, the required ones included', () => {
    expect(json.asset.version).toBe('2.0');
    expect(json.extensionsUsed).toEqual(['VRMC_vrm_animation']);
    expect(json.extensionsRequired).toBeUndefined();
    const ext = json.extensions!.VRMC_vrm_animation;
    expect(ext.specVersion).toBe('1.0');
    const bones = ext.humanoid.humanBones as Record<string, { node: number }>;
    for (const b of VRM_REQUIRED_BONES) expect(bones[b], b).toBeDefined();
    expect(Object.keys(bones).sort()).toEqual([...VRM_BONE_ORDER].sort());
    VRM_BONE_ORDER.forEach((b, j) => expect(json.nodes![bones[b].node].name).toBe(b));
    expect(json.meshes).toBeUndefined();
    expect(json.skins).toBeUndefined();
  });

  it('nodes: the canonical hierarchy in its T-pose rest, identity rotations, metres, hips on the ground', () => {
    const nodes = json.nodes!;
    expect(nodes.length).toBe(22);
    expect(json.scenes![json.scene ?? 0].nodes).toEqual([0]);
    nodes.forEach((n, j) => {
      expect(n.rotation === undefined || n.rotation.join() === '0,0,0,1', n.name).toBe(true);
      expect(n.scale).toBeUndefined();
      expect(n.matrix).toBeUndefined();
      for (const c of n.children ?? []) expect(rig.skeleton.parents[c]).toBe(j);
      if (j > 0) for (let k = 0; k < 3; k++) expect(n.translation![k]).toBeCloseTo(rig.skeleton.offsets[j * 3 + k] / 100, 6);
    });
    expect(nodes[0].translation![0]).toBe(0);
    expect(nodes[0].translation![1]).toBeCloseTo(hipHeight(rig.skeleton) / 100, 6);
    expect(nodes[0].translation![2]).toBe(0);
    // The rest pose stands on the ground: the lowest foot joint at y = 0.
    let y = Infinity;
    const world = new Float64Array(22 * 3);
    for (let j = 0; j < 22; j++) {
      const p = rig.skeleton.parents[j];
      for (let k = 0; k < 3; k++) world[j * 3 + k] = (p >= 0 ? world[p * 3 + k] : 0) + nodes[j].translation![k];
      if (/Foot|Toe/.test(CANONICAL_JOINTS[j])) y = Math.min(y, world[j * 3 + 1]);
    }
    expect(Math.abs(y)).toBeLessThan(1e-6);
  });

  it('one animation: a rotation track on every bone, a translation on the hips only, no scale, LINEAR keys at f / fps', async () => {
    expect(json.animations!.length).toBe(1);
    const anim = json.animations![0];
    expect(anim.name).toBe('walk');
    const rot = anim.channels.filter((c: { target: { path: string } }) => c.target.path === 'rotation').map((c: { target: { node: number } }) => c.target.node);
    const tr = anim.channels.filter((c: { target: { path: string } }) => c.target.path === 'translation').map((c: { target: { node: number } }) => c.target.node);
    expect([...rot].sort((a, b) => a - b)).toEqual(Array.from({ length: 22 }, (_, j) => j));
    expect(tr).toEqual([0]);
    expect(anim.channels.length).toBe(23);
    const inputs = new Set<number>();
    for (const s of anim.samplers) {
      expect(s.interpolation).toBe('LINEAR');
      inputs.add(s.input);
      expect(json.accessors![s.output].count).toBe(motion.frameCount);
    }
    expect(inputs.size).toBe(1);
    const input = json.accessors![[...inputs][0]];
    expect(input.min).toEqual([0]);
    expect(input.max[0]).toBeCloseTo((motion.frameCount - 1) / motion.fps, 6);
  });
});

describe('writeVrma refuses what a VRMA cannot hold', () => {
  const rig = presetRig('child');
  const motion = copyRetarget(sourceClip(), rig.skeleton);

  it('a non-finite rotation or root position: NonFiniteError naming the VRM bone and the 1-based frame', () => {
    const rotations = motion.rotations.slice();
    rotations[(5 * 22 + CANONICAL_JOINTS.indexOf('LeftForeArm')) * 4 + 2] = NaN;
    let err: unknown;
    try { writeVrma({ ...motion, rotations }, rig); } catch (e) { err = e; }
    expect(err).toBeInstanceOf(NonFiniteError);
    expect((err as NonFiniteError).joint).toBe('leftLowerArm');
    expect((err as NonFiniteError).frame).toBe(6);
    const rootPositions = motion.rootPositions.slice();
    rootPositions[9 * 3 + 1] = Infinity;
    expect(() => writeVrma({ ...motion, rootPositions }, rig)).toThrow(/joint "hips", frame 10/);
    const offsets = motion.skeleton.offsets.slice();
    offsets[3 * CANONICAL_JOINTS.indexOf('Head')] = NaN;
    expect(() => writeVrma({ ...motion, skeleton: { ...motion.skeleton, offsets } }, { ...rig, skeleton: { ...rig.skeleton, offsets } }))
      .toThrow(NonFiniteError);
  });

  it('a motion on another skeleton, an empty motion, per-joint translations: GltfError', () => {
    const other = copyRetarget(sourceClip(), presetRig('tall').skeleton);
    expect(() => writeVrma(other, rig)).toThrow(GltfError);
    expect(() => writeVrma(other, rig)).toThrow(/not on this rig's skeleton/);
    expect(() => writeVrma({ ...motion, frameCount: 0, rotations: new Float32Array(0), rootPositions: new Float32Array(0) }, rig))
      .toThrow(/no frames/);
    const translations = new Float32Array(motion.frameCount * 22 * 3);
    for (let f = 0; f < motion.frameCount; f++) translations.set(motion.skeleton.offsets, f * 66);
    expect(() => writeVrma({ ...motion, translations }, rig)).not.toThrow(); // equal to the rest: fine
    translations[(3 * 22 + 7) * 3] += 1;
    expect(() => writeVrma({ ...motion, translations }, rig)).toThrow(/translation on the hips only/);
  });
});
