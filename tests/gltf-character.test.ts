/**
 * Skinned glTF / VRM characters as targets: reading the rig (rigFromGltf), writing the retargeted animation
 * (addAnimationToGltf), checked with three.js's GLTFLoader and AnimationMixer (an independent reader and
 * player): for sampled frames the played joints' world positions equal the library's FK of the retargeted
 * motion to 0.01 cm, the GLB loads with no warnings, and reads back with the same skeleton.
 * The four MIT avatars in ../shared/characters/valid are read from there when present (never copied here).
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import {
  addAnimationToGltf, CANONICAL_JOINTS, copyRetarget, exportBvh, forwardKinematics, GltfError, importBvh,
  MappingError, parseBvh, bvhToMotion, readGltf, rigFromGltf, writeGlb, type CanonicalRig, type Motion,
} from '../src/index.js';
import { dataFile } from './helpers/data.js';
import { avatarFiles, loadGlb, makeHumanoidGlb, mixerPositions, readAvatar, type HumanoidOptions } from './helpers/characters.js';

const FRAMES = 90;

/** The first FRAMES frames of LAFAN1 test.bvh as a canonical clip. */
function sourceClip(): Motion {
  const clip = importBvh(readFileSync(dataFile('test.bvh'), 'utf8'), { fileName: 'test.bvh' }).clip;
  const F = Math.min(FRAMES, clip.frameCount), J = clip.skeleton.names.length;
  return { ...clip, frameCount: F, rotations: clip.rotations.slice(0, F * J * 4), rootPositions: clip.rootPositions.slice(0, F * 3) };
}

/** Largest distance (cm) between three's played GLB and the library's FK, over every mapped joint and sampled frame. */
async function playedVsFk(glb: Uint8Array, rig: CanonicalRig, motion: Motion) {
  const { gltf, warnings, nodeObject } = await loadGlb(glb);
  const clip = gltf.animations[gltf.animations.length - 1];
  const mapped = CANONICAL_JOINTS.map((_, c) => c).filter((c) => rig.fileJoint[c] >= 0);
  const nodes = mapped.map((c) => rig.character!.nodes[rig.fileJoint[c]]);
  const frames = [0, 1, Math.floor(motion.frameCount / 3), Math.floor(motion.frameCount / 2), motion.frameCount - 1];
  const played = mixerPositions(gltf, nodeObject, clip, nodes, frames.map((f) => f / motion.fps));
  const fk = forwardKinematics(motion.skeleton.parents, motion.skeleton.offsets, motion.rotations, motion.rootPositions).positions;
  let worst = 0;
  frames.forEach((f, i) => mapped.forEach((c, k) => {
    for (let a = 0; a < 3; a++) {
      worst = Math.max(worst, Math.abs(played[(i * mapped.length + k) * 3 + a] - fk[(f * 22 + c) * 3 + a]));
    }
  }));
  return { worst, warnings, gltf, clip };
}

