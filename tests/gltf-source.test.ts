/**
 * glTF animations as motion sources (readGltfMotion): GLBs written by three.js's GLTFExporter from registry
 * BVH clips (three's BVHLoader), read back and compared by forward kinematics with the BVH they were made
 * from (importBvh's file motion) or, where keys are uneven, STEP or CUBICSPLINE, with three's own playback
 * (GLTFLoader + AnimationMixer), to 0.1 cm per joint and frame; clips chosen by name and index; bad files.
 */
import { describe, expect, it } from 'vitest';
import { GltfError, motionPositions, readGltf, type Motion } from '../src/index.js';
import { readGltfMotion } from '../src/gltf/motion.js';
import { frameGrid, sampleAt } from '../src/gltf/sampler.js';
import { bvhPair, editGlb, exportGlb, subsetClip, toCubicSpline } from './helpers/gltf-clips.js';
import { loadGlb, makeHumanoidGlb, mixerPositions } from './helpers/characters.js';
import { blenderExport } from './helpers/blender.js';
import { dataFile, readData } from './helpers/data.js';
import { bvhFrames } from './helpers/gltf-clips.js';
import { addAnimationToGltf, canonicalise, canonicalToMotion, copyRetarget, importBvh, rigFromGltf } from '../src/index.js';
import { readFileSync } from 'node:fs';

/**
 * Largest distance (cm) between the read motion's joints and reference positions `[F, names, 3]`, by name,
 * over the frames both have.
 */
function worstVs(read: Motion, ref: ArrayLike<number>, names: string[]): number {
  const pos = motionPositions(read);
  const J = read.skeleton.names.length, F = Math.min(read.frameCount, ref.length / (names.length * 3));
  const idx = names.map((n) => read.skeleton.names.indexOf(n));
  expect(idx.every((i) => i >= 0), `joints ${names.filter((_, k) => idx[k] < 0)} missing`).toBe(true);
  let worst = 0;
  for (let f = 0; f < F; f++) {
    idx.forEach((j, k) => {
      const d = Math.hypot(...[0, 1, 2].map((a) => pos[(f * J + j) * 3 + a] - ref[(f * names.length + k) * 3 + a]));
      worst = Math.max(worst, d);
    });
  }
  return worst;
}

/** FK of a BVH file motion and its joint names. */
const fkOf = (m: Motion) => ({ ref: motionPositions(m), names: m.skeleton.names });

/** three's playback of a GLB's animation `clipIndex` at the read motion's frame times, by joint name. */
async function threePlayback(glb: Uint8Array, read: Motion, names: string[], clipIndex = 0) {
  const { gltf, nodeObject } = await loadGlb(glb);
  const json = readGltf(glb).json;
  const nodes = names.map((n) => json.nodes!.findIndex((x) => x.name === n));
  const times = Array.from({ length: read.frameCount }, (_, f) => f / read.fps);
  return mixerPositions(gltf, nodeObject, gltf.animations[clipIndex], nodes, times);
}

