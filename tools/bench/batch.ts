/**
 * `npx tsx tools/bench/batch.ts [--files 200] [--frames 300] [--runs 3] [--method tdcn|copy] [--jobs 1,2]`:
 * how the batch command scales with worker threads. It writes `--files` generated clips (tests/helpers/data.ts
 * generateClip, 22 joints, 30 fps) into a scratch folder and runs `tdcn-retarget batch` over it onto the
 * `child` preset with each `--jobs` value, alternating the values run by run (the machine is shared: side by
 * side in one run), `--force` so every run does the whole folder. Prints the median seconds per jobs value and
 * the ratio to one worker. Each run is a child process of the built CLI (`dist/cli/main.js`, what `npx
 * tdcn-retarget` runs; built first with `npm run build`), so no worker spends its start compiling TypeScript.
 */
import { spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir, availableParallelism } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import { generateClip } from '../../tests/helpers/data.js';

const REPO = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const { values } = parseArgs({
  options: {
    files: { type: 'string', default: '200' }, frames: { type: 'string', default: '300' }, runs: { type: 'string', default: '3' },
    method: { type: 'string', default: 'tdcn' }, jobs: { type: 'string', default: '1,2' },
  },
});
const files = Number(values.files), frames = Number(values.frames), runs = Number(values.runs);
const jobs = String(values.jobs).split(',').map(Number);
const build = spawnSync('npm', ['run', '--silent', 'build'], { cwd: REPO, encoding: 'utf8' });
if (build.status !== 0) throw new Error(`npm run build failed: ${build.stderr}${build.stdout}`);
const CLI = join(REPO, 'dist', 'cli', 'main.js');
const dir = mkdtempSync(join(tmpdir(), 'tdcn-bench-batch-'));
for (let i = 0; i < files; i++) writeFileSync(join(dir, `clip${String(i).padStart(4, '0')}.bvh`), generateClip(frames, 1000 + i).text);
const median = (xs: number[]) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

const seconds = new Map<number, number[]>(jobs.map((j) => [j, []]));
for (let r = 0; r < runs; r++) {
  for (const j of r % 2 ? [...jobs].reverse() : jobs) {
    const t0 = performance.now();
    const p = spawnSync(process.execPath, [CLI, 'batch', dir, '--target', 'child',
      '-o', join(dir, `out${j}`), '--method', String(values.method), '--jobs', String(j), '--force', '-q'], { cwd: REPO, encoding: 'utf8' });
    const s = (performance.now() - t0) / 1000;
    if (p.status !== 0) throw new Error(`batch --jobs ${j} failed: ${p.stderr}`);
    seconds.get(j)!.push(s);
    console.error(`run ${r + 1}: --jobs ${j}: ${s.toFixed(2)} s`);
  }
}
rmSync(dir, { recursive: true, force: true });
const base = median(seconds.get(jobs[0])!);
console.log(`batch: ${files} files x ${frames} frames (${(files * frames).toLocaleString('en')} frames), method ${values.method}, ` +
  `onto child, ${availableParallelism()} cores, medians of ${runs} runs (process start and model load included)`);
console.log('| workers | seconds | frames/s | speed-up vs ' + jobs[0] + ' |\n|---:|---:|---:|---:|');
for (const j of jobs) {
  const m = median(seconds.get(j)!);
  console.log(`| ${j} | ${m.toFixed(2)} | ${Math.round((files * frames) / m).toLocaleString('en')} | ${(base / m).toFixed(2)}x |`);
}