describe('rigFromGltf + addAnimationToGltf on the shared avatars (meshopt, quantised meshes, WebP)', () => {
  const files = avatarFiles();
  it('finds the avatars in ../shared/characters/valid', () => {
    if (!files.length) console.warn('../shared/characters/valid is absent: the avatar tests below do not run; bring your own character');
    expect(Array.isArray(files)).toBe(true);
  });
  const source = files.length ? sourceClip() : null;
  for (const name of files) {
    it(`${name}: maps all 22 joints, plays in three.js as the library computes (0.01 cm), keeps the file`, async () => {
      const bytes = readAvatar(name);
      const rig = await rigFromGltf(bytes, { fileName: name });
      expect(rig.report.virtual).toEqual([]);
      expect(rig.character!.humanoid).toBe('names');
      expect(rig.character!.bindPoseErrorCm).toBeLessThan(0.01); // the node pose is the bind pose
      expect(rig.character!.warnings).toEqual([]);
      const doc = readGltf(bytes);
      const jointNodes = new Set(doc.json.skins!.flatMap((s) => s.joints));
      expect(rig.fileSkeleton.names.length).toBe(jointNodes.size);

      const motion = copyRetarget(source!, rig.skeleton);
      const glb = addAnimationToGltf(bytes, motion, rig, { fileName: name });
      const { worst, warnings, gltf, clip } = await playedVsFk(glb, rig, motion);
      expect(warnings).toEqual([]);
      expect(worst).toBeLessThan(0.01);
      expect(gltf.animations.length).toBe(1);
      expect(clip.duration).toBeCloseTo((motion.frameCount - 1) / motion.fps, 5);
      let skinned = 0;
      gltf.scene.traverse((o) => { if ((o as { isSkinnedMesh?: boolean }).isSkinnedMesh) skinned++; });
      expect(skinned).toBe(doc.json.meshes!.length);

      // Everything but the new data is kept: same JSON outside accessors/bufferViews/buffers/animations,
      // the old accessors and bufferViews unchanged, the old BIN bytes a prefix of the new BIN chunk.
      const out = readGltf(glb);
      for (const key of Object.keys(doc.json)) {
        if (['accessors', 'bufferViews', 'buffers', 'animations'].includes(key)) continue;
        expect(out.json[key], key).toEqual(doc.json[key]);
      }
      expect(out.json.accessors!.slice(0, doc.json.accessors!.length)).toEqual(doc.json.accessors);
      expect(out.json.bufferViews!.slice(0, doc.json.bufferViews!.length)).toEqual(doc.json.bufferViews);
      expect(out.json.buffers!.slice(1)).toEqual(doc.json.buffers!.slice(1));
      const oldBin = doc.buffers[0]!.subarray(0, doc.json.buffers![0].byteLength);
      expect(Buffer.from(out.buffers[0]!.subarray(0, oldBin.length)).equals(Buffer.from(oldBin))).toBe(true);

      // The written file reads back as the same skeleton and mapping.
      const again = await rigFromGltf(glb, { fileName: 'out.glb' });
      expect(again.fileSkeleton.names).toEqual(rig.fileSkeleton.names);
      expect(Array.from(again.fileSkeleton.parents)).toEqual(Array.from(rig.fileSkeleton.parents));
      expect(Array.from(again.fileSkeleton.offsets)).toEqual(Array.from(rig.fileSkeleton.offsets));
      expect(again.report.mapping).toEqual(rig.report.mapping);
    });
  }

  it.runIf(files.length > 0)('exportBvh writes BVH on the avatar\'s own skeleton with the same joint positions', async () => {
    const bytes = readAvatar(files[0]);
    const rig = await rigFromGltf(bytes, { fileName: files[0] });
    const motion = copyRetarget(source!, rig.skeleton);
    const text = exportBvh(motion, rig);
    const bvh = parseBvh(text, { fileName: 'out.bvh' });
    expect(bvh.joints.map((j) => j.name)).toEqual(rig.fileSkeleton.names);
    const back = bvhToMotion(bvh, { units: 'cm' }).motion;
    const p = forwardKinematics(back.skeleton.parents, back.skeleton.offsets, back.rotations, back.rootPositions).positions;
    const q = forwardKinematics(motion.skeleton.parents, motion.skeleton.offsets, motion.rotations, motion.rootPositions).positions;
    let worst = 0;
    const nJ = rig.fileSkeleton.names.length;
    for (let f = 0; f < motion.frameCount; f++) {
      for (let c = 0; c < 22; c++) {
        const j = rig.fileJoint[c];
        if (j < 0) continue;
        for (let a = 0; a < 3; a++) worst = Math.max(worst, Math.abs(p[(f * nJ + j) * 3 + a] - q[(f * 22 + c) * 3 + a]));
      }
    }
    expect(worst).toBeLessThan(0.01); // 6 decimals of degrees and cm
  });
});