describe('readGltfMotion on GLBs exported by three.js from BVH', () => {
  it('two clips in one file (one minute of LAFAN1 test.bvh and a short one): by name, by index, first by default', async () => {
    const long = bvhPair('test.bvh', 0, 1800, 'minute');
    const short = bvhPair('test.bvh', 3000, 90, 'short');
    const glb = await exportGlb(long.bones, [long.clip, short.clip]);
    const t0 = performance.now();
    const first = await readGltfMotion(glb, { fileName: 'two.glb' });
    const ms = performance.now() - t0;
    console.log(`read a one-minute GLB (${glb.length} bytes, 1800 frames x 22 joints) in ${ms.toFixed(0)} ms`);
    expect(first.format).toBe('gltf');
    expect(first.clips).toEqual(['minute', 'short']);
    expect(first.clipIndex).toBe(0);
    expect(first.unitsChoice).toEqual({ units: 'm', scale: 100, detected: false, reason: 'glTF lengths are metres' });
    expect(first.warnings).toEqual([]);
    expect(first.motion.frameCount).toBe(1800);
    expect(first.motion.fps).toBeCloseTo(long.motion.fps, 3);
    expect(first.motion.translations).toBeUndefined();
    const a = fkOf(long.motion);
    expect(worstVs(first.motion, a.ref, a.names)).toBeLessThan(0.1);

    for (const clip of ['short', 1] as const) {
      const read = await readGltfMotion(glb, { fileName: 'two.glb', clip });
      expect(read.clipIndex).toBe(1);
      expect(read.motion.frameCount).toBe(90);
      const b = fkOf(short.motion);
      expect(worstVs(read.motion, b.ref, b.names)).toBeLessThan(0.1);
    }
    await expect(readGltfMotion(glb, { fileName: 'two.glb', clip: 'run' })).rejects.toThrow(/two\.glb: has no animation 'run'; its animations are 0: 'minute', 1: 'short'/);
    await expect(readGltfMotion(glb, { fileName: 'two.glb', clip: 2 })).rejects.toThrow(GltfError);
    await expect(readGltfMotion(glb, { fileName: 'two.glb', maxFrames: 1000 })).rejects.toThrow(/1800 frames .* limit of 1000/);
  });

  it('CMU 01_01.bvh (31 joints, 120 fps, CMU units), skinned: the skin\'s joints, rest = bind pose', async () => {
    const pair = bvhPair('01_01.bvh', 0, 360);
    const glb = await exportGlb(pair.bones, [pair.clip], true);
    expect(readGltf(glb).json.skins?.length).toBe(1);
    const read = await readGltfMotion(glb, { fileName: '01_01.glb' });
    expect(read.warnings).toEqual([]);
    expect(read.clips).toEqual(['clip']);
    expect(read.motion.frameCount).toBe(360);
    expect(read.motion.fps).toBeCloseTo(pair.motion.fps, 2);
    expect(Math.abs(read.motion.fps - 120)).toBeLessThan(0.01);
    // The skin holds BVHLoader's end-site bones too: every BVH joint is there, named as in the BVH.
    const r = fkOf(pair.motion);
    expect(worstVs(read.motion, r.ref, r.names)).toBeLessThan(0.1);
  });

  it('a .gltf JSON with its buffer in a separate file (resources)', async () => {
    const pair = bvhPair('test.bvh', 100, 60);
    const glb = await exportGlb(pair.bones, [pair.clip]);
    const doc = readGltf(glb);
    const json = structuredClone(doc.json);
    json.buffers![0].uri = 'clip.bin';
    const text = new TextEncoder().encode(JSON.stringify(json));
    const read = await readGltfMotion(text, { fileName: 'clip.gltf', resources: { 'clip.bin': doc.buffers[0]! } });
    const r = fkOf(pair.motion);
    expect(worstVs(read.motion, r.ref, r.names)).toBeLessThan(0.1);
    await expect(readGltfMotion(text, { fileName: 'clip.gltf' })).rejects.toThrow(/clip\.gltf: .*clip\.bin/);
  });

  it('keys on a grid with gaps: the grid\'s rate; keys at uneven times: 30 fps; as three.js plays them (LINEAR, STEP)', async () => {
    const pair = bvhPair('test.bvh', 500, 120);
    const keep = Array.from({ length: 120 }, (_, f) => f).filter((f) => f % 3 === 0 || f % 7 === 0 || f === 119);
    const names = pair.motion.skeleton.names;
    const gaps = await exportGlb(pair.bones, [subsetClip(pair.clip, keep, 'gaps')]);
    const onGrid = await readGltfMotion(gaps, { fileName: 'gaps.glb' });
    expect(onGrid.warnings).toEqual([]);
    expect(onGrid.motion.fps).toBeCloseTo(pair.motion.fps, 3);
    expect(onGrid.motion.frameCount).toBe(120);
    expect(worstVs(onGrid.motion, await threePlayback(gaps, onGrid.motion, names), names)).toBeLessThan(0.1);

    const warp = (t: number) => t + 0.02 * Math.sin(5 * t); // strictly increasing, off any grid
    for (const step of [false, true]) {
      const glb = await exportGlb(pair.bones, [subsetClip(pair.clip, keep, step ? 'step' : 'uneven', step, warp)]);
      const sampler = readGltf(glb).json.animations![0].samplers[0];
      expect(sampler.interpolation).toBe(step ? 'STEP' : 'LINEAR');
      const read = await readGltfMotion(glb, { fileName: 'uneven.glb' });
      expect(read.warnings).toEqual(["animation '" + (step ? 'step' : 'uneven') + "': keys at uneven times, resampled at 30 fps"]);
      expect(read.motion.fps).toBe(30);
      const span = Math.fround(warp(Math.fround(119 * 0.033333))) - 0;
      expect(read.motion.frameCount).toBe(Math.round(span * 30) + 1);
      const played = await threePlayback(glb, read.motion, names);
      expect(worstVs(read.motion, played, names)).toBeLessThan(0.1);
    }
  });

  it('CUBICSPLINE (made by editing the exported file): Hermite with the tangents, as three.js plays it', async () => {
    const pair = bvhPair('test.bvh', 800, 90);
    const keep = Array.from({ length: 90 }, (_, f) => f).filter((f) => f % 4 === 0 || f % 5 === 0 || f === 89);
    const warp = (t: number) => t + 0.02 * Math.sin(5 * t);
    const glb = await toCubicSpline(await exportGlb(pair.bones, [subsetClip(pair.clip, keep, 'cubic', false, warp)]));
    expect(readGltf(glb).json.animations![0].samplers.every((s: { interpolation: string }) => s.interpolation === 'CUBICSPLINE')).toBe(true);
    const read = await readGltfMotion(glb, { fileName: 'cubic.glb' });
    const names = pair.motion.skeleton.names;
    const played = await threePlayback(glb, read.motion, names);
    expect(worstVs(read.motion, played, names)).toBeLessThan(0.1);
    // Cubic and linear differ between keys (so the test sees the spline).
    const linear = await readGltfMotion(await exportGlb(bvhPair('test.bvh', 800, 90).bones, [subsetClip(pair.clip, keep, 'cubic', false, warp)]), { fileName: 'l.glb' });
    expect(worstVs(linear.motion, played, names)).toBeGreaterThan(0.1);
  });

  it('a character is a source too: a VRM 1.0 character with an animation the library wrote reads back with its humanoid map', async () => {
    const bytes = await makeHumanoidGlb({ naming: 'vrm', vrm: 1, rotatedFrames: true });
    const rig = await rigFromGltf(bytes, { fileName: 'avatar.vrm' });
    const clip = importBvh(bvhFrames(readData('test.bvh'), 0, 60), { fileName: 'test.bvh' }).clip;
    const motion = copyRetarget(clip, rig.skeleton);
    const glb = addAnimationToGltf(bytes, motion, rig, { name: 'walk' });
    const read = await readGltfMotion(glb, { fileName: 'avatar.vrm' });
    expect(read.clips).toEqual(['walk']);
    expect(read.warnings).toEqual([]);
    expect(read.humanoid).toMatchObject({ Hips: 'J_Bip_C_Hips', Spine1: 'J_Bip_C_Chest', Spine2: 'J_Bip_C_UpperChest', LeftToeBase: 'J_Bip_L_ToeBase' });
    const onFile = canonicalToMotion(motion, rig);
    expect(read.motion.frameCount).toBe(60);
    expect(worstVs(read.motion, motionPositions(onFile), onFile.skeleton.names)).toBeLessThan(0.1);
    // Units the user gives replace the format's metres.
    const cm = await readGltfMotion(glb, { fileName: 'avatar.vrm', units: 'cm' });
    expect(cm.unitsChoice).toEqual({ units: 'cm', scale: 1, detected: false, reason: 'given' });
    expect(cm.motion.rootPositions[1]).toBeCloseTo(read.motion.rootPositions[1] / 100, 4);
  });

  it('a sparse accessor (some rotation keys replaced) reads as three.js plays it', async () => {
    const pair = bvhPair('test.bvh', 40, 30);
    const names = pair.motion.skeleton.names;
    const glb = editGlb(await exportGlb(pair.bones, [pair.clip]), (json, bin) => {
      const anim = json.animations![0];
      const ch = anim.channels.find((c: { target: { node: number; path: string } }) => c.target.path === 'rotation' && json.nodes![c.target.node].name === 'LeftUpLeg');
      const acc = json.accessors![anim.samplers[ch.sampler].output];
      const extra = new Uint8Array(8 + 32);
      const dv = new DataView(extra.buffer);
      dv.setUint32(0, 10, true); dv.setUint32(4, 20, true); // keys 10 and 20 ...
      [[0.5, 0, 0, Math.sqrt(0.75)], [0, 0.6, 0, 0.8]].flat().forEach((v, i) => dv.setFloat32(8 + i * 4, v, true)); // ... become these
      const at = bin.length;
      json.bufferViews!.push({ buffer: 0, byteOffset: at, byteLength: 8 }, { buffer: 0, byteOffset: at + 8, byteLength: 32 });
      const nv = json.bufferViews!.length;
      acc.sparse = { count: 2, indices: { bufferView: nv - 2, componentType: 5125 }, values: { bufferView: nv - 1 } };
      const out = new Uint8Array(at + extra.length);
      out.set(bin); out.set(extra, at);
      return out;
    });
    const read = await readGltfMotion(glb, { fileName: 'sparse.glb' });
    const played = await threePlayback(glb, read.motion, names);
    expect(worstVs(read.motion, played, names)).toBeLessThan(0.1);
    const dense = await readGltfMotion(await exportGlb(bvhPair('test.bvh', 40, 30).bones, [pair.clip]), { fileName: 'dense.glb' });
    expect(worstVs(dense.motion, played, names)).toBeGreaterThan(1); // the substitution moved the leg
  });

  it('sampleAt: CUBICSPLINE is exact on a cubic, LINEAR lerps and slerps, STEP holds, ends hold', () => {
    const times = [0, 0.4, 1, 1.5];
    const p = (t: number) => t * t * t - 2 * t, dp = (t: number) => 3 * t * t - 2;
    const cubic = times.flatMap((t) => [dp(t), p(t), dp(t)]);
    const at = [-1, 0.1, 0.5, 0.9, 1.2, 2];
    const got = sampleAt(times, cubic, 1, 'CUBICSPLINE', at, false);
    at.forEach((t, i) => expect(got[i]).toBeCloseTo(p(Math.min(1.5, Math.max(0, t))), 12));
    expect(Array.from(sampleAt([0, 1], [0, 10], 1, 'LINEAR', [0.25], false))).toEqual([2.5]);
    expect(Array.from(sampleAt([0, 1, 2], [0, 10, 20], 1, 'STEP', [0.99, 1, 1.5, 3], false))).toEqual([0, 10, 10, 20]);
    // 0 and 90 degrees about z (x, y, z, w); the second key on the far hemisphere: the short way, 45 degrees.
    const h = Math.SQRT1_2;
    const q = sampleAt([0, 1], [0, 0, 0, 1, 0, 0, -h, -h], 4, 'LINEAR', [0.5], true);
    const s = Math.sign(q[3]);
    [0, 0, Math.sin(Math.PI / 8), Math.cos(Math.PI / 8)].forEach((v, k) => expect(s * q[k]).toBeCloseTo(v, 12));
  });

  it('frameGrid: the keys\' own rate where regular (24, 60, 1/0.033333, with gaps), else 30 fps', () => {
    const grid = (n: number, dt: number) => Float32Array.from({ length: n }, (_, i) => i * dt);
    expect(frameGrid([grid(49, 1 / 24)])).toMatchObject({ fps: 24, frameCount: 49, regular: true });
    expect(frameGrid([grid(3601, 1 / 60), Float32Array.of(0, 60)])).toMatchObject({ fps: 60, frameCount: 3601, regular: true });
    expect(frameGrid([grid(100, 0.033333)]).fps).toBeCloseTo(30.0003, 3);
    expect(frameGrid([Float32Array.of(0, 0.1, 0.17, 0.4)])).toMatchObject({ fps: 30, frameCount: 13, regular: false });
    expect(frameGrid([Float32Array.of(0.5)]).frameCount).toBe(0);
    const gap = Float32Array.from({ length: 121 }, (_, i) => i / 60).filter((t) => t < 0.5 || t > 1); // 0.5 s without keys
    expect(frameGrid([gap])).toMatchObject({ fps: 60, frameCount: 121, regular: true });
    expect(frameGrid([grid(7184, 1 / 30)])).toMatchObject({ fps: 30, frameCount: 7184, regular: true });
    expect(frameGrid([Float32Array.of(0, 0.001, 10)])).toMatchObject({ fps: 30, frameCount: 301, regular: false }); // 10001 points for 3 keys
    expect(frameGrid([Float32Array.of(1, 1.5, 2)])).toMatchObject({ fps: 2, start: 1, frameCount: 3 });
  });
});

