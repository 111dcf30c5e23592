/**
 * `npm run evaluate` (tools/eval/evaluate.ts, core.ts, markdown.ts, three-retarget.ts) on two short clips
 * cut from the real files, with the tiny (untrained) model: the report schema, copy's zero MSE_h against itself,
 * exact answers where they are known (copy and three.js on uniformly scaled targets, three.js with the rest-pose
 * correction against copy), a broken file under `skipped`, and the command line end to end.
 */
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { parseBvh, writeBvh } from '../src/bvh/index.js';
import { importBvh } from '../src/io.js';
import { mseHLong } from '../src/metrics/index.js';
import { presetRig } from '../src/skeleton/presets.js';
import { motionPositions } from '../src/index.js';
import { pairContext, pairMetrics, perJointMseH, perJointPoseMseH, scaledSkeleton, uniformExact } from '../tools/eval/core.js';
import { runEvaluate, type EvaluateReport } from '../tools/eval/evaluate.js';
import { markdownTables } from '../tools/eval/markdown.js';
import { resultsJson } from '../tools/eval/results-json.js';
import { loadThreeSource, threeRetarget } from '../tools/eval/three-retarget.js';
import { readData } from './helpers/data.js';
import { humanoid, RIG_FAMILIES, rigBvh } from './helpers/rigs.js';

const REPO = resolve(dirname(fileURLToPath(import.meta.url)), '..');
const TINY = join(REPO, 'tests', 'fixtures', 'tiny-model');
const METRICS = ['mse_h_short', 'mse_h_long', 'foot_skate_cm_s', 'foot_skate_source_cm_s', 'uniform_scale_err', 'cycle_err', 'smoothness',
  'foot_penetration_cm', 'foot_penetration_max_cm', 'foot_below_floor_frac', 'contact_height_err_cm', 'knee_pop_deg', 'knee_pop_source_deg', 'knee_pop_ratio'];

/** The first n frames of a real file, as BVH text. */
function cut(name: string, n: number): string {
  const bvh = parseBvh(readData(name), { fileName: name });
  return writeBvh({ ...bvh, frameCount: n, values: bvh.values.slice(0, n * bvh.channelCount) });
}

let dir: string;
let report: EvaluateReport;

beforeAll(async () => {
  dir = mkdtempSync(join(tmpdir(), 'tdcn-eval-'));
  writeFileSync(join(dir, 'lafan1_walk.bvh'), cut('test.bvh', 160)); // 30 fps, cm, 22 joints
  writeFileSync(join(dir, 'cmu_walk.bvh'), cut('01_01.bvh', 300)); // 120 fps, CMU units, 31 joints
  writeFileSync(join(dir, 'broken.bvh'), 'HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0\n');
  report = await runEvaluate({ sources: dir, targets: ['child', 'sources'], model: TINY, plotClips: 1 });
});

afterAll(() => { if (dir) rmSync(dir, { recursive: true, force: true }); });

