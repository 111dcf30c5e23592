/**
 * The command line on real files: inspect (report and world positions checked against three.js' own BVH
 * reader, an independent implementation), retarget --method copy, and bad input.
 */
import { describe, expect, it } from 'vitest';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { AnimationMixer, Bone, LoopOnce, Vector3 } from 'three';
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';
import { importBvh, parseBvh, presetRig, forwardKinematics, footSkate, sourceFootContacts, contactMetrics, hipHeight, CANONICAL_JOINTS } from '../src/index.js';
import { dataFile } from './helpers/data.js';

const ROOT = join(import.meta.dirname, '..');
function cli(...args: string[]) {
  const r = spawnSync(process.execPath, ['--import', 'tsx', join(ROOT, 'src/cli/main.ts'), ...args], { encoding: 'utf8', cwd: ROOT, maxBuffer: 1 << 30 });
  return { code: r.status, stdout: r.stdout, stderr: r.stderr };
}

/** World positions (file units) of every bone at each frame, by three.js BVHLoader + AnimationMixer. */
function threePositions(text: string, frames: number[]): Map<string, Vector3[]> {
  const result = new BVHLoader().parse(text);
  const bones = result.skeleton.bones as Bone[];
  const root = bones[0];
  const mixer = new AnimationMixer(root);
  const action = mixer.clipAction(result.clip);
  action.setLoop(LoopOnce, 1); // a repeating action wraps the last frame's time back to frame 0
  action.clampWhenFinished = true;
  action.play();
  const out = new Map<string, Vector3[]>(bones.map((b) => [b.name, []]));
  const dt = result.clip.tracks[0].times[1] - result.clip.tracks[0].times[0];
  for (const f of frames) {
    mixer.setTime(f * dt);
    root.updateMatrixWorld(true);
    for (const b of bones) out.get(b.name)!.push(b.getWorldPosition(new Vector3()));
  }
  return out;
}

describe('tdcn-retarget inspect', () => {
  it('prints the mapping report, frames, fps, units and height as JSON', () => {
    const r = cli('inspect', dataFile('01_01.bvh'), '--json');
    expect(r.code).toBe(0);
    const j = JSON.parse(r.stdout);
    expect(j.joints).toEqual(CANONICAL_JOINTS);
    expect(j.frames).toBe(2752);
    expect(j.fps).toBeCloseTo(120, 2);
    expect(j.units).toBe('cmu');
    expect(j.mapping.Spine).toBe('LowerBack');
    expect(j.virtual).toEqual([]);
    expect(j.heightCm).toBeGreaterThan(100);
  });

  for (const file of ['Boxing_Toes.bvh', '01_03.bvh']) {
    it(`--positions agrees with three.js' BVH reader to 1e-3 cm on ${file}`, () => {
      const path = dataFile(file);
      const r = cli('inspect', path, '--positions');
      expect(r.code, r.stderr).toBe(0);
      const j = JSON.parse(r.stdout);
      const text = readFileSync(path, 'utf8');
      const frames = [0, 1, 7, 100, 555, j.frames - 1];
      const three = threePositions(text, frames);
      expect(j.positions.length).toBe(j.frames);
      let worst = 0;
      j.joints.forEach((name: string, c: number) => {
        const fileJoint = j.mapping[name];
        if (!fileJoint) return;
        frames.forEach((f, i) => {
          const v = three.get(fileJoint)![i].clone().multiplyScalar(j.scale);
          const p = j.positions[f][c];
          worst = Math.max(worst, Math.hypot(p[0] - v.x, p[1] - v.y, p[2] - v.z));
        });
      });
      expect(worst).toBeLessThan(1e-3);
    });
  }

  it('bad input: a message on stderr and a non-zero exit code, no stack trace', () => {
    const dir = mkdtempSync(join(tmpdir(), 'tdcn-cli-'));
    const bad = join(dir, 'broken.bvh');
    writeFileSync(bad, 'HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.03\n1 2 3\n1 2\n');
    const r = cli('inspect', bad);
    expect(r.code).toBe(1);
    expect(r.stderr).toMatch(/broken\.bvh:\d+: /);
    expect(r.stderr).not.toMatch(/\n\s+at /);
    const missing = cli('inspect', join(dir, 'nope.bvh'));
    expect(missing.code).toBe(1);
    expect(missing.stderr).toMatch(/nope\.bvh: cannot read file/);
    const usage = cli('retarget', dataFile('01_01.bvh'));
    expect(usage.code).toBe(2);
    expect(usage.stderr).toMatch(/--target/);
    const noTarget = cli('retarget', dataFile('01_01.bvh'), '--target', 'giant', '-o', join(dir, 'x.bvh'));
    expect(noTarget.code).toBe(2);
    expect(noTarget.stderr).toMatch(/neither a \.bvh file nor a preset/);
  });
});