describe('characters made with three.js GLTFExporter', () => {
  const cases: [string, HumanoidOptions, string][] = [
    ['Mixamo names with prefix, T-pose', { prefix: 'mixamorig:' }, 'names'],
    ['A-pose, rotated bone frames, a 0.01-scaled Armature with cm bones', { aPose: true, rotatedFrames: true, centimetreArmature: true }, 'names'],
    ['VRM 0.x humanoid map (J_Bip names)', { naming: 'vrm', vrm: 0, aPose: true, rotatedFrames: true }, 'vrm0'],
    ['VRM 1.0 humanoid map (J_Bip names)', { naming: 'vrm', vrm: 1 }, 'vrm1'],
  ];
  const source = sourceClip();
  for (const [title, options, humanoid] of cases) {
    it(`${title}: maps, plays in three.js as the library computes (0.01 cm), reads back the same`, async () => {
      const bytes = await makeHumanoidGlb(options);
      const rig = await rigFromGltf(bytes, { fileName: 'made.glb' });
      expect(rig.character!.humanoid).toBe(humanoid);
      expect(rig.report.virtual).toEqual([]);
      expect(rig.report.mapping.LeftForeArm).toMatch(/ForeArm|LowerArm/);
      expect(rig.character!.bindPoseErrorCm).toBeLessThan(0.01);
      // Rest-pose rule: T- and A-pose targets both get the canonical T-pose, so the same source pose.
      expect(rig.skeleton.offsets[15 * 3]).toBeGreaterThan(0); // LeftArm is to the +X of the clavicle
      const motion = copyRetarget(source, rig.skeleton);
      const glb = addAnimationToGltf(bytes, motion, rig, { name: 'walk' });
      const { worst, warnings, clip } = await playedVsFk(glb, rig, motion);
      expect(warnings).toEqual([]);
      expect(worst).toBeLessThan(0.01);
      expect(clip.name).toBe('walk');
      const again = await rigFromGltf(glb);
      expect(again.fileSkeleton.names).toEqual(rig.fileSkeleton.names);
      expect(again.report.mapping).toEqual(rig.report.mapping);
      if (humanoid !== 'names') {
        // The VRM extension survives the write, and it is what mapped the J_Bip names.
        expect(readGltf(glb).json.extensions?.[humanoid === 'vrm0' ? 'VRM' : 'VRMC_vrm']).toBeDefined();
        const doc = readGltf(bytes);
        delete doc.json.extensions;
        await expect(rigFromGltf(writeGlb(doc.json, doc.buffers[0]), { fileName: 'plain.glb' })).rejects.toThrow(MappingError);
      }
    });
  }

  it('a .gltf with its buffer and image in separate files becomes one self-contained GLB', async () => {
    const glb = await makeHumanoidGlb({});
    const doc = readGltf(glb);
    const json = structuredClone(doc.json);
    const png = Uint8Array.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0, 0]);
    json.buffers = [{ byteLength: json.buffers![0].byteLength, uri: 'made%20it.bin' }];
    json.images = [{ uri: 'skin.png' }];
    json.samplers = [{}];
    json.textures = [{ source: 0, sampler: 0 }];
    json.materials![0].pbrMetallicRoughness = { ...json.materials![0].pbrMetallicRoughness, baseColorTexture: { index: 0 } };
    const text = new TextEncoder().encode(JSON.stringify(json));
    const resources = { 'made it.bin': doc.buffers[0]!.slice(0, json.buffers![0].byteLength), 'skin.png': png };
    await expect(rigFromGltf(text, { fileName: 'made.gltf' })).rejects.toThrow(/made\.gltf: buffer 0 is in the separate file 'made%20it\.bin'/);
    const rig = await rigFromGltf(text, { fileName: 'made.gltf', resources });
    const motion = copyRetarget(source, rig.skeleton);
    const out = addAnimationToGltf(text, motion, rig, { resources });
    const back = readGltf(out);
    expect(back.json.buffers!.every((b) => b.uri === undefined)).toBe(true);
    expect(back.json.images![0].uri).toBeUndefined();
    expect(back.json.images![0].mimeType).toBe('image/png');
    const { worst, warnings } = await playedVsFk(out, rig, motion);
    expect(warnings).toEqual([]);
    expect(worst).toBeLessThan(0.01);
  });
});

describe('files that are not usable characters give one clear error', () => {
  it('no skin, broken container, bad JSON, not humanoid', async () => {
    const glb = await makeHumanoidGlb({});
    const doc = readGltf(glb);
    const noSkin = structuredClone(doc.json);
    delete noSkin.skins;
    noSkin.nodes!.forEach((n) => delete n.skin);
    await expect(rigFromGltf(writeGlb(noSkin, doc.buffers[0]), { fileName: 'rock.glb' })).rejects.toThrow(/^rock\.glb: has no skin/);
    await expect(rigFromGltf(glb.subarray(0, 100), { fileName: 'cut.glb' })).rejects.toThrow(/^cut\.glb: truncated GLB/);
    await expect(rigFromGltf(new TextEncoder().encode('{"asset": '), { fileName: 'x.gltf' })).rejects.toThrow(/^x\.gltf: not valid glTF JSON/);
    await expect(rigFromGltf(new TextEncoder().encode('hello'), { fileName: 'x.txt' })).rejects.toThrow(GltfError);
    // A skinned tail (a chain of bones with no legs or arms) is not a humanoid.
    const tail = structuredClone(doc.json);
    const hips = tail.nodes!.findIndex((n) => n.name === 'Hips');
    tail.nodes![hips].children = tail.nodes![hips].children!.filter((c) => tail.nodes![c].name === 'Spine');
    const keep = new Set<number>();
    const walk = (n: number) => { keep.add(n); for (const c of tail.nodes![n].children ?? []) walk(c); };
    walk(hips);
    tail.skins![0].joints = tail.skins![0].joints.filter((j) => keep.has(j));
    delete tail.skins![0].inverseBindMatrices;
    await expect(rigFromGltf(writeGlb(tail, doc.buffers[0]), { fileName: 'tail.glb' })).rejects.toThrow(/tail\.glb: no left knee found/);
  });

  it('addAnimationToGltf refuses a rig read from another file', async () => {
    const a = await makeHumanoidGlb({});
    const b = await makeHumanoidGlb({ naming: 'vrm', vrm: 1 });
    const rig = await rigFromGltf(a);
    const motion = copyRetarget(sourceClip(), rig.skeleton);
    expect(() => addAnimationToGltf(b, motion, rig, { fileName: 'b.glb' })).toThrow(/b\.glb: the rig was read from another file/);
  });
});