describe('evaluate on two short clips', () => {
  it('writes the documented schema', () => {
    expect(report.model?.name).toBe('tiny-fixture');
    expect(report.model?.untrained).toBe(true);
    expect(Object.keys(report.methods)).toEqual(['tdcn', 'copy', 'tdcn-clean', 'copy-clean', 'three', 'three-aligned']);
    for (const s of Object.values(report.methods)) {
      for (const k of METRICS) expect(k in s, k).toBe(true);
      for (const k of METRICS) expect(s[k as keyof typeof s] === null || Number.isFinite(s[k as keyof typeof s] as number), k).toBe(true);
    }
    expect(report.methods.tdcn.cycle_err).not.toBeNull();
    expect(report.methods.three.cycle_err).toBeNull();
    expect(report.sources.map((s) => s.file)).toEqual(['cmu_walk.bvh', 'lafan1_walk.bvh']);
    // targets: the child preset and the other clip's skeleton; each clip x (2 targets... minus its own) + 4 scales
    expect(report.targets.map((t) => t.name)).toEqual(['preset:child', 'skeleton:cmu_walk.bvh', 'skeleton:lafan1_walk.bvh']);
    for (const r of report.clips) {
      expect(typeof r.file).toBe('string');
      expect(r.frames).toBeGreaterThan(0);
      expect(r.fps).toBeGreaterThan(0);
      expect(typeof r.target).toBe('string');
      for (const k of METRICS) expect(k in r, k).toBe(true);
    }
    const rowsPer = (m: string) => report.clips.filter((r) => r.method === m).length;
    // per clip: 2 targets (the child and the other clip) + 4 uniform scales
    for (const m of ['tdcn', 'copy', 'tdcn-clean', 'copy-clean', 'three', 'three-aligned']) expect(rowsPer(m)).toBe(2 * (2 + 4));
    expect(report.clips.find((r) => r.file === 'cmu_walk.bvh')!.frames).toBe(300);
    expect(report.clips.find((r) => r.file === 'cmu_walk.bvh')!.fps).toBeCloseTo(120, 2); // the file says 0.008333 s
    expect(report.plots?.[0].root.tdcn.length).toBe(report.plots?.[0].frames);
  });

  it('the foot clean-up lowers the skate of copy and tdcn and keeps every foot above the target floor', () => {
    const m = report.methods;
    expect(m['copy-clean'].foot_skate_cm_s).toBeLessThan(m.copy.foot_skate_cm_s!);
    expect(m['tdcn-clean'].foot_skate_cm_s).toBeLessThan(m.tdcn.foot_skate_cm_s!);
    // (the tiny untrained model puts its character metres away from any floor: a leg cannot reach it)
    expect(m['copy-clean'].foot_penetration_max_cm!).toBeLessThan(0.01);
    expect(m['copy-clean'].foot_below_floor_frac_max).toBe(0);
    expect(m['tdcn-clean'].foot_penetration_cm!).toBeLessThan(m.tdcn.foot_penetration_cm!);
    expect(m['copy-clean'].mse_h_pose).toBeLessThan(0.5); // legs only
    expect(m['copy-clean'].cycle_err).toBeNull();
  });

  it('lists the broken file under skipped and goes on', () => {
    expect(report.skipped).toHaveLength(1);
    expect(report.skipped[0].file).toBe('broken.bvh');
    expect(report.skipped[0].reason).toMatch(/broken\.bvh/);
  });

  it('gives copy zero MSE_h against itself and exact uniform scaling and cycle', () => {
    const copy = report.clips.filter((r) => r.method === 'copy');
    for (const r of copy) {
      expect(r.mse_h_short).toBe(0);
      expect(r.mse_h_long).toBe(0);
      if (r.kind === 'uniform') expect(r.uniform_scale_err).toBeLessThan(1e-5);
      else expect(r.cycle_err).toBeLessThan(1e-5);
    }
    expect(report.methods.copy.uniform_scale_err).toBeLessThan(1e-5);
  });

  it('gives copy on a uniform scaling the source\'s own contact heights and knee angles', () => {
    for (const r of report.clips.filter((x) => x.method === 'copy' && x.kind === 'uniform')) {
      expect(Math.abs(r.contact_height_err_cm), `${r.file} ${r.target}`).toBeLessThan(1e-3);
      expect(r.knee_pop_ratio!, `${r.file} ${r.target}`).toBeCloseTo(1, 3);
      expect(r.foot_penetration_max_cm).toBeGreaterThanOrEqual(r.foot_penetration_cm);
    }
    for (const s of Object.values(report.methods)) {
      expect(s.foot_penetration_max_cm!).toBeGreaterThanOrEqual(s.foot_penetration_cm!);
      expect(s.foot_below_floor_frac_max!).toBeGreaterThanOrEqual(s.foot_below_floor_frac!);
      expect(s.knee_pop_ratio_max!).toBeGreaterThanOrEqual(s.knee_pop_ratio!);
    }
    expect(markdownTables(report)).toMatch(/\| copy \| [\d.e-]+ \/ [\d.e-]+ \|/);
  });

  it('runs the three.js peer: exact on uniform scales, equal to copy with the rest-pose correction', () => {
    for (const r of report.clips.filter((x) => x.method === 'three' && x.kind === 'uniform')) {
      expect(r.uniform_scale_err, `${r.file} ${r.target}`).toBeLessThan(1e-4);
    }
    for (const r of report.clips.filter((x) => x.method === 'three-aligned' && x.kind === 'target')) {
      expect(r.mse_h_long, `${r.file} ${r.target}`).toBeLessThan(0.01);
    }
    // Without the correction, world rotations copied between LAFAN1's and CMU's zero poses break the pose.
    const mismatch = report.clips.find((x) => x.method === 'three' && x.file === 'lafan1_walk.bvh' && x.target === 'preset:child')!;
    expect(mismatch.mse_h_long).toBeGreaterThan(1);
    // Same rest pose (CMU clip onto the CMU-based child preset): three.js equals copy.
    const same = report.clips.find((x) => x.method === 'three' && x.file === 'cmu_walk.bvh' && x.target === 'preset:child')!;
    expect(same.mse_h_long).toBeLessThan(0.01);
  });

  it('measures foot skate on the source contacts for every method alike', () => {
    for (const f of ['cmu_walk.bvh', 'lafan1_walk.bvh']) {
      const rows = report.clips.filter((r) => r.file === f && r.target === 'preset:child');
      expect(new Set(rows.map((r) => r.foot_skate_source_cm_s)).size).toBe(1);
      expect(rows[0].contact_frames).toBeGreaterThan(0);
    }
    expect(markdownTables(report)).toMatch(/\| three-aligned \| 4 \|/);
  });
});

