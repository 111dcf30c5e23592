/**
 * A 1,000,000-frame clip (a real file on disk, 138 MB) through `inspect` and `retarget --method copy`: refused
 * at once at its `Frames:` line with the limit named, in bounded memory (the process never grows past the
 * file's bytes and text), rather than failing after minutes and gigabytes.
 */
import { describe, expect, it } from 'vitest';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, openSync, writeSync, closeSync, statSync, truncateSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { humanoid, rigBvh } from './helpers/rigs.js';
import { ROOT } from './helpers/cli.js';

const FRAMES = 1_000_000;
const NAMES = { hips: 'Hips', spine: ['Spine', 'Spine1', 'Spine2'], neck: ['Neck'], head: 'Head', upLeg: '{S}UpLeg', leg: '{S}Leg',
  foot: '{S}Foot', toe: '{S}ToeBase', shoulder: '{S}Shoulder', arm: '{S}Arm', foreArm: '{S}ForeArm', hand: '{S}Hand' };

/** Write the 22-joint humanoid with `frames` identical frame lines, in 64 MB chunks. */
function writeLongClip(path: string, frames: number): void {
  const one = rigBvh(humanoid(NAMES, { L: 'Left', R: 'Right' }), 1);
  const at = one.indexOf('Frames: 1');
  const head = one.slice(0, at) + `Frames: ${frames}\n` + one.slice(at + 'Frames: 1\n'.length).split('\n')[0] + '\n';
  const row = one.trimEnd().split('\n').pop()! + '\n';
  const fd = openSync(path, 'w');
  writeSync(fd, head);
  const chunkRows = Math.floor((64 << 20) / row.length);
  const chunk = Buffer.from(row.repeat(chunkRows));
  for (let left = frames; left > 0; left -= chunkRows) writeSync(fd, chunk, 0, Math.min(left, chunkRows) * row.length);
  closeSync(fd);
}

/** Run the CLI's main in a child process; returns its exit code, stderr, wall time and peak RSS (MB). */
function run(args: string[]) {
  const script = `const m = await import(${JSON.stringify(join(ROOT, 'src/cli/main.ts'))});
    const code = await m.main(${JSON.stringify(args)});
    process.stderr.write('maxrss ' + process.resourceUsage().maxRSS + '\\n');
    process.exit(code);`;
  const t0 = performance.now();
  const r = spawnSync(process.execPath, ['--import', 'tsx', '--input-type=module', '-e', script], { encoding: 'utf8', cwd: ROOT });
  const ms = performance.now() - t0;
  const rss = Number(/maxrss (\d+)/.exec(r.stderr)?.[1] ?? NaN) / 1024;
  return { code: r.status, stderr: r.stderr.replace(/maxrss \d+\n/, ''), ms, rssMB: rss };
}

describe('a 1,000,000-frame clip through the CLI', () => {
  it('inspect and retarget --method copy refuse it at once, naming the limit, in bounded memory', () => {
    const dir = mkdtempSync(join(tmpdir(), 'tdcn-long-'));
    const file = join(dir, 'long.bvh'), out = join(dir, 'out.bvh');
    writeLongClip(file, FRAMES);
    const bytesMB = statSync(file).size / 2 ** 20;
    expect(bytesMB).toBeGreaterThan(100);
    for (const args of [['inspect', file], ['retarget', file, '--target', 'long-legs', '-o', out, '--method', 'copy']]) {
      const r = run(args);
      console.log(`${args[0]} on ${FRAMES} frames (${bytesMB.toFixed(0)} MiB): exit ${r.code} in ${r.ms.toFixed(0)} ms, peak RSS ${r.rssMB.toFixed(0)} MB`);
      expect(r.code).toBe(1);
      expect(r.stderr.trim().split('\n')).toHaveLength(1);
      expect(r.stderr).toMatch(/long\.bvh:\d+: "Frames: 1000000" is above the limit of 300000 frames per clip; split the clip/);
      // Bounded: the bytes and the text of the file (about 2 x 138 MB) plus the runtime, never the frames' values.
      expect(r.rssMB).toBeLessThan(2.5 * bytesMB + 300);
      // "At once": a bound against a hang, far below the minutes a full read took.
      expect(r.ms).toBeLessThan(30_000);
    }
    expect(existsSync(out)).toBe(false);
  });
});

describe('a character file above the limit', () => {
  it('retarget onto it is refused at once, naming the file and the 512 MiB limit, before anything is read', () => {
    const dir = mkdtempSync(join(tmpdir(), 'tdcn-bigchar-'));
    const glb = join(dir, 'huge.glb'), out = join(dir, 'out.bvh');
    closeSync(openSync(glb, 'w'));
    truncateSync(glb, 600 * 2 ** 20); // sparse: no disk used, but fstat says 600 MiB
    const r = run(['retarget', join(ROOT, '.cache', 'data', 'test.bvh'), '--target', glb, '-o', out, '--method', 'copy']);
    expect(r.code).toBe(1);
    expect(r.stderr).toMatch(/huge\.glb: the file is 600 MiB, above the limit of 512 MiB for a character file/);
    expect(r.rssMB).toBeLessThan(400); // the 600 MiB were never allocated
    expect(existsSync(out)).toBe(false);
  });
});