describe('readGltfMotion on GLBs exported by Blender 3.4 from BVH (tests/helpers/blender.ts)', () => {
  const cases = [
    { file: 'test.bvh', frames: 300, withMesh: false },
    { file: '01_01.bvh', frames: 240, withMesh: true },
  ];
  for (const c of cases) {
    it(`${c.file}${c.withMesh ? ', with a skinned mesh' : ''}: positions as the BVH's over ${c.frames} frames (0.1 cm), frame count and rate`, async () => {
      const bvh = importBvh(bvhFrames(readData(c.file), 0, c.frames), { fileName: c.file });
      // Blender's BVH import scale is BVH unit -> metres.
      const path = blenderExport(dataFile(c.file), { format: 'glb', frames: c.frames, withMesh: c.withMesh, scale: bvh.scale / 100 });
      const glb = new Uint8Array(readFileSync(path));
      const t0 = performance.now();
      const read = await readGltfMotion(glb, { fileName: `${c.file}.glb` });
      console.log(`read Blender's ${c.file}.glb (${glb.length} bytes, ${read.motion.frameCount} frames x ${read.motion.skeleton.names.length} joints) in ${(performance.now() - t0).toFixed(0)} ms`);
      // Blender's glTF exporter writes the action's whole range (the scene crop only limits the FBX export).
      const whole = importBvh(readData(c.file), { fileName: c.file }).fileMotion.frameCount;
      expect(read.motion.frameCount).toBe(whole);
      expect(Math.abs(read.motion.fps - bvh.fileMotion.fps) / bvh.fileMotion.fps).toBeLessThan(1e-3);
      expect(read.warnings).toEqual([]);
      const r = fkOf(bvh.fileMotion);
      expect(worstVs(read.motion, r.ref, r.names)).toBeLessThan(0.1);
      // And on the canonical skeleton, as importMotion will canonicalise it: the BVH's canonical clip.
      const canon = canonicalise(read.motion, { name: c.file }).clip;
      const a = motionPositions(canon), b = motionPositions(bvh.clip);
      let worst = 0;
      for (let i = 0; i < c.frames * 22 * 3; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
      expect(worst).toBeLessThan(0.1);
    }, 120_000);
  }
});

describe('readGltfMotion: bad files fail with one line naming the file', () => {
  const small = async () => { const p = bvhPair('test.bvh', 0, 20); return exportGlb(p.bones, [p.clip]); };

  it('truncated file', async () => {
    const glb = await small();
    const err = await readGltfMotion(glb.subarray(0, Math.floor(glb.length / 2)), { fileName: 'cut.glb' }).catch((e) => e);
    expect(err).toBeInstanceOf(GltfError);
    expect(err.message).toMatch(/^cut\.glb: truncated GLB/);
    expect(err.message).not.toContain('\n');
  });

  it('a character without animation', async () => {
    await expect(readGltfMotion(await makeHumanoidGlb(), { fileName: 'char.glb' }))
      .rejects.toThrow(/^char\.glb: has no animation; as a target it is a character$/);
  });

  it('an animation that targets no node (no skeleton)', async () => {
    const glb = editGlb(await small(), (json) => {
      for (const c of json.animations![0].channels) delete c.target.node;
    });
    await expect(readGltfMotion(glb, { fileName: 'nodes.glb' })).rejects.toThrow(/^nodes\.glb: has no skeleton: animation 'clip' targets no node/);
  });

  it('a zero-length clip', async () => {
    const glb = editGlb(await small(), (json) => {
      for (const s of json.animations![0].samplers) { json.accessors![s.input].count = 1; json.accessors![s.output].count = 1; }
    });
    await expect(readGltfMotion(glb, { fileName: 'zero.glb' })).rejects.toThrow(/^zero\.glb: animation 'clip' has zero length/);
  });

  it('NaN keys (a value, a time)', async () => {
    const base = await small();
    for (const which of ['output', 'input'] as const) {
      const glb = editGlb(base, (json, bin) => {
        const acc = json.accessors![json.animations![0].samplers[1][which]];
        const view = json.bufferViews![acc.bufferView];
        new DataView(bin.buffer).setFloat32((view.byteOffset ?? 0) + (acc.byteOffset ?? 0) + 4, NaN, true);
      });
      await expect(readGltfMotion(glb, { fileName: 'nan.glb' })).rejects.toThrow(/^nan\.glb: animation 'clip' channel 1: .* (is NaN|value 0 is NaN)/);
    }
  });

  it('scale channels: ignored with a warning when not 1', async () => {
    const glb = editGlb(await small(), (json) => {
      const anim = json.animations![0];
      const s = anim.samplers[anim.channels.find((c: { target: { path: string } }) => c.target.path === 'translation').sampler];
      anim.channels.push({ sampler: anim.samplers.length, target: { node: 0, path: 'scale' } });
      anim.samplers.push({ ...s }); // the translation values read as a scale: not 1
    });
    const read = await readGltfMotion(glb, { fileName: 'scale.glb' });
    expect(read.warnings.some((w) => /scale channels are ignored/.test(w))).toBe(true);
  });

  it('not a glTF file', async () => {
    await expect(readGltfMotion(new TextEncoder().encode('HIERARCHY'), { fileName: 'x.glb' })).rejects.toThrow(/^x\.glb: not a glTF file/);
  });
});
