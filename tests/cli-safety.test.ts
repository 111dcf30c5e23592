/**
 * Nothing the user has is lost and nothing is silently wrong, through the command line: OUT equal to the source
 * or target (refused unless --force), a missing output folder (refused before any work), an interrupted write
 * (a file-size limit in a child shell: the existing OUT survives), a result that is not finite (refused, nothing
 * written); the reader's warnings and the units choice printed; --map/--target-map and --units/--target-units.
 */
import { describe, expect, it } from 'vitest';
import { createHash } from 'node:crypto';
import { copyFileSync, existsSync, mkdtempSync, readdirSync, readFileSync, symlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { importBvh, parseBvh } from '../src/index.js';
import { cliMain, cliSpawn, ROOT } from './helpers/cli.js';
import { dataFile } from './helpers/data.js';

const SAMPLE = join(ROOT, 'public/samples/cmu_01_01_jumps.bvh');
const sha = (p: string) => createHash('sha256').update(readFileSync(p)).digest('hex');
const tmp = () => mkdtempSync(join(tmpdir(), 'tdcn-safety-'));

/** The sample with its MOTION block edited by `edit(frameLines)`; `header` edits the `Frames:` line. */
function sampleWith(edit: (lines: string[]) => string[], frames?: (n: number) => number): string {
  const text = readFileSync(SAMPLE, 'utf8');
  const [head, motion] = text.split(/MOTION\r?\n/);
  const lines = motion.trim().split(/\r?\n/);
  const rows = edit(lines.slice(2));
  const n = frames ? frames(rows.length) : rows.length;
  return `${head}MOTION\nFrames: ${n}\n${lines[1]}\n${rows.join('\n')}\n`;
}

describe('retarget never replaces the files it reads', () => {
  it('refuses OUT equal to the source (any spelling, a symlink) or the target, unless --force', async () => {
    const dir = tmp();
    const src = join(dir, 'walk.bvh'), tgt = join(dir, 'rig.bvh');
    copyFileSync(SAMPLE, src);
    copyFileSync(dataFile('test.bvh'), tgt);
    symlinkSync(src, join(dir, 'link.bvh'));
    const before = [sha(src), sha(tgt)];
    for (const [out, what] of [[src, 'source'], [join(dir, '.', '..', 'tdcn', '..', dir.split('/').pop()!, 'walk.bvh'), 'source'],
      [join(dir, 'link.bvh'), 'source'], [tgt, 'target']] as const) {
      const r = await cliMain('retarget', src, '--target', tgt, '-o', out, '--method', 'copy');
      expect(r.code, r.stderr).toBe(1);
      expect(r.stderr).toMatch(new RegExp(`is the ${what} file; writing would replace it.*--force`));
      expect(r.stderr.trim().split('\n')).toHaveLength(1);
    }
    expect([sha(src), sha(tgt)]).toEqual(before);
    const forced = await cliMain('retarget', src, '--target', tgt, '-o', src, '--method', 'copy', '--force', '-q');
    expect(forced.code, forced.stderr).toBe(0);
    expect(sha(src)).not.toBe(before[0]);
    expect(parseBvh(readFileSync(src, 'utf8')).joints[0].name).toBe(parseBvh(readFileSync(tgt, 'utf8')).joints[0].name);
  });

  it('checks the output folder before any work (no inference runs)', async () => {
    const dir = tmp();
    const r = await cliMain('retarget', SAMPLE, '--target', 'long-legs', '-o', join(dir, 'missing', 'out.bvh'));
    expect(r.code).toBe(1);
    expect(r.stderr).toMatch(/missing\/out\.bvh: the folder .*missing does not exist; create it first/);
    expect(r.stderr).not.toMatch(/inference|units/);
    const intoFile = await cliMain('retarget', SAMPLE, '--target', 'long-legs', '-o', join(SAMPLE, 'out.bvh'));
    expect(intoFile.code).toBe(1);
    expect(intoFile.stderr).toMatch(/is not a folder/);
    const isDir = await cliMain('retarget', SAMPLE, '--target', 'long-legs', '-o', dir);
    expect(isDir.code).toBe(1);
    expect(isDir.stderr).toMatch(/is a folder; give a file name/);
  });

  it('an interrupted write (file-size limit in a child shell) leaves the existing OUT as it was', () => {
    const dir = tmp();
    const out = join(dir, 'out.bvh');
    writeFileSync(out, 'my earlier result\n');
    // ulimit -f counts 1024-byte blocks: the 0.5 MB output cannot be written in 16 KiB.
    const r = cliSpawn(['retarget', SAMPLE, '--target', 'long-legs', '-o', out, '--method', 'copy'], { shellPrefix: 'ulimit -f 16' });
    expect(r.code).toBe(1);
    expect(r.stderr).toMatch(/out\.bvh: could not write \(EFBIG\); the file was left as it was/);
    expect(r.stderr).not.toMatch(/\n\s+at /);
    expect(readFileSync(out, 'utf8')).toBe('my earlier result\n');
    expect(readdirSync(dir)).toEqual(['out.bvh']); // no temporary file left behind
    // Without the limit the same command replaces it.
    const ok = cliSpawn(['retarget', SAMPLE, '--target', 'long-legs', '-o', out, '--method', 'copy']);
    expect(ok.code, ok.stderr).toBe(0);
    expect(parseBvh(readFileSync(out, 'utf8')).frameCount).toBe(600);
    expect(readdirSync(dir)).toEqual(['out.bvh']);
  });

  it('a result that is not finite is refused, naming the file and the joint; nothing is written', async () => {
    const dir = tmp();
    const src = join(dir, 'high.bvh'), out = join(dir, 'out.bvh');
    // Root height 5e37 CMU units: finite as float32 cm (2.8e38), infinite once scaled onto the taller preset.
    writeFileSync(src, sampleWith((rows) => rows.map((l) => { const v = l.split(/\s+/); v[1] = '5e37'; return v.join(' '); })));
    const r = await cliMain('retarget', src, '--target', 'long-legs', '-o', out, '--method', 'copy', '-q');
    expect(r.code).toBe(1);
    expect(r.stderr).toMatch(/out\.bvh: the result is not finite at joint "Hips", frame 1 \(Yposition = Infinity\).*nothing was written/);
    expect(existsSync(out)).toBe(false);
  });
});

describe('what the reader tolerated, and the units it chose, are shown', () => {
  it('frame lines beyond "Frames:": warned by retarget and inspect, listed in inspect --json', async () => {
    const dir = tmp();
    const src = join(dir, 'short-header.bvh');
    writeFileSync(src, sampleWith((rows) => rows, (n) => n - 10));
    const warning = /short-header\.bvh: 10 frame line\(s\) after the 590 declared by "Frames:" were ignored/;
    const r = await cliMain('retarget', src, '--target', 'long-legs', '-o', join(dir, 'out.bvh'), '--method', 'copy');
    expect(r.code, r.stderr).toBe(0);
    expect(r.stderr).toMatch(new RegExp('warning: \\S*' + warning.source));
    const text = await cliMain('inspect', src);
    expect(text.stdout).toMatch(warning);
    const json = JSON.parse((await cliMain('inspect', src, '--json')).stdout);
    expect(json.warnings).toHaveLength(1);
    expect(json.warnings[0]).toMatch(warning);
    expect(JSON.parse((await cliMain('inspect', SAMPLE, '--json')).stdout).warnings).toEqual([]);
  });

  it('prints the units of the source and a file target, detected or given; inspect --json reports them', async () => {
    const dir = tmp();
    const r = await cliMain('retarget', SAMPLE, '--target', dataFile('test.bvh'), '-o', join(dir, 'a.bvh'), '--method', 'copy');
    expect(r.code, r.stderr).toBe(0);
    expect(r.stderr).toMatch(/cmu_01_01_jumps\.bvh: units cmu \(detected from the rig's size, --units to change\), height 13\d(\.\d)? cm/);
    expect(r.stderr).toMatch(/test\.bvh: units cm \(detected from the rig's size, --target-units to change\), height 1\d\d(\.\d)? cm/);
    const j = JSON.parse((await cliMain('inspect', SAMPLE, '--json')).stdout);
    expect(j.units).toBe('cmu');
    expect(j.unitsDetected).toBe(true);
    expect(j.unitsReason).toMatch(/as cmu that is 1\d\d cm/);
    const given = JSON.parse((await cliMain('inspect', SAMPLE, '--json', '--units', 'inch')).stdout);
    expect([given.units, given.unitsDetected, given.unitsReason]).toEqual(['inch', false, 'given']);
    expect(given.scale).toBeCloseTo(2.54, 6);
  });
});

describe('retarget --units/--target-units and --map/--target-map', () => {
  it('--target-units reads the target in the given units: the written rig keeps the file lengths, the motion is scaled', async () => {
    const dir = tmp();
    const asCm = join(dir, 'cm.bvh'), asInch = join(dir, 'inch.bvh');
    for (const [out, extra] of [[asCm, []], [asInch, ['--target-units', 'inch']]] as const) {
      const r = await cliMain('retarget', SAMPLE, '--target', dataFile('test.bvh'), '-o', out, '--method', 'copy', ...extra);
      expect(r.code, r.stderr).toBe(0);
      if (extra.length) expect(r.stderr).toMatch(/test\.bvh: units inch \(given\)/);
    }
    // The target read in inches is 2.54x taller, so the copy's root moves 2.54x as far in cm, which is the same
    // number of file units: in the written (inch) file the root's path from frame 0 and its height equal the cm
    // file's, to rounding; the rig (OFFSETs, file units) is the same file.
    const a = parseBvh(readFileSync(asCm, 'utf8')), b = parseBvh(readFileSync(asInch, 'utf8'));
    expect(b.joints.map((x) => x.offset)).toEqual(a.joints.map((x) => x.offset));
    const F = a.frameCount, C = a.channelCount;
    const rootPath = (x: typeof a, f: number, k: number) => x.values[f * C + k] - (k === 1 ? 0 : x.values[k]);
    let worst = 0, moved = 0;
    for (let f = 0; f < F; f += 37) {
      for (let k = 0; k < 3; k++) {
        worst = Math.max(worst, Math.abs(rootPath(a, f, k) - rootPath(b, f, k)));
        moved = Math.max(moved, Math.abs(rootPath(a, f, k)));
      }
    }
    expect(moved).toBeGreaterThan(10);
    expect(worst).toBeLessThan(1e-3);
    // --units on the source: read as cm (wrongly), the hip-height ratio, so the root path, changes by 1/5.64.
    const wrong = join(dir, 'src-cm.bvh');
    const r = await cliMain('retarget', SAMPLE, '--target', dataFile('test.bvh'), '-o', wrong, '--method', 'copy', '--units', 'cm');
    expect(r.code, r.stderr).toBe(0);
    expect(r.stderr).toMatch(/cmu_01_01_jumps\.bvh: units cm \(given\)/);
    const c = parseBvh(readFileSync(wrong, 'utf8'));
    // The hip-height ratio is unit-free, so the path from frame 0 is the same; the first frame's horizontal
    // position is the source's own (in cm), so it follows the source units: 1/5.64 of the detected reading.
    expect(rootPath(c, F - 1, 0)).toBeCloseTo(rootPath(a, F - 1, 0), 2);
    expect(c.values[0] * (2.54 / 0.45)).toBeCloseTo(a.values[0], 1);
  });

  it('--map and --target-map reach the source and the target mapping; a bad joint names its file', async () => {
    const dir = tmp();
    const plain = join(dir, 'plain.bvh'), mapped = join(dir, 'mapped.bvh');
    expect((await cliMain('retarget', SAMPLE, '--target', dataFile('test.bvh'), '-o', plain, '--method', 'copy', '-q')).code).toBe(0);
    const r = await cliMain('retarget', SAMPLE, '--target', dataFile('test.bvh'), '-o', mapped, '--method', 'copy', '-q',
      '--map', 'Head=', '--target-map', 'LeftToeBase=');
    expect(r.code, r.stderr).toBe(0);
    // Head virtual in the source: the target's head no longer follows the source head's own rotation.
    const head = (p: string) => {
      const imp = importBvh(readFileSync(p, 'utf8'));
      const h = imp.clip.skeleton.names.indexOf('Head');
      return Array.from(imp.clip.rotations.subarray((100 * 22 + h) * 4, (100 * 22 + h) * 4 + 4));
    };
    expect(head(mapped)).not.toEqual(head(plain));
    const badSrc = await cliMain('retarget', SAMPLE, '--target', 'long-legs', '-o', join(dir, 'x.bvh'), '--map', 'Head=NoSuchJoint');
    expect(badSrc.code).toBe(1);
    expect(badSrc.stderr).toMatch(/cmu_01_01_jumps\.bvh: mapping override: file joint 'NoSuchJoint' for Head not found/);
    const badTgt = await cliMain('retarget', SAMPLE, '--target', dataFile('test.bvh'), '-o', join(dir, 'x.bvh'), '--target-map', 'Head=Nope');
    expect(badTgt.code).toBe(1);
    expect(badTgt.stderr).toMatch(/test\.bvh: mapping override: file joint 'Nope' for Head not found/);
    const onPreset = await cliMain('retarget', SAMPLE, '--target', 'child', '-o', join(dir, 'x.bvh'), '--target-units', 'cm');
    expect(onPreset.code).toBe(2);
    expect(onPreset.stderr).toMatch(/--target-units and --target-map apply to a \.bvh target/);
  });
});
