/**
 * `tdcn-retarget batch SRC_DIR --target T -o OUT_DIR`: retarget every motion file under a folder.
 *
 * Worker threads (default: one per core) each load the target and the model once and take files from one
 * queue, largest first (so the last file does not run alone). Every output is written atomically (a temporary
 * file renamed when complete), so an output that exists is complete: a rerun skips every output newer than its
 * source (`--force` redoes them). A file that fails is listed with its reason at the end; it never stops the
 * batch. Progress (files, frames, time left by bytes done) goes to stderr.
 */
import { mkdirSync, readdirSync, statSync } from 'node:fs';
import { availableParallelism } from 'node:os';
import { dirname, join, relative, resolve } from 'node:path';
import { Worker } from 'node:worker_threads';
import { METHODS, type Method, type Units } from '../index.js';
import { UsageError, isPreset, mapOption, modelDirOf, unitsOption } from './files.js';

/** The motion files a batch reads (every format the library reads; an .amc finds the one .asf in its folder). */
export const BATCH_SOURCE = /\.(bvh|fbx|glb|gltf|vrma|amc)$/i;

/** What every worker is set up with. */
export interface BatchSetup {
  /** `retarget` (the batch command) or `canonical` (canonical clip files for training). */
  mode: 'retarget' | 'canonical';
  /** The sources' units (canonical mode; else detected). */
  units?: Units;
  target: string; targetUnits?: Units; targetMap?: Record<string, string | null>;
  method: Method; modelDir: string; cleanFeet: boolean; window?: number; format: 'bvh' | 'glb' | 'vrma';
}
/** One file to retarget. */
export interface BatchJob { id: number; source: string; out: string }
/** A worker's answer for one file. */
export type BatchReply =
  | { id: number; ok: true; frames: number; ms: number; warnings: string[] }
  | { id: number; ok: false; error: string; ms: number };

/** Every motion file under `dir` (sorted), leaving out the folder `exclude` (the output folder when inside). */
export function listSources(dir: string, exclude?: string): string[] {
  const out: string[] = [];
  const skip = exclude ? resolve(exclude) : null;
  const walk = (d: string) => {
    if (skip && resolve(d) === skip) return;
    for (const e of readdirSync(d, { withFileTypes: true }).sort((a, b) => a.name.localeCompare(b.name))) {
      const p = join(d, e.name);
      if (e.isDirectory()) walk(p);
      else if (BATCH_SOURCE.test(e.name) && !e.name.startsWith('.')) out.push(p);
    }
  };
  walk(dir);
  return out;
}

/**
 * The output path of each source: its path below `srcDir`, under `outDir`, with the output's extension. Two
 * sources that would meet (walk.bvh and walk.fbx) keep their own extension too (walk.bvh.bvh, walk.fbx.bvh).
 */
export function outputPaths(sources: string[], srcDir: string, outDir: string, ext: string): string[] {
  const stemOf = (p: string) => relative(srcDir, p).replace(/\.[^./\\]+$/, '');
  const count = new Map<string, number>();
  for (const p of sources) count.set(stemOf(p).toLowerCase(), (count.get(stemOf(p).toLowerCase()) ?? 0) + 1);
  return sources.map((p) => {
    const stem = stemOf(p);
    return join(outDir, (count.get(stem.toLowerCase())! > 1 ? relative(srcDir, p) : stem) + '.' + ext);
  });
}

/** Whether `out` is complete and up to date for `source` (written atomically, so existing means complete). */
function upToDate(source: string, out: string): boolean {
  try {
    const o = statSync(out);
    return o.isFile() && o.size > 0 && o.mtimeMs >= statSync(source).mtimeMs;
  } catch {
    return false;
  }
}

/** A path as the user would type it: relative to the working folder when below it. */
const shown = (p: string) => {
  const r = relative(process.cwd(), p);
  return r && !r.startsWith('..') ? r : p;
};

const clock = (s: number) => {
  const t = Math.max(0, Math.round(s));
  return `${Math.floor(t / 60)}:${String(t % 60).padStart(2, '0')}`;
};