describe('tdcn-retarget retarget --method copy', () => {
  it('writes the target rig with its own names and bone lengths and the source frame count', () => {
    const dir = mkdtempSync(join(tmpdir(), 'tdcn-cli-'));
    const out = join(dir, 'boxing_on_lafan.bvh');
    const r = cli('retarget', dataFile('Boxing_Toes.bvh'), '--target', dataFile('test.bvh'), '-o', out, '--method', 'copy');
    expect(r.code, r.stderr).toBe(0);
    const written = parseBvh(readFileSync(out, 'utf8'), { fileName: out });
    const target = parseBvh(readFileSync(dataFile('test.bvh'), 'utf8'));
    const source = parseBvh(readFileSync(dataFile('Boxing_Toes.bvh'), 'utf8'));
    expect(written.frameCount).toBe(source.frameCount);
    expect(written.joints.map((j) => j.name)).toEqual(target.joints.map((j) => j.name));
    written.joints.slice(1).forEach((j, i) => j.offset.forEach((x, k) => expect(x).toBeCloseTo(target.joints[i + 1].offset[k], 4)));
    // The copy keeps the canonical rotations: the written clip re-imported equals the source's rotations.
    const back = importBvh(readFileSync(out, 'utf8'));
    const src = importBvh(readFileSync(dataFile('Boxing_Toes.bvh'), 'utf8'));
    let worst = 0;
    for (let i = 0; i < back.clip.rotations.length; i += 4) {
      const d = [0, 1, 2, 3].reduce((s, k) => s + back.clip.rotations[i + k] * src.clip.rotations[i + k], 0);
      worst = Math.max(worst, 1 - Math.abs(d));
    }
    expect(worst).toBeLessThan(1e-5);
  });

  it('onto a proportion preset: the output has the preset bone lengths', () => {
    const dir = mkdtempSync(join(tmpdir(), 'tdcn-cli-'));
    const out = join(dir, 'walk_long_legs.bvh');
    const r = cli('retarget', dataFile('01_01.bvh'), '--target', 'long-legs', '-o', out, '--method', 'copy');
    expect(r.code, r.stderr).toBe(0);
    const rig = presetRig('long-legs');
    const back = importBvh(readFileSync(out, 'utf8'));
    back.clip.skeleton.offsets.forEach((x, i) => expect(x).toBeCloseTo(rig.skeleton.offsets[i], 3));
    const fk = forwardKinematics(back.clip.skeleton.parents, back.clip.skeleton.offsets, back.clip.rotations, back.clip.rootPositions);
    expect(fk.positions.every(Number.isFinite)).toBe(true);
  });

  it('--clean-feet: less foot skate, no foot below the floor, the upper body untouched in the written file', () => {
    const dir = mkdtempSync(join(tmpdir(), 'tdcn-cli-'));
    const plain = join(dir, 'plain.bvh'), clean = join(dir, 'clean.bvh');
    for (const [out, extra] of [[plain, []], [clean, ['--clean-feet']]] as const) {
      const r = cli('retarget', dataFile('test.bvh'), '--target', 'long-legs', '-o', out, '--method', 'copy', ...extra);
      expect(r.code, r.stderr).toBe(0);
      if (extra.length) expect(r.stderr).toMatch(/feet cleaned/);
    }
    const src = importBvh(readFileSync(dataFile('test.bvh'), 'utf8')).clip;
    const sc = sourceFootContacts(src);
    const [a, b] = [plain, clean].map((f) => importBvh(readFileSync(f, 'utf8')).clip);
    const pos = (m: typeof a) => forwardKinematics(m.skeleton.parents, m.skeleton.offsets, m.rotations, m.rootPositions).positions;
    const pa = pos(a), pb = pos(b);
    expect(footSkate(pb, sc.contacts, src.fps).cmPerS).toBeLessThan(0.6 * footSkate(pa, sc.contacts, src.fps).cmPerS);
    const k = hipHeight(presetRig('long-legs').skeleton) / hipHeight(src.skeleton);
    expect(contactMetrics(pb, pos(src), sc.contacts, k).footPenetrationMaxCm).toBeLessThan(0.05); // BVH text rounds
    const head = CANONICAL_JOINTS.indexOf('Head'), spine = CANONICAL_JOINTS.indexOf('Spine2');
    for (let f = 0; f < a.frameCount; f += 97) {
      for (const j of [head, spine]) { // above the hips only the hips' height may change
        const o = (f * 22 + j) * 3, r = f * 22 * 3;
        expect(pb[o] - pb[r]).toBeCloseTo(pa[o] - pa[r], 2);
        expect(pb[o + 1] - pb[r + 1]).toBeCloseTo(pa[o + 1] - pa[r + 1], 2);
      }
      expect(b.rootPositions[f * 3]).toBeCloseTo(a.rootPositions[f * 3], 3);
    }
  });

  it('--lock-feet names its replacement', () => {
    const r = cli('retarget', dataFile('test.bvh'), '--target', 'long-legs', '-o', join(tmpdir(), 'x.bvh'), '--method', 'copy', '--lock-feet');
    expect(r.code).toBe(2);
    expect(r.stderr).toMatch(/--lock-feet was replaced by --clean-feet/);
  });
});
