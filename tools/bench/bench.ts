/**
 * `npm run bench`: is it fast? Throughput and peak memory of every stage, next to native onnxruntime and this
 * CPU's measured peak.
 *
 *   npm run bench -- [--models all | --model DIR] [--sizes 1000,10000,100000] [--runs N] [--threads 1,2] [--window N]
 *                    [--out docs/PERFORMANCE.md] [--json bench.json] [--readme README.md] [--no-native] [--pause-training]
 *   npm run bench -- --stages [--frames 10000] [--runs 7]   (parse, canonicalise, export, GLB: before vs now)
 *
 * Stages, on a generated clip of a 22-joint rig (69 channels, 30 fps; tests/helpers/data.ts generateClip):
 * - parse: parseBvh of the text;
 * - canonicalise: bvhToMotion (units, quaternions) + mapping + canonicalisation;
 * - FK: forwardKinematics of the canonical clip (22 joints);
 * - inference: onnxruntime-web WASM under Node, 1 and 2 threads: `retargeter.retarget` onto the `child` preset
 *   (features, normalisation, windowed inference, decoding), and the windowed session runs alone;
 * - foot clean-up: sourceFootContacts + cleanFeet of the copy onto the same preset (the `--clean-feet` step);
 * - export: exportBvh of a retargeted clip onto the preset's own rig (back to file joints, Euler angles, text);
 * - end to end: BVH text -> importBvh -> retarget -> exportBvh text (1 thread, the CLI's default);
 * - character: one of ../shared/characters/valid (or --character FILE) as the target of the page's sample
 *   (public/samples/cmu_01_01_jumps.bvh, 600 frames): GLB bytes -> rigFromGltf, BVH text -> importBvh, TDCN
 *   retarget on WASM (1 thread; the model is loaded beforehand, as the page does at start), and the
 *   character's GLB with the animation (addAnimationToGltf). `--character-only` runs just this and replaces
 *   the "Character target" section of --out, leaving the rest of the file as it is. `--clean-only` likewise runs
 *   the foot clean-up and 1-thread inference at --sizes and replaces the "Foot clean-up" section.
 * `--models all` benchmarks every bundle of public/models (a folder with a model.json; a new one is picked up as
 * it appears): the stages without a network once, inference, end to end and native onnxruntime for each.
 * Every (stage, size, threads) runs in its own Node process (`--worker`), so its peak RSS is its own; the times
 * are medians of --runs runs after warm-up calls that pass WARM_FRAMES frames (at least one call). Then tools/bench/bench_native.py runs native onnxruntime on the
 * same model and the same normalised input (checked against the WASM output), counts the model's FLOPs per frame
 * and measures a float32 matrix multiply, so the table shows how close the WASM path is to what the machine can
 * do. --out writes the markdown (docs/PERFORMANCE.md) with the machine and the command.
 */
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { dirname, join, relative, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import {
  addAnimationToGltf, buildInputFeatures, bvhToMotion, canonicalise, cleanFeet, copyRetarget, createRetargeter,
  createSession, DEFAULT_WINDOW_SIZE, exportBvh, forwardKinematics, importBvh, importParsedBvh, loadBundle, normaliseFeatures, parseBvh, presetRig,
  rigFromGltf, sourceFootContacts,
} from '../../src/index.js';
// The one internal stage the benchmark times on its own: the windowed session without features and decoding.
import { runWindowed } from '../../src/model/infer.js';
import { referenceOffsets } from '../../src/model/features.js';
import { graphExtras } from '../../src/model/retargeter.js';
import { avatarFiles, AVATAR_DIR } from '../../tests/helpers/characters.js';
import { generateClip } from '../../tests/helpers/data.js';

const REPO = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
const DEFAULT_MODEL = join(REPO, 'public', 'models', 'default');
const SELF = fileURLToPath(import.meta.url);
const TSX = join(REPO, 'node_modules', 'tsx', 'dist', 'cli.mjs');

type Stage = 'parse' | 'canonicalise' | 'fk' | 'infer' | 'clean' | 'export' | 'e2e' | 'character';
const SAMPLE = join(REPO, 'public', 'samples', 'cmu_01_01_jumps.bvh');
/** Frames the warm-up calls of a timed stage process before its timed runs (see `time` in the worker). */
const WARM_FRAMES = 300_000;

interface WorkerResult {
  stage: Stage; frames: number; threads: number; ms: number[];
  /** CPU time (user + system, every thread of the process) of the same runs. */
  cpuMs?: number[];
  /** The first call in the process (before any warm-up) and the number of warm-up calls. */
  coldMs?: number; warmupRuns?: number;
  /** The session runs alone (infer only). */
  sessionMs?: number[];
  sessionCreateMs?: number;
  rssBeforeMB: number; peakRssMB: number; heapMB: number;
  backend?: string;
  /** character only: medians of the parts (ms) and what was measured. */
  parts?: { rigMs: number; importMs: number; retargetMs: number; exportMs: number };
  /** e2e only: medians of the CPU ms of its parts: parseBvh, importParsedBvh (units, mapping, canonical clip), retarget, exportBvh. */
  e2eParts?: { parseMs: number; canonicaliseMs: number; networkMs: number; exportMs: number };
  character?: { file: string; bytes: number; joints: number; frames: number; glbBytes: number };
}

const median = (xs: number[]): number => {
  const s = xs.slice().sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length ? (s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2) : NaN;
};
const MB = (bytes: number) => bytes / 2 ** 20;

// ------------------------------------------------------------------------------------------------ worker

async function worker(stage: Stage, frames: number, threads: number, runs: number, modelDir: string, window: number, dump?: string, characterFile?: string): Promise<WorkerResult> {
  if (stage === 'character') return characterWorker(characterFile!, runs, modelDir, window);
  const { text } = generateClip(frames);
  const ms: number[] = [], cpuMs: number[] = [];
  let coldMs: number | undefined;
  // Warm-up calls until WARM_FRAMES frames went through (at least one): V8 tiers a function up only after many
  // calls (the clean-up's per-call time settles after about 30 calls at 1,000 frames), and the medians are of
  // the settled state, as for every stage; the first call of the process is kept as `coldMs`.
  const warm = Math.max(1, Math.ceil(WARM_FRAMES / frames));
  const time = async (fn: () => unknown | Promise<unknown>) => {
    for (let r = -warm; r < runs; r++) {
      const c0 = process.cpuUsage(), t0 = performance.now();
      await fn();
      const dt = performance.now() - t0, c = process.cpuUsage(c0);
      if (r === -warm) coldMs = dt;
      if (r >= 0) { ms.push(dt); cpuMs.push((c.user + c.system) / 1000); }
    }
  };
  const result = (extra: Partial<WorkerResult> = {}): WorkerResult => ({
    stage, frames, threads, ms, cpuMs, coldMs, warmupRuns: warm, rssBeforeMB: 0, peakRssMB: process.resourceUsage().maxRSS / 1024, heapMB: MB(process.memoryUsage().heapUsed), ...extra,
  });
  let rssBefore = 0;
  const mark = () => { rssBefore = MB(process.memoryUsage().rss); };
  if (stage === 'parse') {
    mark();
    await time(() => parseBvh(text));
  } else if (stage === 'canonicalise') {
    const file = parseBvh(text);
    mark();
    await time(() => canonicalise(bvhToMotion(file, { units: 'cm' }).motion));
  } else if (stage === 'fk') {
    const { clip } = importBvh(text, { units: 'cm' });
    const s = clip.skeleton;
    mark();
    await time(() => forwardKinematics(s.parents, s.offsets, clip.rotations, clip.rootPositions));
  } else if (stage === 'infer') {
    const { clip } = importBvh(text, { units: 'cm' });
    const bundle = await loadBundle(modelDir);
    const target = presetRig('child').skeleton;
    mark();
    const t0 = performance.now();
    const retargeter = await createRetargeter(bundle, { executionProviders: ['wasm'], numThreads: threads });
    const sessionCreateMs = performance.now() - t0;
    await time(() => retargeter.retarget(clip, target, { windowSize: window }));
    // The windowed session runs alone, on the same normalised features (what native onnxruntime gets too).
    const session = await createSession(bundle.onnx, { executionProviders: ['wasm'], inputName: bundle.meta.onnx.input, outputName: bundle.meta.onnx.output });
    const { features } = buildInputFeatures(clip, target.offsets, bundle.meta.rootNormalisation);
    normaliseFeatures(features, bundle.mean, bundle.std, bundle.clip);
    const reference = referenceOffsets(clip.skeleton, target, bundle.meta.rootNormalisation); // a self-referenced graph's s_ref
    const extra = graphExtras(bundle, reference);
    const sessionMs: number[] = [];
    let y: Float32Array | null = null;
    for (let r = -1; r < runs; r++) {
      const t1 = performance.now();
      y = await runWindowed(session, features, clip.frameCount, { pad: bundle.meta.pad, padLeft: bundle.meta.padLeft, padRight: bundle.meta.padRight, windowSize: window, extra });
      if (r >= 0) sessionMs.push(performance.now() - t1);
    }
    if (dump) {
      writeFileSync(join(dump, `x_${frames}.f32`), Buffer.from(features.buffer, features.byteOffset, features.byteLength));
      writeFileSync(join(dump, `y_${frames}.f32`), Buffer.from(y!.buffer, y!.byteOffset, y!.byteLength));
      writeFileSync(join(dump, `s_ref_${frames}.f32`), Buffer.from(reference.buffer, reference.byteOffset, reference.byteLength));
    }
    const out = result({ sessionMs, sessionCreateMs, backend: retargeter.backend });
    out.rssBeforeMB = rssBefore;
    await session.release();
    await retargeter.dispose();
    return out;
  } else if (stage === 'clean') {
    // The foot clean-up (the source's contacts, then cleanFeet) of the copy onto the same target as inference.
    const { clip } = importBvh(text, { units: 'cm' });
    const motion = copyRetarget(clip, presetRig('child').skeleton);
    mark();
    await time(() => cleanFeet(motion, sourceFootContacts(clip)));
  } else if (stage === 'export') {
    const { clip } = importBvh(text, { units: 'cm' });
    const rig = presetRig('child');
    const motion = copyRetarget(clip, rig.skeleton);
    mark();
    await time(() => exportBvh(motion, rig).length);
  } else if (stage === 'e2e') {
    const bundle = await loadBundle(modelDir);
    const rig = presetRig('child');
    mark();
    const retargeter = await createRetargeter(bundle, { executionProviders: ['wasm'], numThreads: threads });
    // The parts of every call; the medians are over the timed (last `runs`) calls.
    // CPU time of each part (one thread: the process's CPU is the work, whatever else the machine runs).
    const parse: number[] = [], canon: number[] = [], net: number[] = [], exp: number[] = [];
    const cpu = () => { const c = process.cpuUsage(); return (c.user + c.system) / 1000; };
    await time(async () => {
      const t0 = cpu();
      const bvh = parseBvh(text, { fileName: 'bench.bvh' });
      const t1 = cpu();
      const src = importParsedBvh(bvh, { fileName: 'bench.bvh' });
      const t2 = cpu();
      const r = await retargeter.retarget(src.clip, rig.skeleton, { windowSize: window });
      const t3 = cpu();
      const n = exportBvh(r.motion, rig).length;
      parse.push(t1 - t0); canon.push(t2 - t1); net.push(t3 - t2); exp.push(cpu() - t3);
      return n;
    });
    await retargeter.dispose();
    const last = (xs: number[]) => median(xs.slice(-runs));
    const out = result({ e2eParts: { parseMs: last(parse), canonicaliseMs: last(canon), networkMs: last(net), exportMs: last(exp) } });
    out.rssBeforeMB = rssBefore;
    return out;
  }
  const out = result();
  out.rssBeforeMB = rssBefore;
  return out;
}

/** The character stage: avatar GLB + the sample BVH -> the avatar's GLB with the TDCN animation (WASM, 1 thread). */
async function characterWorker(file: string, runs: number, modelDir: string, window: number): Promise<WorkerResult> {
  const bytes = new Uint8Array(readFileSync(file));
  const text = readFileSync(SAMPLE, 'utf8');
  const bundle = await loadBundle(modelDir);
  const rssBefore = MB(process.memoryUsage().rss);
  const retargeter = await createRetargeter(bundle, { executionProviders: ['wasm'], numThreads: 1 });
  const ms: number[] = [], rigMs: number[] = [], importMs: number[] = [], retargetMs: number[] = [], exportMs: number[] = [];
  let info: WorkerResult['character'];
  for (let r = -1; r < runs; r++) {
    const t0 = performance.now();
    const rig = await rigFromGltf(bytes, { fileName: file });
    const t1 = performance.now();
    const src = importBvh(text, { fileName: 'cmu_01_01_jumps.bvh' });
    const t2 = performance.now();
    const res = await retargeter.retarget(src.clip, rig.skeleton, { windowSize: window });
    const t3 = performance.now();
    const glb = addAnimationToGltf(bytes, res.motion, rig);
    const t4 = performance.now();
    if (r < 0) continue;
    ms.push(t4 - t0); rigMs.push(t1 - t0); importMs.push(t2 - t1); retargetMs.push(t3 - t2); exportMs.push(t4 - t3);
    info = { file: relative(REPO, file), bytes: bytes.length, joints: rig.fileSkeleton.names.length, frames: src.clip.frameCount, glbBytes: glb.length };
  }
  await retargeter.dispose();
  return {
    stage: 'character', frames: info!.frames, threads: 1, ms, rssBeforeMB: rssBefore, peakRssMB: process.resourceUsage().maxRSS / 1024,
    heapMB: MB(process.memoryUsage().heapUsed), backend: retargeter.backend, character: info,
    parts: { rigMs: median(rigMs), importMs: median(importMs), retargetMs: median(retargetMs), exportMs: median(exportMs) },
  };
}

/** The "Character target" section of the markdown. */
function characterSection(w: WorkerResult | null, runs: number, window: number): string {
  const L = ['## Character target', ''];
  if (!w) {
    L.push('Not measured: no avatar in ../shared/characters/valid and no --character FILE.', '');
    return L.join('\n');
  }
  const c = w.character!, p = w.parts!;
  L.push(`\`${c.file}\` (${(c.bytes / 2 ** 20).toFixed(2)} MB, ${c.joints} joints, meshopt-compressed) as the target of the page's sample (\`public/samples/cmu_01_01_jumps.bvh\`, ${c.frames} frames): GLB bytes -> \`rigFromGltf\` (meshopt-decoded inverse bind matrices included), BVH text -> \`importBvh\`, TDCN retarget on onnxruntime-web WASM under Node (1 thread, windows of ${window}; the model is loaded once beforehand, as the page does at start), and \`addAnimationToGltf\` (a ${(c.glbBytes / 2 ** 20).toFixed(2)} MB GLB). Median of ${runs} runs after a warm-up run. Target: at most 2 s.`, '');
  L.push('| step | median ms |', '|---|---:|');
  L.push(`| read the character (rigFromGltf) | ${f1(p.rigMs)} |`, `| read the source (importBvh) | ${f1(p.importMs)} |`, `| retarget (TDCN, WASM, 1 thread) | ${f1(p.retargetMs)} |`, `| write the GLB (addAnimationToGltf) | ${f1(p.exportMs)} |`);
  L.push(`| **total** | **${f1(median(w.ms))}** |`, '');
  L.push(`Peak RSS ${f1(w.peakRssMB)} MB; load average ${os.loadavg().map((x) => x.toFixed(2)).join(' ')} when it ended (the 2 cores are shared). Only this section: \`npm run bench -- --character-only --out docs/PERFORMANCE.md\`.`, '');
  return L.join('\n');
}

/** Replace (or append before "## Command") the section `## <title>` of a generated markdown file. */
function spliceSection(md: string, title: string, section: string): string {
  const start = md.indexOf(`## ${title}`);
  if (start >= 0) {
    const next = md.indexOf('\n## ', start + 1);
    return md.slice(0, start) + section + (next >= 0 ? md.slice(next + 1) : '');
  }
  const cmd = md.indexOf('## Command');
  return cmd >= 0 ? md.slice(0, cmd) + section + '\n' + md.slice(cmd) : md + '\n' + section;
}

/** The "Foot clean-up" section: the clean-up against the network (1 thread) on the same clip and target. */
function cleanSection(rows: Row[]): string {
  const L = ['## Foot clean-up', ''];
  const inf1 = rows.filter((r) => r.stage.startsWith('inference') && r.threads === 1);
  const clean = rows.filter((r) => r.stage.startsWith('foot clean-up'));
  L.push('`sourceFootContacts` + `cleanFeet` (the CLI\'s `--clean-feet`, the page\'s *Clean feet*) of the copy onto the `child` preset, against the network\'s retarget of the same generated clip onto the same target (`retargeter.retarget`, WASM, 1 thread, session made beforehand), each in its own process. Medians of the timed runs after warm-up calls that pass ' + WARM_FRAMES.toLocaleString('en') + ' frames (at least one), the same count for both; *first call* is the first call of the process (JavaScript not yet optimised by V8, WASM compiled). Target: the clean-up costs at most 10 % of the network (medians).', '');
  L.push('| frames | warm-up + timed runs | clean-up ms | inference ms | clean-up / inference | first call: clean-up ms | first call: inference ms |', '|---:|---:|---:|---:|---:|---:|---:|');
  for (const c of clean) {
    const n = inf1.find((r) => r.frames === c.frames);
    L.push(`| ${c.frames.toLocaleString('en')} | ${c.warmupRuns ?? 1} + ${c.runs} | ${f1(c.msMedian)} | ${f1(n?.msMedian)} | ${n ? ((100 * c.msMedian) / n.msMedian).toFixed(1) + ' %' : '-'} | ${f1(c.coldMs)} | ${f1(n?.coldMs)} |`);
  }
  L.push('', `Load average ${os.loadavg().map((x) => x.toFixed(2)).join(' ')} when it ended (the 2 cores are shared; both columns ran under the same load). Only this section: \`npm run bench -- --clean-only --out docs/PERFORMANCE.md\`.`, '');
  return L.join('\n');
}

function characterPath(given: unknown): string | null {
  if (typeof given === 'string') return resolve(given);
  const first = avatarFiles()[0];
  return first ? join(AVATAR_DIR, first) : null;
}

// ------------------------------------------------------------------------------------------------ driver

interface Row {
  stage: string; frames: number; threads: number; msMedian: number; fps: number; peakRssMB: number; deltaMB: number;
  sessionMsMedian?: number; sessionFps?: number; runs: number; coldMs?: number; warmupRuns?: number;
  /** Median CPU ms (user + system) of the same runs. */
  cpuMsMedian?: number;
  /** The bundle's name for the rows that depend on the model (inference, end to end); absent for the others. */
  model?: string;
  e2eParts?: WorkerResult['e2eParts'];
}

/** Set by --pause-training: every worker (and the native run) goes through scripts/with-training-paused.sh. */
let pauseTraining = false;
const PAUSE = join(REPO, 'scripts', 'with-training-paused.sh');

/** argv for a child process, wrapped in the training pause when asked for (each child runs well under 3 minutes). */
function command(cmd: string, args: string[]): [string, string[]] {
  return pauseTraining ? ['bash', [PAUSE, cmd, ...args]] : [cmd, args];
}

function runWorker(args: string[], timeoutMs: number): WorkerResult {
  const [cmd, cargs] = command(process.execPath, ['--expose-gc', TSX, SELF, '--worker', ...args]);
  const r = spawnSync(cmd, cargs, {
    encoding: 'utf8', cwd: REPO, timeout: timeoutMs, maxBuffer: 64 * 2 ** 20,
    env: { ...process.env, OMP_WAIT_POLICY: 'PASSIVE' },
  });
  if (r.status !== 0) throw new Error(`worker ${args.join(' ')} failed (${r.error?.message ?? `exit ${r.status}`}): ${(r.stderr || '').trim().split('\n').slice(-3).join(' | ')}`);
  const line = r.stdout.trim().split('\n').filter((l) => l.startsWith('{')).pop();
  if (!line) throw new Error(`worker ${args.join(' ')} printed no result`);
  return JSON.parse(line) as WorkerResult;
}

function fmtFps(fps: number): string {
  if (!Number.isFinite(fps)) return '-';
  return fps >= 1e6 ? `${(fps / 1e6).toFixed(2)} M` : fps >= 1e3 ? `${(fps / 1e3).toFixed(1)} k` : fps.toFixed(0);
}
const f1 = (x: number | undefined) => (x === undefined || !Number.isFinite(x) ? '-' : x >= 100 ? x.toFixed(0) : x.toFixed(1));
const pct = (x: number) => (Number.isFinite(x) ? `${x.toFixed(1)} %` : '-');

function machine(): Record<string, string | number> {
  const cpus = os.cpus();
  let ortWeb = '?';
  try { ortWeb = JSON.parse(readFileSync(join(REPO, 'node_modules', 'onnxruntime-web', 'package.json'), 'utf8')).version; } catch { /* keep ? */ }
  let flags = '';
  try {
    const info = readFileSync('/proc/cpuinfo', 'utf8');
    const f = info.match(/^flags\s*:\s*(.*)$/m)?.[1].split(/\s+/) ?? [];
    flags = ['avx2', 'fma', 'avx512f', 'avx512_vnni', 'avx512_bf16', 'amx_tile'].filter((x) => f.includes(x)).join(' ');
  } catch { /* not Linux */ }
  let load = '';
  try { load = os.loadavg().map((x) => x.toFixed(2)).join(' '); } catch { /* */ }
  return {
    cpu: cpus[0]?.model ?? '?', cores: cpus.length, memoryGB: +(os.totalmem() / 2 ** 30).toFixed(1), flags,
    os: `${os.type()} ${os.release()}`, node: process.version, onnxruntimeWeb: ortWeb, loadAverageAtStart: load,
  };
}

function python(): string {
  const venv = join(REPO, '.venv', 'bin', 'python');
  return existsSync(venv) ? venv : 'python3';
}

const MODELS_DIR = join(REPO, 'public', 'models');

/**
 * The bundles --models names: `all` is every folder of public/models with a model.json (default first, then
 * by name, so a new bundle is benchmarked without code changes); otherwise a comma list of bundle names
 * (folders of public/models) or paths.
 */
export function resolveModels(spec: string, root = MODELS_DIR): string[] {
  if (spec === 'all') {
    const names = readdirSync(root).filter((n) => existsSync(join(root, n, 'model.json')));
    names.sort((a, b) => (a === 'default' ? -1 : b === 'default' ? 1 : a.localeCompare(b)));
    return names.map((n) => join(root, n));
  }
  return spec.split(',').filter(Boolean).map((m) => (existsSync(join(root, m, 'model.json')) ? join(root, m) : resolve(m)));
}

interface ModelInfo { dir: string; name: string; steps?: number; note?: string; width?: number; padLeft: number; padRight: number; causal: boolean }

function modelInfo(dir: string): ModelInfo {
  const meta = JSON.parse(readFileSync(join(dir, 'model.json'), 'utf8'));
  const pad = meta.pad ?? 40;
  return {
    dir: relative(REPO, dir) || dir, name: String(meta.name ?? dir.split('/').pop()), steps: meta.training?.steps, note: meta.training?.note,
    width: meta.training?.config?.model?.width ?? meta.training?.config?.width, padLeft: meta.padLeft ?? pad, padRight: meta.padRight ?? pad, causal: !!meta.causal,
  };
}

/** Titles of the sections this run writes; the other `## ` sections of an existing --out file are kept. */
const GENERATED = ['Machine', 'Stages', 'End to end by stage', 'Two threads against one', 'Inference against native onnxruntime and the machine', 'Foot clean-up', 'Character target', 'Command'];

/** The `## ` sections of `md` this run does not write, in their order (each with its text). */
export function keptSections(md: string): string[] {
  const parts = ('\n' + md).split('\n## ').slice(1);
  return parts.filter((p) => !GENERATED.includes(p.split('\n')[0].trim())).map((p) => '## ' + p.trimEnd() + '\n');
}

const README_START = '<!-- bench:speed -->';
const README_END = '<!-- /bench:speed -->';

async function main(argv: string[]): Promise<number> {
  // The stages outside the network, today's code against the code before the speed work (tools/bench/stages.ts).
  if (argv.includes('--stages')) return (await import('./stages.js')).stagesMain(argv.filter((a) => a !== '--stages'));
  const { values } = parseArgs({
    args: argv, strict: true, allowPositionals: false,
    options: {
      worker: { type: 'string' }, frames: { type: 'string' }, 'thread-count': { type: 'string' }, dump: { type: 'string' },
      model: { type: 'string' }, models: { type: 'string' }, sizes: { type: 'string' }, runs: { type: 'string' }, threads: { type: 'string' },
      window: { type: 'string' }, out: { type: 'string' }, json: { type: 'string' }, readme: { type: 'string' }, 'no-native': { type: 'boolean' },
      character: { type: 'string' }, 'character-only': { type: 'boolean' }, 'clean-only': { type: 'boolean' },
      'pause-training': { type: 'boolean' }, 'from-json': { type: 'string' }, help: { type: 'boolean', short: 'h' },
    },
  });
  const modelDirs = values.models ? resolveModels(values.models as string) : [resolve((values.model as string | undefined) ?? DEFAULT_MODEL)];
  const modelDir = modelDirs[0];
  const runs = Math.max(1, Number(values.runs ?? 5) || 5);
  const window = Math.max(1, Number(values.window ?? DEFAULT_WINDOW_SIZE) || DEFAULT_WINDOW_SIZE);
  pauseTraining = !!values['pause-training'];
  if (values.worker) {
    const res = await worker(values.worker as Stage, Number(values.frames), Number(values['thread-count'] ?? 1), runs, modelDir, window, values.dump as string | undefined, values.character as string | undefined);
    process.stdout.write(JSON.stringify(res) + '\n');
    return 0;
  }
  if (values.help) {
    process.stdout.write('usage: npm run bench -- [--models all|NAME,...|DIR,...] [--model DIR] [--sizes 1000,10000,100000] [--runs N] [--threads 1,2] [--window N] [--out docs/PERFORMANCE.md] [--json FILE] [--readme README.md] [--no-native] [--pause-training] [--character FILE] [--character-only] [--clean-only]\n');
    return 0;
  }
  for (const dir of modelDirs) {
    if (!existsSync(join(dir, 'model.json'))) {
      process.stderr.write(`bench: no model at ${dir} (give --model DIR or --models all; tests/fixtures/tiny-model is a small untrained one)\n`);
      return 1;
    }
  }
  const charFile = characterPath(values.character);
  const runCharacter = (): WorkerResult | null => (charFile
    ? runWorker(['character', '--character', charFile, '--runs', String(runs), '--model', modelDir, '--window', String(window)], 600_000)
    : null);
  if (values['character-only']) {
    const w = runCharacter();
    const section = characterSection(w, runs, window);
    process.stdout.write(section + '\n');
    if (values.out) {
      const path = values.out as string;
      writeFileSync(path, spliceSection(existsSync(path) ? readFileSync(path, 'utf8') : '# Performance\n\n', 'Character target', section));
      process.stderr.write(`bench: wrote the Character target section of ${path}\n`);
    }
    return 0;
  }
  const sizes = String(values.sizes ?? '1000,10000,100000').split(',').map(Number).filter((n) => Number.isInteger(n) && n > 0);
  if (values['clean-only']) {
    const rows: Row[] = [];
    for (const frames of sizes) {
      const r = frames >= 100_000 ? Math.min(runs, 3) : runs;
      for (const stage of ['infer', 'clean'] as const) {
        const w = runWorker([stage, '--frames', String(frames), '--thread-count', '1', '--runs', String(r), '--model', modelDir, '--window', String(window)], 600_000);
        const msMedian = median(w.ms);
        rows.push({ stage: stage === 'infer' ? 'inference (WASM, 1 thread)' : 'foot clean-up (cleanFeet)', frames, threads: 1, msMedian, fps: (frames * 1000) / msMedian, peakRssMB: w.peakRssMB, deltaMB: w.peakRssMB - w.rssBeforeMB, runs: r, coldMs: w.coldMs, warmupRuns: w.warmupRuns });
        process.stderr.write(`  ${rows[rows.length - 1].stage.padEnd(28)} ${String(frames).padStart(7)} frames: ${f1(msMedian).padStart(8)} ms\n`);
      }
    }
    const section = cleanSection(rows);
    process.stdout.write(section + '\n');
    if (values.out) {
      const path = values.out as string;
      writeFileSync(path, spliceSection(existsSync(path) ? readFileSync(path, 'utf8') : '# Performance\n\n', 'Foot clean-up', section));
      process.stderr.write(`bench: wrote the Foot clean-up section of ${path}\n`);
    }
    return 0;
  }
  if (values['from-json']) {
    // Write --out and --readme again from a saved --json report (the text changed, not the measurements).
    const report = JSON.parse(readFileSync(values['from-json'] as string, 'utf8')) as Report;
    writeReport(report, values.out as string | undefined, values.readme as string | undefined, (s) => process.stderr.write(s + '\n'));
    return 0;
  }
  const threadList = String(values.threads ?? '1,2').split(',').map(Number).filter((n) => Number.isInteger(n) && n > 0);
  const models = modelDirs.map(modelInfo);
  const dumpRoot = mkdtempSync(join(os.tmpdir(), 'tdcn-bench-'));
  const mach = machine();
  const started = new Date().toISOString();
  const rows: Row[] = [];
  const log = (s: string) => process.stderr.write(s + '\n');
  log(`bench: models ${models.map((m) => m.name).join(', ')}, sizes ${sizes.join(', ')}, ${runs} runs, window ${window}; ${mach.cpu}, ${mach.cores} cores${pauseTraining ? '; training paused during each worker' : ''}`);
  try {
    for (const frames of sizes) {
      // Fewer runs where one run is long (the 100k-frame inference runs for many seconds).
      const r = frames >= 100_000 ? Math.min(runs, 3) : runs;
      // The stages that do not use the network run once (with the first model's process); inference and end
      // to end for every model.
      const jobs: [Stage, number, number][] = [['parse', 1, 0], ['canonicalise', 1, 0], ['fk', 1, 0]];
      models.forEach((_, k) => jobs.push(...threadList.map((t) => ['infer', t, k] as [Stage, number, number])));
      jobs.push(['clean', 1, 0], ['export', 1, 0]);
      models.forEach((_, k) => jobs.push(['e2e', 1, k]));
      for (const [stage, threads, k] of jobs) {
        const model = models[k];
        const args = ['--frames', String(frames), '--thread-count', String(threads), '--runs', String(r), '--model', modelDirs[k], '--window', String(window)];
        const dump = join(dumpRoot, String(k));
        if (stage === 'infer' && threads === threadList[0]) { mkdirSync(dump, { recursive: true }); args.push('--dump', dump); }
        const w = runWorker([stage, ...args], 600_000);
        const msMedian = median(w.ms);
        const usesModel = stage === 'infer' || stage === 'e2e';
        const row: Row = {
          stage: stage === 'infer' ? `inference (WASM, ${threads} thread${threads > 1 ? 's' : ''})` : stage === 'e2e' ? 'end to end (1 thread)' : stage === 'fk' ? 'FK' : stage === 'clean' ? 'foot clean-up (cleanFeet)' : stage === 'export' ? 'export (BVH text)' : stage,
          frames, threads, msMedian, fps: (frames * 1000) / msMedian, peakRssMB: w.peakRssMB, deltaMB: w.peakRssMB - w.rssBeforeMB, runs: r, coldMs: w.coldMs, warmupRuns: w.warmupRuns,
          model: usesModel ? model.name : undefined, e2eParts: w.e2eParts, cpuMsMedian: w.cpuMs?.length ? median(w.cpuMs) : undefined,
        };
        if (w.sessionMs) { row.sessionMsMedian = median(w.sessionMs); row.sessionFps = (frames * 1000) / row.sessionMsMedian; }
        rows.push(row);
        log(`  ${(row.stage + (row.model ? ` [${row.model}]` : '')).padEnd(40)} ${String(frames).padStart(7)} frames: ${f1(msMedian).padStart(8)} ms, ${fmtFps(row.fps).padStart(8)} frames/s, peak RSS ${f1(w.peakRssMB)} MB${row.sessionMsMedian !== undefined ? `, session alone ${f1(row.sessionMsMedian)} ms` : ''}`);
      }
    }
    const native: Record<string, Record<string, unknown> | null> = {};
    for (const [k, model] of models.entries()) {
      native[model.name] = null;
      if (values['no-native']) continue;
      const [cmd, cargs] = command(python(), [join(REPO, 'tools', 'bench', 'bench_native.py'), '--model', modelDirs[k], '--inputs', join(dumpRoot, String(k)), '--sizes', sizes.join(','),
        '--threads', threadList.join(','), '--runs', String(Math.min(runs, 3)), '--window', String(window)]);
      const r = spawnSync(cmd, cargs, { encoding: 'utf8', cwd: REPO, timeout: 1_200_000, maxBuffer: 64 * 2 ** 20, env: { ...process.env, OMP_WAIT_POLICY: 'PASSIVE' } });
      if (r.status === 0) native[model.name] = JSON.parse(r.stdout);
      else log(`bench: tools/bench/bench_native.py failed for ${model.name} (${r.error?.message ?? `exit ${r.status}`}): ${(r.stderr || '').trim().split('\n').slice(-3).join(' | ')}`);
    }
    const characterResult = runCharacter();
    if (characterResult) log(`  character target: ${f1(median(characterResult.ms))} ms (${JSON.stringify(characterResult.parts)})`);
    const command_ = `npm run bench -- ${argv.join(' ')}`.trim();
    mach.loadAverageAtEnd = os.loadavg().map((x) => x.toFixed(2)).join(' ');
    const report: Report = { characterResult, started, models, machine: mach, window, runs, rows, native, command: command_ };
    if (values.json) writeFileSync(values.json as string, JSON.stringify(report, null, 1) + '\n');
    writeReport(report, values.out as string | undefined, values.readme as string | undefined, log);
  } finally {
    rmSync(dumpRoot, { recursive: true, force: true });
  }
  return 0;
}

/** The markdown to stdout and --out (keeping the sections other commands wrote there), the summary into --readme. */
function writeReport(report: Report, outPath: string | undefined, readme: string | undefined, log: (s: string) => void): void {
  const kept = outPath && existsSync(outPath) ? keptSections(readFileSync(outPath, 'utf8')) : [];
  const md = markdown(report, kept);
  process.stdout.write(md + '\n');
  if (outPath) {
    mkdirSync(dirname(resolve(outPath)), { recursive: true });
    writeFileSync(outPath, md + '\n');
    log(`bench: wrote ${outPath}${kept.length ? ` (kept its sections from other commands: ${kept.map((k) => k.split('\n')[0].slice(3)).join('; ')})` : ''}`);
  }
  if (readme) {
    const text = readFileSync(readme, 'utf8');
    const a = text.indexOf(README_START), b = text.indexOf(README_END);
    if (a < 0 || b < a) throw new Error(`${readme} has no ${README_START} ... ${README_END} block to write the speed summary into`);
    writeFileSync(readme, text.slice(0, a + README_START.length) + '\n' + readmeSpeed(report) + '\n' + text.slice(b));
    log(`bench: wrote the speed summary of ${readme}`);
  }
}

interface NativeEntry { frames: number; threads: number; msMedian?: number; maxAbsDiffVsWasm?: number; error?: string }
interface MatmulEntry { threads: number; n: number; gflopsBest: number; gflopsMedian: number }
interface NativeReport { onnxruntime?: string; python?: string; torch?: string; flops?: { flopsPerFrame?: number; flopsPerFrameWindowed?: number; error?: string }; native?: NativeEntry[]; matmul?: MatmulEntry[] | { error: string } }
interface Report {
  characterResult: WorkerResult | null; started: string; models: ModelInfo[]; machine: Record<string, string | number>;
  window: number; runs: number; rows: Row[]; native: Record<string, Record<string, unknown> | null>; command: string;
}

/** The end-to-end rows with their parts: share of each part, and the largest part other than the network. */
function e2eBreakdown(rep: Report) {
  return rep.rows.filter((r) => r.stage.startsWith('end to end') && r.e2eParts).map((r) => {
    const p = r.e2eParts!;
    const total = p.parseMs + p.canonicaliseMs + p.networkMs + p.exportMs;
    const others: [string, number][] = [['parse', p.parseMs], ['canonicalise', p.canonicaliseMs], ['export', p.exportMs]];
    const worst = others.reduce((a, b) => (b[1] > a[1] ? b : a));
    return { row: r, p, total, worst: worst[0], worstShare: (100 * worst[1]) / total };
  });
}

/** Inference rows of one model and size, by thread count. */
function threadPairs(rep: Report) {
  const inf = rep.rows.filter((r) => r.stage.startsWith('inference'));
  const out: { model: string; frames: number; one: Row; two: Row }[] = [];
  for (const one of inf.filter((r) => r.threads === 1)) {
    const two = inf.find((r) => r.model === one.model && r.frames === one.frames && r.threads === 2);
    if (two) out.push({ model: one.model!, frames: one.frames, one, two });
  }
  return out;
}

function markdown(rep: Report, kept: string[]): string {
  const L: string[] = [];
  L.push('# Performance', '');
  L.push(`Generated by \`${rep.command}\` on ${rep.started.slice(0, 10)} (tools/bench/bench.ts; do not edit by hand; the sections after "Character target" come from the commands they name and are kept as they are when this file is regenerated).`, '');
  for (const mo of rep.models) {
    const untrained = mo.steps === 0 || /untrained/i.test(mo.note ?? '');
    if (untrained) L.push(`> **Dry run with an untrained test model (${mo.dir}, width ${mo.width ?? '?'})**: its inference numbers say nothing about the real model.`, '');
  }
  const m = rep.machine;
  const nat0 = Object.values(rep.native).find((x) => x) as NativeReport | undefined;
  L.push('## Machine', '');
  L.push(`| | |`, `|---|---|`);
  L.push(`| CPU | ${m.cpu}, ${m.cores} cores (${m.flags}) |`, `| memory | ${m.memoryGB} GB |`, `| OS | ${m.os} |`, `| Node | ${m.node}, onnxruntime-web ${m.onnxruntimeWeb} (WASM, SIMD, threaded build) |`);
  if (nat0) L.push(`| Python | ${nat0.python}, onnxruntime ${nat0.onnxruntime} (CPUExecutionProvider), torch ${nat0.torch ?? '-'} |`);
  L.push(`| load average at start, at the end | ${m.loadAverageAtStart}; ${m.loadAverageAtEnd ?? '-'} (2 cores: above 2, processes waited for a core, and wall times grow while CPU times stay) |`);
  L.push(`| models | ${rep.models.map((mo) => `${mo.dir} (${mo.name}${mo.width ? `, width ${mo.width}` : ''}${mo.causal ? ', causal' : ''}, context ${mo.padLeft} + ${mo.padRight} frames)`).join('; ')} |`, '');
  L.push('## Stages', '');
  L.push(`Generated clip: 22-joint rig, 69 channels, Frame Time 0.033333 (30 fps; tests/helpers/data.ts \`generateClip\`), retargeted onto the \`child\` preset (a 31-joint CMU rig, so export writes 31 joints). Stages: parse = parseBvh; canonicalise = units, quaternions, mapping and canonical clip; FK = forward kinematics of the 22 canonical joints; inference = \`retargeter.retarget\` (features, windowed onnxruntime-web, decoding; no resampling: the clip's 30.0003 fps is within \`SAME_RATE_TOLERANCE\` of the model's 30); foot clean-up = sourceFootContacts + cleanFeet of the copy; export = exportBvh to the target rig's BVH text; end to end = text in, text out. The stages without a model ran once; inference and end to end for every bundle. Median of ${rep.runs} runs (at most 3 at 100,000 frames) after warm-up calls that pass ${WARM_FRAMES.toLocaleString('en')} frames (at least one; V8 optimises JavaScript only after many calls); every row ran in its own Node process, whose peak RSS (resident memory, inputs included) is shown with its growth during the stage. Inference uses windows of ${rep.window} output frames with each model's context frames on each side.`, '');
  L.push('*CPU ms* is the process\'s CPU time (user + system, all its threads) over the same runs: on one thread it is the work itself, whatever else the shared machine runs (wall time above it means the process waited for a core).', '');
  L.push('| stage | model | frames | median ms | median CPU ms | frames/s | peak RSS MB | growth MB |', '|---|---|---:|---:|---:|---:|---:|---:|');
  for (const r of rep.rows) L.push(`| ${r.stage} | ${r.model ?? '-'} | ${r.frames.toLocaleString('en')} | ${f1(r.msMedian)} | ${f1(r.cpuMsMedian)} | ${fmtFps(r.fps)} | ${f1(r.peakRssMB)} | ${f1(Math.max(0, r.deltaMB))} |`);
  L.push('');
  const e2e = e2eBreakdown(rep);
  if (e2e.length) {
    L.push('## End to end by stage', '');
    L.push('The parts of the end-to-end rows above, in CPU ms (medians of each part over the same timed runs; one WASM thread): parse = parseBvh, canonicalise = importParsedBvh, network = `retargeter.retarget` (features, session, decoding), export = exportBvh; *wall* is the end-to-end row\'s median wall time. Targets (issue 20): 10,000 frames in at most 400 ms with the default model, no part but the network above 25 % of the total.', '');
    L.push('| model | frames | parse | canonicalise | network | export | total CPU ms | wall ms | largest other part |', '|---|---:|---:|---:|---:|---:|---:|---:|---|');
    for (const x of e2e) L.push(`| ${x.row.model} | ${x.row.frames.toLocaleString('en')} | ${f1(x.p.parseMs)} | ${f1(x.p.canonicaliseMs)} | ${f1(x.p.networkMs)} | ${f1(x.p.exportMs)} | ${f1(x.total)} | ${f1(x.row.msMedian)} | ${x.worst} ${pct(x.worstShare)} |`);
    L.push('');
  }
  const pairs = threadPairs(rep);
  if (pairs.length) {
    L.push('## Two threads against one', '');
    L.push('The inference rows (`retarget`) and their windowed session runs alone, one and two WASM threads (`ort.env.wasm.numThreads`), each in its own process; *outside the session* = (inference - session alone) / inference, the features, normalisation and decoding (a difference of two wall-time medians from separate processes: on a loaded machine it is noise; `npx tsx tools/bench/outside-session.ts` times the parts in CPU ms). Targets (issue 20): two threads at least 1.8x one, at most 10 % outside the session.', '');
    L.push('| model | frames | 1 thread ms | 2 threads ms | speed-up | session alone 1 / 2 threads ms | session speed-up | outside the session (1 thread) |', '|---|---:|---:|---:|---:|---:|---:|---:|');
    for (const x of pairs) {
      const s1 = x.one.sessionMsMedian ?? NaN, s2 = x.two.sessionMsMedian ?? NaN;
      L.push(`| ${x.model} | ${x.frames.toLocaleString('en')} | ${f1(x.one.msMedian)} | ${f1(x.two.msMedian)} | ${(x.one.msMedian / x.two.msMedian).toFixed(2)}x | ${f1(s1)} / ${f1(s2)} | ${(s1 / s2).toFixed(2)}x | ${pct((100 * (x.one.msMedian - s1)) / x.one.msMedian)} |`);
    }
    L.push('');
  }
  if (rep.rows.some((r) => r.stage.startsWith('foot clean-up'))) L.push(cleanSection(rep.rows.filter((r) => !r.model || r.model === rep.models[0].name)));
  // Inference against native and the machine.
  L.push('## Inference against native onnxruntime and the machine', '');
  for (const mo of rep.models) {
    const nat = rep.native[mo.name] as NativeReport | null;
    const flops = nat?.flops?.flopsPerFrame, flopsW = nat?.flops?.flopsPerFrameWindowed;
    const mm = Array.isArray(nat?.matmul) ? nat!.matmul as MatmulEntry[] : [];
    if (flops) L.push(`**${mo.name}** costs **${(flops / 1e6).toFixed(2)} MFLOP per frame** (2 x multiply-adds of its Conv/MatMul layers; ${(flopsW! / 1e6).toFixed(2)} MFLOP per output frame with ${rep.window}-frame windows, whose context frames are computed too). Measured float32 matrix-multiply peak (torch, ${mm[0]?.n ?? '?'}x${mm[0]?.n ?? '?'}) in the same run: ${mm.map((x) => `${x.gflopsBest.toFixed(0)} GFLOP/s on ${x.threads} thread${x.threads > 1 ? 's' : ''}`).join(', ') || '-'}.`, '');
    else L.push(`**${mo.name}**: native onnxruntime was not run (--no-native, or tools/bench/bench_native.py failed).`, '');
  }
  L.push('| model | frames | threads | WASM session ms | native ms | WASM speed / native | WASM GFLOP/s | native GFLOP/s | WASM % of matmul peak | max abs diff WASM vs native |', '|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|');
  for (const r of rep.rows.filter((x) => x.stage.startsWith('inference'))) {
    const nat = rep.native[r.model!] as NativeReport | null;
    const flopsW = nat?.flops?.flopsPerFrameWindowed;
    const mm = Array.isArray(nat?.matmul) ? nat!.matmul as MatmulEntry[] : [];
    const n = (nat?.native ?? []).find((x) => x.frames === r.frames && x.threads === r.threads);
    const peak = mm.find((x) => x.threads === r.threads)?.gflopsBest;
    const gW = flopsW && r.sessionMsMedian ? (flopsW * r.frames) / (r.sessionMsMedian * 1e6) : NaN;
    const gN = flopsW && n?.msMedian ? (flopsW * r.frames) / (n.msMedian * 1e6) : NaN;
    L.push(`| ${r.model} | ${r.frames.toLocaleString('en')} | ${r.threads} | ${f1(r.sessionMsMedian)} | ${f1(n?.msMedian)} | ${n?.msMedian && r.sessionMsMedian ? (n.msMedian / r.sessionMsMedian).toFixed(2) : '-'} | ${f1(gW)} | ${f1(gN)} | ${peak && Number.isFinite(gW) ? ((100 * gW) / peak).toFixed(1) + '%' : '-'} | ${n?.maxAbsDiffVsWasm !== undefined ? n.maxAbsDiffVsWasm.toExponential(1) : '-'} |`);
  }
  L.push('', '"WASM session" is the windowed onnxruntime-web runs alone (the inference rows above also build the features and decode the output); native runs the same windows of the same normalised input with onnxruntime\'s CPUExecutionProvider (tools/bench/bench_native.py) in the same run, after the WASM rows. *WASM speed / native* = native ms / WASM ms (issue 20 asks for at least 0.6). GFLOP/s = FLOPs per output frame (windowed) x frames / time.', '');
  L.push(characterSection(rep.characterResult, rep.runs, rep.window));
  for (const k of kept) L.push(k);
  L.push('## Command', '', '```sh', rep.command, '```', '', 'Options: `--models all` (every bundle in public/models with a model.json, default first; or a comma list of bundle names or folders; `--model DIR` for one), `--sizes 1000,10000,100000`, `--runs N` (default 5), `--threads 1,2`, `--window N` (default the library\'s, ' + DEFAULT_WINDOW_SIZE + '), `--out FILE` (this markdown; its sections from other commands are kept), `--json FILE` (raw numbers), `--readme README.md` (the speed summary between its `' + README_START + '` markers), `--no-native`, `--pause-training` (each worker process runs inside scripts/with-training-paused.sh), `--character FILE` (default: the first of ../shared/characters/valid), `--character-only`, `--clean-only` (the foot clean-up against inference only, replacing that section). The two CPU cores of this machine are shared; run it on a quiet machine.');
  return L.join('\n');
}

/** The README's speed summary (between its bench markers), from the same report. */
function readmeSpeed(rep: Report): string {
  const first = rep.models[0].name;
  const at = (stage: string, frames: number, model?: string) => rep.rows.find((r) => r.stage === stage && r.frames === frames && (model === undefined || r.model === model));
  const sizes = [...new Set(rep.rows.map((r) => r.frames))].sort((a, b) => a - b);
  const F = sizes.includes(10_000) ? 10_000 : sizes[sizes.length - 1];
  // One thread: frames per second of CPU time where measured (the work, whatever else the machine ran), else of wall time.
  const fps = (stage: string, model?: string) => { const r = at(stage, F, model); return fmtFps(r ? (r.frames * 1000) / (r.cpuMsMedian ?? r.msMedian) : NaN); };
  const e2e = e2eBreakdown(rep).filter((x) => x.row.frames === F);
  const pairs = threadPairs(rep).filter((x) => x.frames === F);
  const nat = (model: string, threads: number) => {
    const n = ((rep.native[model] as NativeReport | null)?.native ?? []).find((x) => x.frames === F && x.threads === threads);
    const w = at(`inference (WASM, ${threads} thread${threads > 1 ? 's' : ''})`, F, model);
    return n?.msMedian && w?.sessionMsMedian ? (n.msMedian / w.sessionMsMedian).toFixed(2) : '-';
  };
  const L: string[] = [];
  L.push(`Speed on this shared 2-core machine (\`${rep.command}\`, ${rep.started.slice(0, 10)}, load average ${rep.machine.loadAverageAtStart} at the start; docs/PERFORMANCE.md has every row), medians at ${F.toLocaleString('en')} frames of a 30 fps clip onto the \`child\` preset, one WASM thread unless said, in frames per second of CPU time: parse ${fps('parse')} frames/s, canonicalise ${fps('canonicalise')}, FK ${fps('FK')}, export (BVH text) ${fps('export (BVH text)')}.`);
  for (const mo of rep.models) {
    const x = e2e.find((y) => y.row.model === mo.name);
    const p = pairs.find((y) => y.model === mo.name);
    const inf = at('inference (WASM, 1 thread)', F, mo.name);
    L.push(`\`${mo.name}\`: inference ${fps('inference (WASM, 1 thread)', mo.name)} frames/s${p ? ` (two threads ${(p.one.msMedian / p.two.msMedian).toFixed(2)}x one in wall time)` : ''}, its session at ${nat(mo.name, 1)} of native onnxruntime's speed (wall times, both under the same load); end to end (BVH text in, BVH text out) ${x ? `${f1(x.total)} ms of CPU (${f1(x.row.msMedian)} ms wall), of which the network ${f1(x.p.networkMs)} ms and the largest other part ${x.worst} (${pct(x.worstShare)})` : '-'}.`);
  }
  const clean = at('foot clean-up (cleanFeet)', F), inf1 = at('inference (WASM, 1 thread)', F, first);
  if (clean && inf1) L.push(`The foot clean-up (\`--clean-feet\`) costs ${pct((100 * clean.msMedian) / inf1.msMedian)} of the network's time.`);
  if (rep.characterResult) L.push(`An avatar GLB as the target of the page's 600-frame sample, read to written: ${f1(median(rep.characterResult.ms))} ms (\`${first}\`).`);
  return L.join(' ');
}

const invoked = process.argv[1] && resolve(process.argv[1]) === SELF;
if (invoked) {
  main(process.argv.slice(2)).then((code) => { process.exitCode = code; }, (e) => {
    process.stderr.write(`bench: ${e instanceof Error ? e.stack ?? e.message : String(e)}\n`);
    process.exitCode = 1;
  });
}
