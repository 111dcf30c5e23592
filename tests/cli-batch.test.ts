/**
 * `tdcn-retarget batch` on a folder: every motion file retargeted on worker threads, outputs equal to the
 * single-file command's, a bad file listed and never stopping the batch, a rerun that skips complete outputs;
 * and `canonical --out-dir` (the machinery `python -m training prepare` uses).
 */
import { describe, expect, it } from 'vitest';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, statSync, utimesSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { cliSpawn } from './helpers/cli.js';
import { humanoid, rigBvh } from './helpers/rigs.js';
import { outputPaths } from '../src/cli/batch.js';

const NAMES = { hips: 'Hips', spine: ['Spine', 'Spine1', 'Spine2'], neck: ['Neck'], head: 'Head', upLeg: '{S}UpLeg', leg: '{S}Leg',
  foot: '{S}Foot', toe: '{S}ToeBase', shoulder: '{S}Shoulder', arm: '{S}Arm', foreArm: '{S}ForeArm', hand: '{S}Hand' };
const clip = (frames: number, k: number) => rigBvh(humanoid(NAMES, { L: 'Left', R: 'Right' }), frames, (f, c) => (c === 1 ? 95 : c < 3 ? f * k : ((f + c) * k) % 11));

function folder(): string {
  const dir = mkdtempSync(join(tmpdir(), 'tdcn-batch-'));
  mkdirSync(join(dir, 'src', 'sub'), { recursive: true });
  writeFileSync(join(dir, 'src', 'a.bvh'), clip(40, 1));
  writeFileSync(join(dir, 'src', 'sub', 'b.bvh'), clip(90, 2));
  writeFileSync(join(dir, 'src', 'c.bvh'), clip(20, 3));
  writeFileSync(join(dir, 'src', 'broken.bvh'), 'HIERARCHY\nROOT Hips\n{\n');
  writeFileSync(join(dir, 'src', 'notes.txt'), 'not a motion file, not listed');
  return dir;
}

describe('tdcn-retarget batch', () => {
  it('retargets every file on two workers as `retarget` does, lists the bad one, and a rerun skips what is done', () => {
    const dir = folder();
    const out = join(dir, 'out');
    const r = cliSpawn(['batch', join(dir, 'src'), '--target', 'child', '-o', out, '--method', 'copy', '--jobs', '2']);
    expect(r.code, r.stderr).toBe(1); // one file failed
    expect(r.stderr).toMatch(/4 motion files under .*; 4 to retarget onto child \(copy\) with 2 worker\(s\)/);
    expect(r.stderr).toMatch(/batch: 3 written, 0 already done, 1 failed; 150 frames/);
    expect(r.stderr).toMatch(/failed \(1\):\n {2}.*broken\.bvh: .*broken\.bvh:\d+/);
    for (const rel of ['a.bvh', 'sub/b.bvh', 'c.bvh']) {
      const single = join(dir, `single-${rel.replace('/', '-')}`);
      const one = cliSpawn(['retarget', join(dir, 'src', rel), '--target', 'child', '-o', single, '--method', 'copy', '-q']);
      expect(one.code, one.stderr).toBe(0);
      expect(readFileSync(join(out, rel), 'utf8')).toBe(readFileSync(single, 'utf8'));
    }
    expect(existsSync(join(out, 'broken.bvh'))).toBe(false);
    // A rerun: the three complete outputs are skipped, the broken file is tried again.
    const again = cliSpawn(['batch', join(dir, 'src'), '--target', 'child', '-o', out, '--method', 'copy', '--jobs', '2']);
    expect(again.stderr).toMatch(/3 already done \(--force redoes them\); 1 to retarget/);
    // A source newer than its output is redone.
    const later = Date.now() / 1000 + 60;
    utimesSync(join(dir, 'src', 'c.bvh'), later, later);
    const third = cliSpawn(['batch', join(dir, 'src'), '--target', 'child', '-o', out, '--method', 'copy', '--jobs', '1']);
    expect(third.stderr).toMatch(/2 already done .*; 2 to retarget/);
    expect(statSync(join(out, 'c.bvh')).mtimeMs).toBeGreaterThan(statSync(join(out, 'a.bvh')).mtimeMs);
  }, 120_000);

  it('runs the network on each worker with the same result as `retarget`', () => {
    const dir = folder();
    const out = join(dir, 'out');
    const r = cliSpawn(['batch', join(dir, 'src'), '--target', 'long-legs', '-o', out, '--jobs', '2', '--clean-feet', '-q']);
    expect(r.stderr).toMatch(/batch: 3 written, 0 already done, 1 failed/);
    const single = join(dir, 'single.bvh');
    expect(cliSpawn(['retarget', join(dir, 'src', 'sub', 'b.bvh'), '--target', 'long-legs', '-o', single, '--clean-feet', '-q']).code).toBe(0);
    expect(readFileSync(join(out, 'sub', 'b.bvh'), 'utf8')).toBe(readFileSync(single, 'utf8'));
  }, 120_000);

  it('refuses bad usage with one line', () => {
    const dir = folder();
    expect(cliSpawn(['batch', join(dir, 'src', 'a.bvh'), '--target', 'child', '-o', join(dir, 'o')]).stderr).toMatch(/is not a folder/);
    expect(cliSpawn(['batch', join(dir, 'src'), '--target', 'giant', '-o', join(dir, 'o')]).stderr).toMatch(/--target 'giant': no such preset or file/);
    expect(cliSpawn(['batch', join(dir, 'src'), '--target', 'child', '-o', join(dir, 'o'), '--format', 'glb']).stderr).toMatch(/--format glb needs a character target/);
    expect(cliSpawn(['batch', join(dir, 'src'), '--target', 'child', '-o', join(dir, 'o'), '--jobs', '0']).stderr).toMatch(/--jobs must be a positive integer/);
  }, 60_000);

  it('names outputs by the sources\' paths, keeping the extension where two would meet', () => {
    expect(outputPaths(['/s/a.bvh', '/s/x/b.fbx', '/s/w.bvh', '/s/w.fbx'], '/s', '/o', 'bvh'))
      .toEqual(['/o/a.bvh', '/o/x/b.bvh', '/o/w.bvh.bvh', '/o/w.fbx.bvh']);
  });
});

describe('tdcn-retarget canonical --out-dir', () => {
  it('writes the canonical clip file of every source, a JSON line each, the same as one file at a time', () => {
    const dir = folder();
    const files = ['a.bvh', 'c.bvh', 'broken.bvh'].map((f) => join(dir, 'src', f));
    const r = cliSpawn(['canonical', ...files, '--out-dir', join(dir, 'canon'), '--jobs', '2']);
    expect(r.code).toBe(1);
    const lines = r.stdout.trim().split('\n').map((l) => JSON.parse(l));
    expect(lines.map((l) => [l.file.split('/').pop(), l.ok]).sort()).toEqual([['a.bvh', true], ['broken.bvh', false], ['c.bvh', true]]);
    expect(lines.find((l) => !l.ok).error).toMatch(/broken\.bvh/);
    const single = join(dir, 'a.json');
    expect(cliSpawn(['canonical', files[0], '--out', single]).code).toBe(0);
    expect(readFileSync(join(dir, 'canon', 'a.json'), 'utf8')).toBe(readFileSync(single, 'utf8'));
  }, 60_000);
});
