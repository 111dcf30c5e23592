/**
 * `tdcn-retarget stream`: a BVH fed through a pipe line by line, with pauses, gives the target's BVH as it goes;
 * once flushed it equals `retarget` of the whole clip (exact lookahead), and bad frame lines are reported and held.
 */
import { spawn, spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { importBvh, motionPositions } from '../src/index.js';
import { dataFile } from './helpers/data.js';

const ROOT = join(import.meta.dirname, '..');
const CLI = ['--import', 'tsx', join(ROOT, 'src/cli/main.ts')];
const tmp = mkdtempSync(join(tmpdir(), 'tdcn-stream-'));

/** Header lines and `n` frame lines of LAFAN1 test.bvh from frame `from`, with Frame Time 1/30 exactly (the model's rate). */
function source(n: number, from: number, frames = n): { header: string[]; lines: string[] } {
  const t = readFileSync(dataFile('test.bvh'), 'utf8').split(/\r?\n/);
  const ft = t.findIndex((l) => l.startsWith('Frame Time'));
  const header = t.slice(0, ft + 1).map((l) => (l.startsWith('Frames:') ? `Frames: ${frames}` : l.startsWith('Frame Time') ? 'Frame Time: 0.03333333333333333' : l));
  return { header, lines: t.slice(ft + 1).filter((l) => l.trim()).slice(from, from + n) };
}

function retargetFile(text: string, name: string, extra: string[] = []): string {
  const src = join(tmp, `${name}.bvh`), out = join(tmp, `${name}-out.bvh`);
  writeFileSync(src, text);
  const r = spawnSync(process.execPath, [...CLI, 'retarget', src, '--target', 'child', '-o', out, '-q', ...extra], { encoding: 'utf8', cwd: ROOT });
  expect(r.status, r.stderr).toBe(0);
  return readFileSync(out, 'utf8');
}

/** Run `stream` with the lines written one at a time, pausing `pauseMs` every `every` lines; records when output came. */
async function streamSlowly(args: string[], header: string[], frames: string[], latency: number, every = 5, pauseMs = 15): Promise<{ out: string; err: string; status: number | null; linesOutBeforeEnd: number }> {
  const child = spawn(process.execPath, [...CLI, 'stream', ...args], { cwd: ROOT, stdio: ['pipe', 'pipe', 'pipe'] });
  let out = '', err = '';
  child.stdout.setEncoding('utf8').on('data', (d: string) => { out += d; });
  child.stderr.setEncoding('utf8').on('data', (d: string) => { err += d; });
  const done = new Promise<number | null>((res) => child.on('close', res));
  const lines = [...header, ...frames];
  for (let i = 0; i < lines.length; i++) {
    child.stdin.write(lines[i] + '\n');
    if (i % every === every - 1) await new Promise((r) => setTimeout(r, pauseMs));
  }
  // before the input ends, the frames whose lookahead has arrived are out: wait for them (slow shared CPU)
  const t0 = Date.now();
  const frameLines = () => out.split('\n').length - out.split('\n').findIndex((l) => l.startsWith('Frame Time')) - 2;
  while (Date.now() - t0 < 60_000 && !out.includes('Frame Time')) await new Promise((r) => setTimeout(r, 50));
  const want = frames.length - latency;
  while (Date.now() - t0 < 60_000 && frameLines() < want) await new Promise((r) => setTimeout(r, 50));
  const linesOutBeforeEnd = frameLines();
  child.stdin.end();
  const status = await done;
  return { out, err, status, linesOutBeforeEnd };
}

/** Max world joint position difference (cm) between two BVH texts, read as canonical clips. */
function positionDiff(a: string, b: string): number {
  const pa = motionPositions(importBvh(a).clip), pb = motionPositions(importBvh(b).clip);
  expect(pa.length).toBe(pb.length);
  let d = 0;
  for (let i = 0; i < pa.length; i++) d = Math.max(d, Math.abs(pa[i] - pb[i]));
  return d;
}

describe('tdcn-retarget stream', () => {
  it('a pipe written slowly: the header and frames come out as the input arrives; flushed, it equals retarget', async () => {
    const { header, lines } = source(150, 300);
    const batch = retargetFile([...header, ...lines].join('\n') + '\n', 'whole');
    const r = await streamSlowly(['--target', 'child'], header, lines, 40);
    expect(r.status, r.err).toBe(0);
    expect(r.linesOutBeforeEnd).toBe(150 - 40); // all but the latency, before the end of input
    expect(r.err).toMatch(/tdcn, latency 40 frames, step engine, target preset:child/);
    const ho = batch.split('\n'), so = r.out.split('\n');
    const hEnd = ho.findIndex((l) => l.startsWith('Frame Time')) + 1;
    expect(so.slice(0, hEnd)).toEqual(ho.slice(0, hEnd)); // the same header, Frames: 150
    expect(so.length).toBe(ho.length);
    // the frame lines agree to the text's 6 decimals up to float rounding (the step graph sums in another order)
    expect(positionDiff(r.out, batch)).toBeLessThan(1e-3);
  }, 180_000);

  it('a live feed (Frames: 0) with bad lines: one stderr line each, the last good pose held; equals retarget of the held clip', async () => {
    const { header, lines } = source(60, 900, 0);
    const fed = lines.slice();
    fed[0] = 'not numbers';
    fed[5] = fed[5].replace(/^\S+/, 'abc');
    fed[9] = fed[9].split(' ').slice(0, 10).join(' ');
    const held = lines.slice();
    held[0] = held[1];
    held[5] = held[4];
    held[9] = held[8];
    const r = await streamSlowly(['--target', 'child', '--lookahead', '10'], header, fed, 10, 10, 5);
    expect(r.status, r.err).toBe(0);
    const errs = r.err.split('\n').filter((l) => l.includes('frame '));
    expect(errs).toEqual([
      expect.stringMatching(/^tdcn-retarget stream: frame 0: expected \d+ values, got 2; the first good pose will be used$/),
      "tdcn-retarget stream: frame 5: value 1 ('abc') is not a finite number; the last good pose is used",
      expect.stringMatching(/^tdcn-retarget stream: frame 9: expected \d+ values, got 10; the last good pose is used$/),
    ]);
    expect(r.out).toMatch(/\nFrames: 0\n/);
    expect(r.linesOutBeforeEnd).toBe(60 - 10);
    // frames made at flush (the last 10) are exact; all frames are close to the batch retarget of the held clip
    const batch = retargetFile([...header.map((l) => (l.startsWith('Frames:') ? 'Frames: 60' : l)), ...held].join('\n') + '\n', 'held');
    const fixedOut = r.out.replace(/\nFrames: 0\n/, '\nFrames: 60\n');
    expect(positionDiff(fixedOut, batch)).toBeLessThan(1); // lookahead 10 < 40: the early frames differ a little
  }, 180_000);

  it('--model causal: latency 0, every frame out before the next is read; flushed, it equals retarget with the causal model', async () => {
    const { header, lines } = source(90, 600);
    const batch = retargetFile([...header, ...lines].join('\n') + '\n', 'causal', ['--model', 'causal']);
    const r = await streamSlowly(['--target', 'child', '--model', 'causal'], header, lines, 0);
    expect(r.status, r.err).toBe(0);
    expect(r.linesOutBeforeEnd).toBe(90); // nothing waits for the future
    expect(r.err).toMatch(/tdcn, latency 0 frames, step engine, target preset:child/);
    expect(r.err).not.toMatch(/Removing initializer/); // the step graph has no unused constants
    expect(positionDiff(r.out, batch)).toBeLessThan(1e-3);
  }, 180_000);

  it('copy: latency 0, equals retarget --method copy', async () => {
    const { header, lines } = source(40, 50);
    const batch = retargetFile([...header, ...lines].join('\n') + '\n', 'copy', ['--method', 'copy']);
    const r = await streamSlowly(['--target', 'child', '--method', 'copy'], header, lines, 0);
    expect(r.status, r.err).toBe(0);
    expect(r.out).toBe(batch);
  }, 120_000);

  it('refuses a rate that is not the model\'s, and a lookahead beyond padRight', async () => {
    const { header, lines } = source(5, 0);
    const h120 = header.map((l) => (l.startsWith('Frame Time') ? 'Frame Time: 0.008333' : l));
    const r = spawnSync(process.execPath, [...CLI, 'stream', '--target', 'child'], { input: [...h120, ...lines].join('\n') + '\n', encoding: 'utf8', cwd: ROOT });
    expect(r.status).toBe(1);
    expect(r.stderr).toMatch(/the input is at 120\.0\d* fps; the network streams at the model's 30 fps only/);
    const r2 = spawnSync(process.execPath, [...CLI, 'stream', '--target', 'child', '--lookahead', '41'], { input: '', encoding: 'utf8', cwd: ROOT });
    expect(r2.status).toBe(2);
    expect(r2.stderr).toMatch(/--lookahead must be at most the model's padRight \(40\), got 41/);
  }, 60_000);
});