/** Progress on stderr: one redrawn line on a terminal, one line per file otherwise. */
class Progress {
  private readonly tty = !!process.stderr.isTTY;
  private readonly t0 = performance.now();
  done = 0; failed = 0; frames = 0; bytesDone = 0;
  constructor(private readonly total: number, private readonly totalBytes: number, private readonly quiet: boolean) {}
  file(line: string): void {
    if (this.quiet) return;
    if (this.tty) process.stderr.write(`\r\x1b[K${line}\n`);
    else process.stderr.write(line + '\n');
    this.draw();
  }
  draw(): void {
    if (this.quiet || !this.tty) return;
    const elapsed = (performance.now() - this.t0) / 1000;
    const share = this.totalBytes > 0 ? this.bytesDone / this.totalBytes : this.done / Math.max(1, this.total);
    const left = share > 0 ? (elapsed / share) * (1 - share) : NaN;
    const width = 24, fill = Math.round(share * width);
    process.stderr.write(`\r\x1b[K[${'#'.repeat(fill)}${'.'.repeat(width - fill)}] ${this.done}/${this.total} files` +
      `${this.failed ? ` (${this.failed} failed)` : ''}, ${this.frames.toLocaleString('en')} frames, ${clock(elapsed)} elapsed` +
      `${Number.isFinite(left) ? `, ~${clock(left)} left` : ''}`);
  }
  end(): number {
    if (this.tty && !this.quiet) process.stderr.write('\r\x1b[K');
    return (performance.now() - this.t0) / 1000;
  }
}

/** Start `n` workers; resolves when every one has loaded the target and the model (or rejects with the first failure). */
async function startWorkers(n: number, setup: BatchSetup): Promise<Worker[]> {
  const file = new URL(import.meta.url.endsWith('.ts') ? './batch-worker.ts' : './batch-worker.js', import.meta.url);
  // Under tsx (running the .ts sources), a worker thread does not inherit tsx's loader: it registers it first.
  const viaTsx = import.meta.url.endsWith('.ts');
  const boot = `import('tsx/esm/api').then((m) => { m.register(); return import(${JSON.stringify(file.href)}); })`;
  const workers = Array.from({ length: n }, () => (viaTsx
    ? new Worker(boot, { eval: true, workerData: setup })
    : new Worker(file, { workerData: setup })));
  try {
    await Promise.all(workers.map((w) => new Promise<void>((ok, fail) => {
      const first = (m: { ready?: boolean; fatal?: string }) => {
        w.off('message', first);
        if (m.fatal) fail(new UsageError(m.fatal)); else ok();
      };
      w.on('message', first);
      w.once('error', fail);
    })));
  } catch (e) {
    await Promise.all(workers.map((w) => w.terminate()));
    throw e;
  }
  return workers;
}

/**
 * Run `jobs` on up to `n` worker threads (one queue; each worker takes the next job when it answers).
 * `onReply` sees every answer; a worker that dies fails the job it held, and the others go on.
 */
export async function runPool(jobs: BatchJob[], setup: BatchSetup, n: number, onReply: (job: BatchJob, r: BatchReply) => void): Promise<void> {
  const workers = await startWorkers(Math.min(n, jobs.length), setup);
  const queue = [...jobs];
  const byId = new Map(jobs.map((j) => [j.id, j]));
  await Promise.all(workers.map((w) => new Promise<void>((finish) => {
    let held: BatchJob | undefined;
    const next = () => {
      held = queue.shift();
      if (held) w.postMessage(held); else finish();
    };
    w.on('message', (r: BatchReply) => { onReply(byId.get(r.id)!, r); next(); });
    w.on('error', (e) => {
      if (held) onReply(held, { id: held.id, ok: false, error: `the worker stopped: ${e.message}`, ms: 0 });
      finish();
    });
    next();
  })));
  await Promise.all(workers.map((w) => w.terminate()));
}

/**
 * `canonical SRC... --out-dir DIR [--jobs N]`: the canonical clip file of every source, DIR/<stem>.json, on
 * worker threads; one JSON line per file on stdout (`{ file, out, ok, frames | error }`), for
 * `python -m training prepare`. Returns 1 when any file failed.
 */
export async function cmdCanonicalMany(values: Record<string, unknown>, positionals: string[]): Promise<number> {
  if (positionals.length === 0) throw new UsageError('canonical --out-dir takes one or more motion files');
  const outDir = values['out-dir'] as string;
  mkdirSync(outDir, { recursive: true });
  const jobsN = values.jobs === undefined ? availableParallelism() : Number(values.jobs);
  if (!(Number.isInteger(jobsN) && jobsN > 0)) throw new UsageError('--jobs must be a positive integer');
  const jobs = positionals.map((source, id) => ({ id, source, out: join(outDir, source.split(/[\\/]/).pop()!.replace(/\.[^.]+$/, '') + '.json') }));
  const setup: BatchSetup = { mode: 'canonical', units: unitsOption(values.units), target: '', method: 'copy', modelDir: '', cleanFeet: false, format: 'bvh' };
  let failed = 0;
  await runPool(jobs, setup, jobsN, (job, r) => {
    if (!r.ok) failed++;
    process.stdout.write(JSON.stringify(r.ok
      ? { file: job.source, out: job.out, ok: true, frames: r.frames, warnings: r.warnings }
      : { file: job.source, out: job.out, ok: false, error: r.error }) + '\n');
  });
  return failed ? 1 : 0;
}