describe('evaluation core', () => {
  it('per-joint MSE_h averages to MSE_h long; uniform exact equals copy', () => {
    const src = importBvh(cut('test.bvh', 90), { fileName: 'a.bvh' }).clip;
    const target = scaledSkeleton(src.skeleton, 1.25);
    const ctx = pairContext(src, target, { uniformScale: 1.25 });
    const exact = motionPositions(uniformExact(src, target, 1.25));
    const m = pairMetrics(ctx, exact);
    expect(m.uniform_scale_err).toBeLessThan(1e-6);
    expect(m.mse_h_long).toBeLessThan(1e-6);
    const child = presetRig('child').skeleton;
    const c2 = pairContext(src, child);
    const shifted = c2.refPositions.map((v, i) => v + (i % 3 === 0 ? 2 : 0) + (i % 66 === 14 * 3 + 1 ? 1 : 0));
    const pj = perJointMseH(shifted, c2.refPositions, c2.targetHeight);
    const mean = pj.reduce((a, b) => a + b, 0) / pj.length;
    expect(mean).toBeCloseTo(mseHLong(shifted, c2.refPositions, 22, c2.targetHeight), 6);
    expect(pj[14]).toBeCloseTo(1 / c2.targetHeight, 4); // only LeftShoulder moved (by 1 cm in y)
    expect(pj[0]).toBeCloseTo(0, 6); // the constant 2 cm x shift is removed by the alignment
    const pose = perJointPoseMseH(shifted, c2.refPositions, c2.targetHeight);
    expect(pose[14]).toBeCloseTo(1 / c2.targetHeight, 4);
    expect(pose.filter((_, j) => j !== 14).every((v) => Math.abs(v) < 1e-8)).toBe(true);
    // a root drifting sideways costs MSE_h but leaves the pose error at zero
    const F2 = c2.frames;
    const drift = c2.refPositions.map((v, i) => (i % 3 === 0 ? v + (10 * Math.floor(i / 66)) / F2 : v));
    expect(mseHLong(drift, c2.refPositions, 22, c2.targetHeight)).toBeGreaterThan(0.1);
    expect(Math.max(...perJointPoseMseH(drift, c2.refPositions, c2.targetHeight))).toBeLessThan(1e-8);
  });

  it('a sliding output foot has the speed it slides at', () => {
    const src = importBvh(cut('01_01.bvh', 240), { fileName: 'b.bvh' }).clip;
    const ctx = pairContext(src, src.skeleton);
    // output = the source with every joint sliding along x at 30 cm/s
    const F = ctx.frames, v = 30;
    const out = ctx.sourcePositions.map((p, i) => (i % 3 === 0 ? p + (v * Math.floor(i / 66)) / ctx.fps : p));
    const still = pairMetrics(ctx, ctx.sourcePositions);
    const slide = pairMetrics(ctx, out);
    expect(F).toBe(240);
    expect(still.contact_frames).toBeGreaterThan(0);
    // horizontal speed adds up to at most v where the source foot creeps; on a still source exactly v
    expect(Math.abs(slide.foot_skate_cm_s - v)).toBeLessThan(still.foot_skate_cm_s + 1e-6);
  });

  it('three.js peer: its bone matrices agree with the library FK of its own sampled rotations', () => {
    const text = cut('test.bvh', 60);
    const imp = importBvh(text, { fileName: 't.bvh' });
    const src = loadThreeSource(text, imp.rig, imp.scale, [imp.clip.rootPositions[0], imp.clip.rootPositions[1], imp.clip.rootPositions[2]]);
    const r = threeRetarget(src, presetRig('rigify'), { restAlign: true });
    expect(r.positions.length).toBe(60 * 66);
    expect(r.mappedJoints.length).toBeGreaterThanOrEqual(17);
    expect(r.mappedCheckCm).toBeLessThan(0.01);
  });
});

