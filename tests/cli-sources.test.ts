/**
 * Every source format through the command line and the evaluation, on files made by real exporters: a
 * Mixamo-named binary FBX and a GLB from Blender, a multi-clip GLB from three.js's GLTFExporter, a VRMA from the
 * library's writer. Each is inspected (report, units, frames, fps, warnings), retargeted onto a preset, a BVH
 * rig and a character with both methods and the clean-up, and evaluated from a folder.
 */
import { beforeAll, describe, expect, it } from 'vitest';
import { copyFileSync, mkdirSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { importBvh, importMotion, motionPositions, copyRetarget, presetRig, writeVrma } from '../src/index.js';
import { cliMain } from './helpers/cli.js';
import { blenderExport } from './helpers/blender.js';
import { bvhPair, exportGlb, subsetClip } from './helpers/gltf-clips.js';
import { dataFile, readData } from './helpers/data.js';
import { installFileReader, makeHumanoidGlb } from './helpers/characters.js';
import { runEvaluate } from '../tools/eval/evaluate.js';

let dir: string;
const files: Record<string, string> = {};

beforeAll(async () => {
  installFileReader();
  dir = mkdtempSync(join(tmpdir(), 'tdcn-cli-sources-'));
  mkdirSync(join(dir, 'sources'));
  files.fbx = join(dir, 'sources', 'walk.fbx');
  copyFileSync(blenderExport(dataFile('test.bvh'), { format: 'fbx', frames: 90, mixamoNames: true, scale: 0.01 }), files.fbx);
  files.blenderGlb = join(dir, 'sources', 'jump.glb');
  copyFileSync(blenderExport(dataFile('01_01.bvh'), { format: 'glb', frames: 240, scale: 2.54 / 0.45 / 100 }), files.blenderGlb);
  const a = bvhPair('test.bvh', 0, 60, 'first'), b = bvhPair('test.bvh', 300, 45, 'second');
  files.multi = join(dir, 'sources', 'two.glb');
  writeFileSync(files.multi, await exportGlb(a.bones, [a.clip, subsetClip(b.clip, [...Array(45).keys()], 'second')]));
  const src = importBvh(readData('test3.bvh'), { fileName: 'test3.bvh' });
  const cut = { ...src.clip, frameCount: 72, rotations: src.clip.rotations.slice(0, 72 * 22 * 4), rootPositions: src.clip.rootPositions.slice(0, 72 * 3) };
  files.vrma = join(dir, 'sources', 'stretch.vrma');
  writeFileSync(files.vrma, writeVrma(copyRetarget(cut, presetRig('tall').skeleton), presetRig('tall')));
  files.character = join(dir, 'character.glb');
  writeFileSync(files.character, await makeHumanoidGlb({ naming: 'mixamo', prefix: 'mixamorig:' }));
  files.rig = dataFile('01_03.bvh');
}, 300_000);

describe('inspect, every source format', () => {
  it('reports format, frames, fps, units and the mapping of each', async () => {
    const fbx = await cliMain('inspect', files.fbx);
    expect(fbx.code, fbx.stderr).toBe(0);
    expect(fbx.stdout).toMatch(/walk\.fbx: FBX, 90 frames at 30(\.000\d)? fps \(3 s\), 22 joints, units cm \(x1 to cm, the file declares UnitScaleFactor 1\b/);
    expect(fbx.stdout).toMatch(/LeftUpLeg\s+<- mixamorig:?LeftUpLeg/);
    expect(fbx.stdout).toMatch(/height H = 1[5-9]\d\.\d+ cm/); // a person, not a 170 m giant: Blender's import scale 0.01 (cm -> m)
    const multi = JSON.parse((await cliMain('inspect', files.multi, '--json', '--clip', 'second')).stdout);
    expect(multi).toMatchObject({ format: 'gltf', clips: ['first', 'second'], clip: 'second', frames: 45, units: 'm' });
    expect(multi.fps).toBeCloseTo(30, 2);
    expect((await cliMain('inspect', files.multi)).stdout).toMatch(/clip 0: "first" of 2 \(--clip NAME\|INDEX\): 0 "first", 1 "second"/);
    const vrma = JSON.parse((await cliMain('inspect', files.vrma, '--json')).stdout);
    expect(vrma).toMatchObject({ format: 'vrma', frames: 72, virtual: [] });
    const glb = JSON.parse((await cliMain('inspect', files.blenderGlb, '--json')).stdout);
    expect(glb).toMatchObject({ format: 'gltf' });
    expect(glb.fps).toBeCloseTo(120, 1);
  });

  it('prints the reader\'s warnings in the plain report too', async () => {
    const text = readData('test3.bvh');
    const extra = text.trimEnd() + '\n' + text.trimEnd().split('\n').pop() + '\n';
    const path = join(dir, 'extra.bvh');
    writeFileSync(path, extra);
    const r = await cliMain('inspect', path);
    expect(r.stdout).toMatch(/^warning: .*frame line/m);
  });

  it('names what a file that is no motion is, in one line', async () => {
    const png = join(dir, 'photo.fbx');
    writeFileSync(png, new Uint8Array([0x89, 0x50, 0x4e, 0x47, 13, 10, 26, 10, 0, 0, 0, 13]));
    const r = await cliMain('inspect', png);
    expect(r.code).toBe(1);
    expect(r.stderr.trim().split('\n')).toHaveLength(1);
    expect(r.stderr).toMatch(/photo\.fbx: is a PNG image, not a motion file/);
    const noAnim = join(dir, 'still.glb');
    writeFileSync(noAnim, readFileSync(files.character));
    const s = await cliMain('retarget', noAnim, '--target', 'child', '-o', join(dir, 'x.bvh'), '--method', 'copy');
    expect(s.code).toBe(1);
    expect(s.stderr).toMatch(/still\.glb: has no animation; as a target it is a character/);
  });
});

describe('retarget, every source format', () => {
  it('onto a preset, a BVH rig and a character, with the copy, the network and the clean-up', async () => {
    for (const [name, src] of [['fbx', files.fbx], ['glb', files.multi], ['vrma', files.vrma], ['blender-glb', files.blenderGlb]]) {
      const expected = (await importMotion(readFileSync(src), { fileName: src })).clip.frameCount;
      const outs = [
        ['--target', 'child', '-o', join(dir, `${name}-child.bvh`), '--method', 'copy', '--clean-feet'],
        ['--target', files.rig, '-o', join(dir, `${name}-rig.bvh`), '--method', 'tdcn'],
        ['--target', files.character, '-o', join(dir, `${name}-character.glb`), '--method', 'copy'],
        ['--target', 'long-legs', '-o', join(dir, `${name}-long.vrma`), '--method', 'tdcn', '--clean-feet'],
      ];
      for (const args of outs) {
        const r = await cliMain('retarget', src, ...args, '-q');
        expect(r.code, `${name} ${args.join(' ')}: ${r.stderr}`).toBe(0);
        const out = args[3];
        const back = await importMotion(readFileSync(out), { fileName: out });
        expect(back.clip.frameCount, `${name} -> ${out}`).toBe(expected);
        const p = motionPositions(back.clip);
        expect(p.every(Number.isFinite)).toBe(true);
      }
    }
  }, 300_000);

  it('the copy from an FBX equals the copy from the BVH it was made from', async () => {
    const out = join(dir, 'fbx-copy.bvh');
    expect((await cliMain('retarget', files.fbx, '--target', 'child', '-o', out, '--method', 'copy', '-q')).code).toBe(0);
    const bvh = join(dir, 'bvh90.bvh');
    const text = readData('test.bvh');
    const head = text.slice(0, text.indexOf('MOTION'));
    const rows = text.slice(text.indexOf('Frame Time')).split('\n').slice(1, 91);
    writeFileSync(bvh, `${head}MOTION\nFrames: 90\nFrame Time: 0.033333\n${rows.join('\n')}\n`);
    const ref = join(dir, 'bvh-copy.bvh');
    expect((await cliMain('retarget', bvh, '--target', 'child', '-o', ref, '--method', 'copy', '-q')).code).toBe(0);
    const a = motionPositions(importBvh(readFileSync(out, 'utf8')).clip), b = motionPositions(importBvh(readFileSync(ref, 'utf8')).clip);
    let worst = 0;
    for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
    expect(worst).toBeLessThan(0.1);
  }, 120_000);
});

describe('npm run evaluate on a folder of FBX, GLB and VRMA files', () => {
  it('reads every format and reports every method for each', async () => {
    const report = await runEvaluate({
      sources: join(dir, 'sources'), targets: ['child'], methods: ['tdcn', 'copy', 'copy-clean', 'three'], maxFrames: 90, cycle: false, uniform: false,
    });
    expect(report.sources.map((s) => [s.file, (s as { format?: string }).format]).sort()).toEqual([
      ['jump.glb', 'gltf'], ['stretch.vrma', 'vrma'], ['two.glb', 'gltf'], ['walk.fbx', 'fbx'],
    ]);
    for (const file of ['jump.glb', 'stretch.vrma', 'two.glb', 'walk.fbx']) {
      const methods = report.clips.filter((r) => r.file === file).map((r) => r.method).sort();
      expect(methods, file).toEqual(['copy', 'copy-clean', 'tdcn']);
    }
    // The three.js baselines read BVH only: skipped with the reason, the run goes on.
    expect(report.skipped.filter((s) => s.method === 'three').length).toBe(4);
    expect(report.skipped.find((s) => s.method === 'three')!.reason).toMatch(/read BVH sources only/);
  }, 300_000);
});