/** The `batch` command (see the module notes); returns the exit code: 0, or 1 when any file failed. */
export async function cmdBatch(values: Record<string, unknown>, positionals: string[]): Promise<number> {
  if (positionals.length !== 1) throw new UsageError('batch takes one source folder');
  const srcDir = positionals[0];
  if (!values.target) throw new UsageError('batch needs --target (a preset, a .bvh rig, a character file)');
  if (!values.out) throw new UsageError('batch needs -o OUT_DIR (the folder the outputs go to)');
  let st;
  try { st = statSync(srcDir); } catch { throw new UsageError(`${srcDir}: no such folder`); }
  if (!st.isDirectory()) throw new UsageError(`${srcDir}: is not a folder (retarget one file with \`retarget\`)`);
  const method = (values.method as string | undefined) ?? 'tdcn';
  if (!(METHODS as readonly string[]).includes(method)) throw new UsageError(`--method must be ${METHODS.join(' or ')}, got '${method}'`);
  const target = values.target as string;
  const character = /\.(glb|gltf|vrm)$/i.test(target);
  const format = ((values.format as string | undefined) ?? 'bvh') as BatchSetup['format'];
  if (!['bvh', 'glb', 'vrma'].includes(format)) throw new UsageError(`--format must be bvh, glb or vrma, got '${format}'`);
  if (format === 'glb' && !character) throw new UsageError('--format glb needs a character target (.glb, .gltf or .vrm)');
  const jobsN = values.jobs === undefined ? availableParallelism() : Number(values.jobs);
  if (!(Number.isInteger(jobsN) && jobsN > 0)) throw new UsageError('--jobs must be a positive integer');
  const windowSize = values.window === undefined ? undefined : Number(values.window);
  if (windowSize !== undefined && !(Number.isInteger(windowSize) && windowSize > 0)) throw new UsageError('--window must be a positive integer');
  if (!isPreset(target)) { try { statSync(target); } catch { throw new UsageError(`--target '${target}': no such preset or file`); } }
  const outDir = values.out as string;
  mkdirSync(outDir, { recursive: true });
  const quiet = !!values.quiet;

  const sources = listSources(srcDir, outDir);
  const outs = outputPaths(sources, srcDir, outDir, format);
  const todo: BatchJob[] = [];
  let skipped = 0;
  sources.forEach((source, i) => {
    if (!values.force && upToDate(source, outs[i])) skipped++;
    else todo.push({ id: i, source, out: outs[i] });
  });
  const size = new Map(todo.map((j) => [j.id, statSync(j.source).size]));
  todo.sort((a, b) => size.get(b.id)! - size.get(a.id)!); // largest first: the queue ends on small files
  const totalBytes = [...size.values()].reduce((a, b) => a + b, 0);
  if (!quiet) {
    process.stderr.write(`batch: ${sources.length} motion files under ${srcDir}` +
      `${skipped ? `, ${skipped} already done (--force redoes them)` : ''}; ${todo.length} to retarget onto ${target} ` +
      `(${method}${values['clean-feet'] ? ', clean feet' : ''}) with ${Math.min(jobsN, Math.max(1, todo.length))} worker(s)\n`);
  }
  if (todo.length === 0) return 0;
  for (const j of todo) mkdirSync(dirname(j.out), { recursive: true });

  const setup: BatchSetup = {
    mode: 'retarget', target, targetUnits: unitsOption(values['target-units'], '--target-units'), targetMap: mapOption(values['target-map'], '--target-map'),
    method: method as Method, modelDir: modelDirOf(values.model as string | undefined), cleanFeet: !!values['clean-feet'],
    window: windowSize, format,
  };
  const progress = new Progress(todo.length, totalBytes, quiet);
  const failures: { source: string; error: string }[] = [];
  await runPool(todo, setup, jobsN, (job, r) => {
    progress.done++;
    progress.bytesDone += size.get(r.id)!;
    if (r.ok) {
      progress.frames += r.frames;
      for (const warning of r.warnings) progress.file(`warning: ${warning}`);
      progress.file(`ok ${shown(job.out)} (${r.frames} frames, ${Math.round(r.ms)} ms)`);
    } else {
      progress.failed++;
      failures.push({ source: job.source, error: r.error });
      progress.file(`failed ${job.source}: ${r.error}`);
    }
  });
  const seconds = progress.end();
  const ok = todo.length - failures.length;
  process.stderr.write(`batch: ${ok} written, ${skipped} already done, ${failures.length} failed; ` +
    `${progress.frames.toLocaleString('en')} frames in ${seconds.toFixed(1)} s\n`);
  if (failures.length) {
    process.stderr.write(`failed (${failures.length}):\n${failures.map((f) => `  ${f.source}: ${f.error}`).join('\n')}\n`);
    return 1;
  }
  return 0;
}