describe('results-json: the layout of docs/results', () => {
  it('writes rows and containers of scalars on one line each, as scripts/results_json.py does', () => {
    // the value and lines of tests/python/test_results_json.py (Python puts a space after ':' and ',' within a line)
    const value = {
      format: 'x', methods: { copy: { mse: 0, per_joint: { Hips: 0.5 } }, empty: {} },
      clips: [{ file: 'a.bvh', per_joint: [1, 2] }, { file: 'b.bvh', ok: true }], scales: [0.5, 1.5],
    };
    const text = [
      '{', ' "format": "x",', ' "methods": {', '  "copy": {', '   "mse": 0,', '   "per_joint": {"Hips":0.5}', '  },',
      '  "empty": {}', ' },', ' "clips": [', '  {"file":"a.bvh","per_joint":[1,2]},', '  {"file":"b.bvh","ok":true}', ' ],',
      ' "scales": [0.5,1.5]', '}',
    ].join('\n');
    expect(resultsJson(value)).toBe(text);
    expect(JSON.parse(resultsJson(value))).toEqual(value);
    expect(resultsJson({ a: undefined, b: [undefined, { c: 1 }] })).toBe('{\n "b": [\n  null,\n  {"c":1}\n ]\n}'); // as JSON.stringify
  });
});

describe('npm run evaluate (command line)', () => {
  it('runs on a folder, prints the tables and writes report.json', () => {
    const out = join(dir, 'report.json');
    const r = spawnSync(process.execPath, [join(REPO, 'node_modules', 'tsx', 'dist', 'cli.mjs'), join(REPO, 'tools', 'eval', 'evaluate.ts'),
      '--sources', dir, '--methods', 'copy,three', '--targets', 'child', '--no-cycle', '--no-uniform', '--out', out, '--quiet'], {
      encoding: 'utf8', cwd: REPO, timeout: 60_000,
    });
    expect(r.status, r.stderr).toBe(0);
    expect(r.stdout).toMatch(/\| copy \| 2 \| 0 \| 0 \|/);
    expect(r.stdout).toMatch(/broken\.bvh/);
    const text = readFileSync(out, 'utf8');
    const json = JSON.parse(text);
    expect(json.model).toBeNull();
    expect(Object.keys(json.methods)).toEqual(['copy', 'three']);
    expect(json.clips).toHaveLength(4);
    // one line per row, without the rows' per-joint lists (their means are in methods)
    expect(text.split('\n').filter((l) => l.startsWith('  {"file":')).length).toBe(4 + json.skipped.length + json.sources.length);
    expect(json.clips[0].per_joint_mse_h).toBeUndefined();
    expect(Object.keys(json.methods.copy.per_joint_mse_h)).toHaveLength(22);
    expect(json.skipped[0].file).toBe('broken.bvh');
    const bad = spawnSync(process.execPath, [join(REPO, 'node_modules', 'tsx', 'dist', 'cli.mjs'), join(REPO, 'tools', 'eval', 'evaluate.ts'), '--methods', 'nope', '--sources', dir], { encoding: 'utf8', cwd: REPO });
    expect(bad.status).toBe(2);
    expect(bad.stderr).toMatch(/unknown method/);
  });
});

describe('the three.js peer is honest (issue 9, section 5)', () => {
  /** A moving synthetic clip of one naming family (tests/helpers/rigs.ts). */
  const familyClip = (i: number, frames = 40) => rigBvh(humanoid(RIG_FAMILIES[i].rig, RIG_FAMILIES[i].side), frames,
    (f, c) => (c < 3 ? (c === 1 ? 90 : 0) + f : 30 * Math.sin(f / 5 + c)));
  const threeOf = (text: string) => {
    const imp = importBvh(text, { fileName: 'x.bvh' });
    return { imp, src: loadThreeSource(text, imp.rig, imp.scale, [imp.clip.rootPositions[0], imp.clip.rootPositions[1], imp.clip.rootPositions[2]]) };
  };

  it('maps names three.js cannot bind (mixamorig:, spaces, dots): no warning, and onto its own rig it is the source', () => {
    for (const i of RIG_FAMILIES.keys()) {
      const text = familyClip(i);
      const { imp, src } = threeOf(text);
      const warn = console.warn;
      let warnings = 0;
      console.warn = () => { warnings++; };
      try {
        const own = threeRetarget(src, imp.rig);
        const want = motionPositions(imp.clip);
        let worst = 0;
        for (let k = 0; k < want.length; k++) worst = Math.max(worst, Math.abs(own.positions[k] - want[k]));
        expect(worst, RIG_FAMILIES[i].name).toBeLessThan(1e-3);
        expect(own.mappedJoints.length, RIG_FAMILIES[i].name).toBeGreaterThanOrEqual(17);
        threeRetarget(src, presetRig('child'), { restAlign: true });
      } finally {
        console.warn = warn;
      }
      expect(warnings, RIG_FAMILIES[i].name).toBe(0);
    }
  });

  it('a run during which three.js warns, or whose output stands still, throws with the reason', () => {
    const { src } = threeOf(familyClip(0));
    const tracks = src.clip.tracks;
    // One track for a bone three cannot find: the run warns.
    src.clip.tracks = [...tracks, tracks[3].clone()];
    src.clip.tracks.at(-1)!.name = 'NoSuchBone.quaternion';
    expect(() => threeRetarget(src, presetRig('child'))).toThrow(/three\.js printed \d+ warnings? \(first: .*No target node found/);
    // Every track on a missing bone: nothing moves either (the source does).
    src.clip.tracks = tracks.map((t, k) => { const c = t.clone(); c.name = `Missing${k}.${t.name.split('.').at(-1)}`; return c; });
    expect(() => threeRetarget(src, presetRig('child'))).toThrow(/does not move \(the source does\)/);
  });

  it('npm run evaluate: three.js runs on a mixamorig: clip count; a clip three.js warns on goes to skipped with the reason', async () => {
    const d = mkdtempSync(join(tmpdir(), 'tdcn-eval-three-'));
    try {
      writeFileSync(join(d, 'mixamo.bvh'), familyClip(0, 60));
      // Lower-case channel names: the library reads them, three.js' BVHLoader warns "Invalid channel type".
      writeFileSync(join(d, 'lowercase.bvh'), familyClip(3, 60).replace(/Zrotation Xrotation Yrotation/g, 'zrotation xrotation yrotation'));
      const rep = await runEvaluate({ sources: d, targets: ['child'], methods: ['copy', 'three', 'three-aligned'], cycle: false, uniform: false, log: () => {} });
      const threeRows = rep.clips.filter((r) => r.method === 'three');
      expect(threeRows.map((r) => r.file)).toEqual(['mixamo.bvh']);
      // It moves: with the rest-pose correction it is the copy (a still output would be far from it).
      const aligned = rep.clips.find((r) => r.method === 'three-aligned' && r.file === 'mixamo.bvh')!;
      expect(aligned.mse_h_long).toBeLessThan(1e-3);
      const skipped = rep.skipped.filter((s) => s.method === 'three' || s.method === 'three-aligned');
      expect(skipped).toHaveLength(2);
      expect(skipped[0]).toMatchObject({ file: 'lowercase.bvh', target: 'preset:child' });
      expect(skipped[0].reason).toMatch(/BVHLoader.*Invalid channel type/);
      expect(rep.methods.three.pairs).toBe(1);
    } finally {
      rmSync(d, { recursive: true, force: true });
    }
  });
});
