/**
 * `npm run evaluate`: is the motion right? The evaluation protocol (docs/ARCHITECTURE.md) on any folder of motion files.
 *
 *   npm run evaluate -- --sources DIR [--targets presets,sources,DIR,FILE.bvh,PRESET] [--model default|cmu|DIR]
 *                       [--methods tdcn,copy,tdcn-clean,copy-clean,three,three-aligned] [--out report.json]
 *                       [--max-frames N]
 *                       [--window N] [--threads N] [--no-uniform] [--no-cycle] [--plots DIR] [--plot-target NAME]
 *                       [--plot-clips N] [--plots-data FILE] [--quiet]
 *
 * For every motion file under DIR (recursively: BVH, FBX, glTF/GLB with animations, VRMA, read by importMotion;
 * any rig the library maps, any length) and every target (the presets,
 * the skeletons of the other clips in DIR, the BVH files of a target folder), each method retargets the clip:
 * - `tdcn`: the network (public/models/default, or --model DIR), onnxruntime-web WASM under Node;
 * - `copy`: the classical reference (docs/ARCHITECTURE.md) (canonical rotations copied, root x hip-height ratio);
 * - `three`: three.js SkeletonUtils.retargetClip with names mapped and the hip scaled by the hip-height ratio;
 * - `three-aligned`: the same plus `localOffsets` for the rest-pose difference (tools/eval/three-retarget.ts);
 * - `tdcn-clean`, `copy-clean`: those outputs after the library's contact-aware foot clean-up (cleanFeet,
 *   src/retarget/cleanfeet.ts: pinned contacts, floor, leg IK; an option, not part of the paper), with the
 *   source's contacts.
 * Metrics (tools/eval/core.ts): MSE_h short/long against copy, foot skate, uniform-scale error (targets = the
 * source x 0.5, 0.8, 1.25, 1.5), cycle error A -> B -> A, smoothness; per clip, per target and averaged. A
 * markdown table goes to stdout, the JSON report (schema in README.md, "Evaluation"; one line per row,
 * tools/eval/results-json.ts) to --out. A file that cannot be read or mapped is listed under `skipped` with the
 * reason and the run goes on; so is a (clip,
 * target, method) a method fails on, including a three.js run that prints a warning or whose output stands still
 * while the source moves (tools/eval/three-retarget.ts). Targets with the source's own skeleton are left out, and targets with
 * the same skeleton as an earlier one are merged (`targets[].aliases`).
 */
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { basename, dirname, join, relative, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import {
  CANONICAL_JOINTS, TARGET_PRESETS, UNIFORM_SCALES, createRetargeter, decodeBvhBytes, height, hipHeight as hipHeightOf,
  importMotion, loadBundle, motionPositions, parseBvh, presetRig, retargetMotion, rigFromBvh, scaleRig, sourceFootContacts,
  writeBvh, type BvhFile, type CanonicalRig, type CleanFeetOptions, type Method as PipelineMethod, type Motion,
  type MotionSource, type NetworkRetargeter, type RetargetResult, type Retargeter, type Skeleton, type SourceFootContacts,
} from '../../src/index.js';
import {
  definitions, pairContext, pairMetrics, scaledSkeleton, summariseBy, summariseMethods, type ClipRow, type MethodSummary,
  type PairContext,
} from './core.js';
import { markdownTables } from './markdown.js';
import { loadAsfAmc } from '../../src/cli/asf.js';
import { resultsJson } from './results-json.js';
import { loadThreeSource, threeRetarget, type ThreeSource } from './three-retarget.js';

export const REPO = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
export const DEFAULT_MODEL = join(REPO, 'public', 'models', 'default');

/** `--model`: a bundled model's name (`default`, `cmu`: a folder of public/models, as the CLI's `--model`) or a path. */
export function modelDirOf(spec: string | undefined): string {
  if (spec === undefined) return DEFAULT_MODEL;
  const named = join(REPO, 'public', 'models', spec);
  return /^[A-Za-z0-9_-]+$/.test(spec) && existsSync(join(named, 'model.json')) ? named : spec;
}
export const ALL_METHODS = ['tdcn', 'copy', 'tdcn-clean', 'copy-clean', 'three', 'three-aligned'] as const;
export type Method = (typeof ALL_METHODS)[number];

export interface EvaluateOptions {
  /** Folder of source BVH files (searched recursively). */
  sources: string;
  /** Target specs: 'presets', 'sources' (the other clips' skeletons), a preset name, a folder or a .bvh file. */
  targets?: string[];
  /** Model bundle folder for `tdcn` (default public/models/default). */
  model?: string;
  methods?: readonly Method[];
  /** Cut every source to its first N frames (quick runs). */
  maxFrames?: number;
  /** tdcn inference window (model-fps frames). */
  window?: number;
  /** WASM threads for tdcn (default 1). */
  threads?: number;
  /** Uniform-scale rows (default true) and the scales (default 0.5, 0.8, 1.25, 1.5). */
  uniform?: boolean;
  scales?: readonly number[];
  /** Cycle error A -> B -> A for tdcn and copy (default true). */
  cycle?: boolean;
  /** Collect the series tools/eval/plots.py draws, for this many clips onto this target. */
  plotClips?: number;
  plotTarget?: string;
  /** Progress lines (stderr). */
  log?: (line: string) => void;
  /** Options of the clean-up for `tdcn-clean` and `copy-clean` (default: the library's defaults). */
  cleanFeet?: CleanFeetOptions;
}

export interface SkippedEntry { file: string; reason: string; target?: string; method?: string }

export interface TargetInfo { name: string; from: 'preset' | 'clip' | 'file'; file?: string; height: number; hipHeight: number; aliases: string[] }

export interface ModelInfo {
  dir: string; name?: string; steps?: number; codeVersion?: string; note?: string; sha256?: string; fps?: number;
  untrained?: boolean; error?: string;
}

export interface PlotSeries {
  file: string; target: string; fps: number; frames: number;
  /** Root (x, z) per frame per method, cm, frame 0 moved onto the copy's; 'source' is the source clip itself. */
  root: Record<string, [number, number][]>;
  /** World y (cm) of LeftFoot and LeftToeBase per method (not aligned). */
  foot: Record<string, { LeftFoot: number[]; LeftToeBase: number[] }>;
  /** Source contacts of LeftFoot and LeftToeBase (0/1 per frame). */
  contacts: { LeftFoot: number[]; LeftToeBase: number[] };
  heights: { source: number; target: number };
}

export interface EvaluateReport {
  format: 'tdcn-retarget-evaluate';
  formatVersion: 1;
  created: string;
  model: ModelInfo | null;
  methods: Record<string, MethodSummary>;
  clips: ClipRow[];
  skipped: SkippedEntry[];
  sources: { file: string; frames: number; fps: number; units: string; joints: number; virtual: string[]; height: number }[];
  targets: TargetInfo[];
  per_target: ReturnType<typeof summariseBy>;
  per_clip: ReturnType<typeof summariseBy>;
  options: Record<string, unknown>;
  definitions: Record<string, string | number>;
  seconds: number;
  plots?: PlotSeries[];
}

/** A source clip: the neutral source, and for a BVH file its text (the three.js baselines read BVH only). */
interface Source { file: string; imp: MotionSource; text: string | null }
interface Target extends TargetInfo { rig: CanonicalRig }

/** The motion files `--sources` reads (every format the library reads; an .amc takes the one .asf in its folder). */
export const MOTION_FILE = /\.(bvh|fbx|glb|gltf|vrma|amc)$/i;

/** Every *.bvh under a folder (sorted), or the file itself. */
export function listBvh(path: string): string[] {
  return listFiles(path, /\.bvh$/i);
}

/** Every motion file under a folder (sorted), or the file itself. */
export function listMotionFiles(path: string): string[] {
  return listFiles(path, MOTION_FILE);
}

function listFiles(path: string, pattern: RegExp): string[] {
  const st = statSync(path);
  if (st.isFile()) return [path];
  const out: string[] = [];
  const walk = (d: string) => {
    for (const e of readdirSync(d, { withFileTypes: true }).sort((a, b) => a.name.localeCompare(b.name))) {
      const p = join(d, e.name);
      if (e.isDirectory()) walk(p);
      else if (pattern.test(e.name)) out.push(p);
    }
  };
  walk(path);
  return out;
}

/** The first `n` frames of a parsed BVH. */
function cutBvh(bvh: BvhFile, n: number): BvhFile {
  if (bvh.frameCount <= n) return bvh;
  return { ...bvh, frameCount: n, values: bvh.values.slice(0, n * bvh.channelCount) };
}

function reason(e: unknown): string {
  const msg = e instanceof Error ? e.message : String(e);
  return msg.split('\n')[0];
}

/** Whether two canonical skeletons have the same offsets (cm, to `tol`) below the root. */
export function sameSkeleton(a: Skeleton, b: Skeleton, tol = 1e-3): boolean {
  if (a.offsets.length !== b.offsets.length) return false;
  for (let i = 3; i < a.offsets.length; i++) if (Math.abs(a.offsets[i] - b.offsets[i]) > tol) return false;
  return true;
}

/** A file's label in the report: its path below the folder given (the file name when a file was given). */
function label(root: string, path: string): string {
  return statSync(root).isFile() ? basename(path) : relative(root, path).split('\\').join('/');
}

/** The first `n` frames of a motion. */
function cutMotion(m: Motion, n: number): Motion {
  if (m.frameCount <= n) return m;
  const J = m.skeleton.names.length;
  return {
    ...m, frameCount: n, rotations: m.rotations.slice(0, n * J * 4), rootPositions: m.rootPositions.slice(0, n * 3),
    translations: m.translations?.slice(0, n * J * 3),
  };
}

async function loadSources(dir: string, maxFrames: number | undefined, skipped: SkippedEntry[], log: (s: string) => void): Promise<Source[]> {
  const out: Source[] = [];
  for (const path of listMotionFiles(dir)) {
    const file = label(dir, path);
    try {
      const bytes = new Uint8Array(readFileSync(path));
      let imp = /\.amc$/i.test(path)
        ? await loadAsfAmc(path, bytes, {}, (p) => new Uint8Array(readFileSync(p)), () => {}).then((m) => ({ ...m, fileName: file }))
        : await importMotion(bytes, { fileName: file });
      let text: string | null = null;
      if (imp.bvh) {
        const cut = maxFrames !== undefined && imp.bvh.frameCount > maxFrames;
        text = cut ? writeBvh(cutBvh(imp.bvh, maxFrames)) : decodeBvhBytes(bytes);
      }
      if (maxFrames !== undefined && imp.clip.frameCount > maxFrames) {
        imp = { ...imp, clip: cutMotion(imp.clip, maxFrames), fileMotion: cutMotion(imp.fileMotion, maxFrames) };
      }
      if (imp.clip.frameCount < 3) throw new Error(`${file}: ${imp.clip.frameCount} frames; at least 3 are needed`);
      out.push({ file, imp, text });
      log(`source ${file}: ${imp.format}, ${imp.clip.frameCount} frames at ${+imp.clip.fps.toFixed(3)} fps, ${imp.units}`);
    } catch (e) {
      skipped.push({ file, reason: reason(e) });
      log(`skipped ${file}: ${reason(e)}`);
    }
  }
  return out;
}

function loadTargets(specs: string[], sources: Source[], skipped: SkippedEntry[]): Target[] {
  const list: Target[] = [];
  const info = (name: string, from: Target['from'], rig: CanonicalRig, file?: string): Target => ({
    name, from, file, rig, height: height(rig.skeleton), hipHeight: hipHeightOf(rig.skeleton), aliases: [],
  });
  for (const spec of specs) {
    if (spec === 'presets') {
      for (const p of TARGET_PRESETS) list.push(info(`preset:${p.name}`, 'preset', presetRig(p.name)));
    } else if (spec === 'sources') {
      for (const s of sources) list.push(info(`skeleton:${basename(s.file)}`, 'clip', s.imp.rig, s.file));
    } else if (TARGET_PRESETS.some((p) => p.name === spec)) {
      list.push(info(`preset:${spec}`, 'preset', presetRig(spec)));
    } else if (existsSync(spec)) {
      for (const path of listBvh(spec)) {
        const file = label(spec, path);
        try {
          const bvh = parseBvh(readFileSync(path, 'utf8'), { fileName: file });
          list.push(info(`skeleton:${basename(file)}`, 'file', rigFromBvh(bvh, { fileName: file }), file));
        } catch (e) {
          skipped.push({ file, reason: `target: ${reason(e)}` });
        }
      }
    } else {
      skipped.push({ file: spec, reason: `target '${spec}' is neither a preset (${TARGET_PRESETS.map((p) => p.name).join(', ')}), 'presets', 'sources', a folder nor a BVH file` });
    }
  }
  // Merge targets with the same skeleton (the first name wins; the others are listed as aliases).
  const out: Target[] = [];
  for (const t of list) {
    const hit = out.find((o) => sameSkeleton(o.rig.skeleton, t.rig.skeleton));
    if (hit) { if (hit.name !== t.name && !hit.aliases.includes(t.name)) hit.aliases.push(t.name); } else out.push(t);
  }
  return out;
}


async function modelInfo(dir: string): Promise<{ info: ModelInfo; retargeterFactory: (threads: number) => Promise<Retargeter> }> {
  const bundle = await loadBundle(dir);
  const m = bundle.meta;
  const training = (m.training ?? {}) as Record<string, unknown>;
  const note = typeof training.note === 'string' ? training.note : undefined;
  const steps = typeof training.steps === 'number' ? training.steps : undefined;
  const info: ModelInfo = {
    dir: relative(process.cwd(), dir) || dir, name: m.name, steps, note, fps: m.fps,
    codeVersion: typeof training.codeVersion === 'string' ? training.codeVersion : undefined,
    sha256: m.onnx.sha256,
    untrained: steps === 0 || /untrained/i.test(note ?? ''),
  };
  return { info, retargeterFactory: (threads) => createRetargeter(bundle, { executionProviders: ['wasm'], numThreads: threads }) };
}

const round = (x: number, d = 6) => (Number.isFinite(x) ? Math.round(x * 10 ** d) / 10 ** d : x);

function roundRow<T extends object>(r: T): T {
  const o: Record<string, unknown> = {};
  for (const [k, v] of Object.entries(r)) {
    o[k] = typeof v === 'number' ? round(v) : Array.isArray(v) ? v.map((x) => (typeof x === 'number' ? round(x) : x)) : v;
  }
  return o as T;
}

function plotSeries(src: Source, target: string, ctx: PairContext, outputs: Record<string, Float32Array>): PlotSeries {
  const F = ctx.frames, Jn = CANONICAL_JOINTS.length;
  const lf = CANONICAL_JOINTS.indexOf('LeftFoot'), lt = CANONICAL_JOINTS.indexOf('LeftToeBase');
  const all: Record<string, Float32Array> = { source: ctx.sourcePositions, copy: ctx.refPositions, ...outputs };
  const root: PlotSeries['root'] = {}, foot: PlotSeries['foot'] = {};
  for (const [name, p] of Object.entries(all)) {
    // Each method's frame-0 root is moved horizontally onto the copy's (as MSE_h aligns them); heights are
    // left as they are (the floor matters for the foot plot). The source stays as it is.
    const d = name === 'source' ? [0, 0, 0] : [ctx.refPositions[0] - p[0], 0, ctx.refPositions[2] - p[2]];
    root[name] = [];
    foot[name] = { LeftFoot: [], LeftToeBase: [] };
    for (let f = 0; f < F; f++) {
      const o = f * Jn * 3;
      root[name].push([round(p[o] + d[0], 2), round(p[o + 2] + d[2], 2)]);
      foot[name].LeftFoot.push(round(p[o + lf * 3 + 1] + d[1], 2));
      foot[name].LeftToeBase.push(round(p[o + lt * 3 + 1] + d[1], 2));
    }
  }
  const contacts = { LeftFoot: [] as number[], LeftToeBase: [] as number[] };
  for (let f = 0; f < F; f++) { contacts.LeftFoot.push(ctx.contacts[f * 4]); contacts.LeftToeBase.push(ctx.contacts[f * 4 + 1]); }
  return { file: src.file, target, fps: ctx.fps, frames: F, root, foot, contacts, heights: { source: ctx.sourceHeight, target: ctx.targetHeight } };
}

/**
 * Run the evaluation (see the module notes). Every method goes through the library's one pipeline
 * (`retargetMotion`); the three.js baselines are the exception, as they are the outside reference.
 */
export async function runEvaluate(opts: EvaluateOptions): Promise<EvaluateReport> {
  const t0 = performance.now();
  const log = opts.log ?? (() => {});
  const methods = [...(opts.methods ?? ALL_METHODS)];
  const skipped: SkippedEntry[] = [];
  const sources = await loadSources(opts.sources, opts.maxFrames, skipped, log);
  const targets = loadTargets(opts.targets ?? ['presets', 'sources'], sources, skipped);
  const scales = opts.uniform === false ? [] : [...(opts.scales ?? UNIFORM_SCALES)];
  const doCycle = opts.cycle !== false;

  let model: ModelInfo | null = null;
  let retargeter: Retargeter | null = null;
  if (methods.some((m) => m.startsWith('tdcn'))) {
    const dir = resolve(modelDirOf(opts.model));
    try {
      const m = await modelInfo(dir);
      model = m.info;
      retargeter = await m.retargeterFactory(opts.threads ?? 1);
    } catch (e) {
      model = { dir: relative(process.cwd(), dir) || dir, error: reason(e) };
      skipped.push({ file: model.dir, method: 'tdcn', reason: `cannot load the model: ${reason(e)}` });
      for (const m of ['tdcn', 'tdcn-clean'] as const) if (methods.includes(m)) methods.splice(methods.indexOf(m), 1);
      log(`tdcn left out: cannot load the model ${dir}: ${reason(e)}`);
    }
  }

  const rows: ClipRow[] = [];
  const plots: PlotSeries[] = [];
  const plotTarget = opts.plotTarget ?? (targets.some((t) => t.name === 'preset:child') ? 'preset:child' : targets[0]?.name);
  let plotted = 0;

  for (const src of sources) {
    const clip = src.imp.clip;
    const sourcePositions = motionPositions(clip);
    let three: ThreeSource | null = null;
    let threeError: string | null = null;
    if (methods.some((m) => m.startsWith('three'))) {
      if (src.text === null) threeError = `the three.js baselines read BVH sources only (this is ${src.imp.format})`;
      else try { three = loadThreeSource(src.text, src.imp.rig, src.imp.scale, [clip.rootPositions[0], clip.rootPositions[1], clip.rootPositions[2]]); } catch (e) { threeError = reason(e); }
    }
    type Job = { target: string; kind: 'target' | 'uniform'; scale?: number; skeleton: Skeleton; rig: CanonicalRig };
    const jobs: Job[] = [];
    for (const t of targets) {
      if (sameSkeleton(t.rig.skeleton, clip.skeleton)) continue;
      jobs.push({ target: t.name, kind: 'target', skeleton: t.rig.skeleton, rig: t.rig });
    }
    for (const s of scales) {
      jobs.push({ target: `source x${s}`, kind: 'uniform', scale: s, skeleton: scaledSkeleton(clip.skeleton, s), rig: scaleRig(src.imp.rig, { height: s }, `${src.file} x${s}`) });
    }
    let contacts: Uint8Array | undefined;
    let feet: SourceFootContacts | undefined; // the clean-up's view of the same contacts
    for (const job of jobs) {
      const ctx = pairContext(clip, job.skeleton, { uniformScale: job.scale, sourcePositions, contacts });
      contacts = ctx.contacts;
      feet ??= sourceFootContacts(clip, sourcePositions, contacts);
      const outputs: Record<string, Float32Array> = {};
      // The network runs once per pair: tdcn and tdcn-clean share its output through this cache.
      let tdcnRun: Promise<RetargetResult> | null = null;
      const network: NetworkRetargeter = { retarget: (c, t, o) => (tdcnRun ??= retargeter!.retarget(c, t, o)) };
      const run = (method: PipelineMethod, clean: boolean) => retargetMotion(clip, job.skeleton, {
        method, retargeter: network, window: opts.window, cleanFeet: clean ? (opts.cleanFeet ?? true) : false, contacts: feet,
      });
      for (const method of methods) {
        const label = { file: src.file, target: job.target, method };
        try {
          let positions: Float32Array;
          let cycle: Float32Array | null = null;
          let ms: number;
          if (method === 'copy') {
            const r = await run('copy', false); // timed again here; ctx holds the same result (the reference)
            positions = ctx.refPositions;
            ms = r.ms;
            if (doCycle && job.kind === 'target') cycle = motionPositions((await retargetMotion(ctx.copy, clip.skeleton, { method: 'copy' })).motion);
          } else if (method === 'copy-clean' || method === 'tdcn-clean') {
            const ran = tdcnRun !== null, tl = performance.now();
            const r = await run(method === 'copy-clean' ? 'copy' : 'tdcn', true);
            positions = motionPositions(r.motion);
            // the method plus the clean-up; a network output computed earlier for `tdcn` counts with its own time
            ms = performance.now() - tl + (method === 'tdcn-clean' && ran ? r.ms : 0);
          } else if (method === 'tdcn') {
            const r = await run('tdcn', false);
            positions = motionPositions(r.motion);
            ms = r.ms;
            if (doCycle && job.kind === 'target') {
              const back = await retargetMotion(r.motion, clip.skeleton, { method: 'tdcn', retargeter: retargeter!, window: opts.window });
              cycle = motionPositions(back.motion);
            }
          } else {
            if (!three) throw new Error(threeError ?? 'three.js could not read the source');
            const r = threeRetarget(three, job.rig, { restAlign: method === 'three-aligned' });
            if (r.positions.length !== ctx.refPositions.length) throw new Error(`three.js returned ${r.positions.length / 66} frames for ${ctx.frames}`);
            positions = r.positions;
            ms = r.ms;
          }
          outputs[method] = positions;
          const m = pairMetrics(ctx, positions, cycle);
          rows.push(roundRow({
            file: src.file, frames: ctx.frames, fps: round(ctx.fps, 4), target: job.target, kind: job.kind,
            ...(job.scale !== undefined ? { scale: job.scale } : {}), method, ms: round(ms, 1), ...m,
          }));
        } catch (e) {
          skipped.push({ ...label, reason: reason(e) });
          log(`skipped ${src.file} -> ${job.target} (${method}): ${reason(e)}`);
        }
      }
      if (job.kind === 'target' && job.target === plotTarget && plotted < (opts.plotClips ?? 3)) {
        plots.push(plotSeries(src, job.target, ctx, outputs));
        plotted++;
      }
      const last = rows.filter((r) => r.file === src.file && r.target === job.target);
      log(`${src.file} -> ${job.target}: ${last.map((r) => `${r.method} ${r.kind === 'uniform' ? `err ${r.uniform_scale_err?.toExponential(2)}` : `MSE_h ${r.mse_h_long.toPrecision(3)}`}`).join(', ')}`);
    }
  }
  await retargeter?.dispose();

  const report: EvaluateReport = {
    format: 'tdcn-retarget-evaluate', formatVersion: 1, created: new Date().toISOString(),
    model,
    methods: summariseMethods(rows, methods),
    clips: rows,
    skipped,
    sources: sources.map((s) => ({
      file: s.file, frames: s.imp.clip.frameCount, fps: round(s.imp.clip.fps, 4), units: s.imp.units,
      format: s.imp.format, joints: s.imp.fileMotion.skeleton.names.length, virtual: s.imp.rig.report.virtual, height: round(height(s.imp.clip.skeleton), 3),
    })),
    targets: targets.map(({ rig: _rig, ...t }) => ({ ...t, height: round(t.height, 3), hipHeight: round(t.hipHeight, 3) })),
    per_target: summariseBy(rows, 'target', methods),
    per_clip: summariseBy(rows, 'file', methods),
    options: {
      sources: opts.sources, targets: opts.targets ?? ['presets', 'sources'], methods, maxFrames: opts.maxFrames ?? null,
      window: opts.window ?? null, threads: opts.threads ?? 1, scales, cycle: doCycle,
    },
    definitions: definitions(),
    seconds: round((performance.now() - t0) / 1000, 1),
  };
  // Summaries are rounded like the rows.
  for (const m of Object.keys(report.methods)) {
    const s = report.methods[m] as unknown as Record<string, unknown>;
    for (const [k, v] of Object.entries(s)) if (typeof v === 'number') s[k] = round(v);
    s.per_joint_mse_h = Object.fromEntries(Object.entries(report.methods[m].per_joint_mse_h).map(([k, v]) => [k, round(v)]));
    s.per_joint_pose_mse_h = Object.fromEntries(Object.entries(report.methods[m].per_joint_pose_mse_h).map(([k, v]) => [k, round(v)]));
  }
  if (plots.length) report.plots = plots;
  return report;
}

/**
 * What `--out` keeps: the report without the rows' per-joint lists (44 numbers a row; their means over the rows
 * are `methods.<method>.per_joint_mse_h` and `per_joint_pose_mse_h`, which the figures draw).
 */
export function reportFile(report: EvaluateReport): EvaluateReport {
  const clips = report.clips.map(({ per_joint_mse_h: _pj, per_joint_pose_mse_h: _pp, ...row }) => row);
  return { ...report, clips };
}

// ------------------------------------------------------------------------------------------------ the command

const USAGE = `usage: npm run evaluate -- --sources DIR [--targets presets,sources,DIR,FILE.bvh,PRESET] [--model default|cmu|DIR]
       [--methods ${ALL_METHODS.join(',')}] [--out report.json] [--max-frames N] [--window N] [--threads N]
       [--no-uniform] [--no-cycle] [--plots DIR] [--plot-target NAME] [--plot-clips N] [--plots-data FILE] [--quiet]`;

function python(): string {
  const venv = join(REPO, '.venv', 'bin', 'python');
  return existsSync(venv) ? venv : 'python3';
}

export async function main(argv: string[]): Promise<number> {
  let values: Record<string, string | boolean | string[] | undefined>;
  try {
    values = parseArgs({
      args: argv, allowPositionals: false, strict: true,
      options: {
        sources: { type: 'string' }, targets: { type: 'string', multiple: true }, model: { type: 'string' },
        methods: { type: 'string' }, out: { type: 'string', short: 'o' }, 'max-frames': { type: 'string' },
        window: { type: 'string' }, threads: { type: 'string' }, 'no-uniform': { type: 'boolean' },
        'no-cycle': { type: 'boolean' }, plots: { type: 'string' }, 'plot-target': { type: 'string' },
        'plot-clips': { type: 'string' }, 'plots-data': { type: 'string' }, quiet: { type: 'boolean', short: 'q' },
        help: { type: 'boolean', short: 'h' },
      },
    }).values;
  } catch (e) {
    process.stderr.write(`evaluate: ${reason(e)}\n${USAGE}\n`);
    return 2;
  }
  if (values.help) { process.stdout.write(USAGE + '\n'); return 0; }
  const usage = (msg: string) => { process.stderr.write(`evaluate: ${msg}\n${USAGE}\n`); return 2; };
  if (typeof values.sources !== 'string') return usage('--sources DIR is required');
  if (!existsSync(values.sources)) return usage(`--sources ${values.sources}: no such file or folder`);
  const int = (name: string): number | undefined => {
    const v = values[name];
    if (v === undefined) return undefined;
    const n = Number(v);
    if (!Number.isInteger(n) || n <= 0) throw new Error(`--${name} must be a positive integer`);
    return n;
  };
  let methods: Method[] | undefined;
  if (typeof values.methods === 'string') {
    methods = values.methods.split(',').map((s) => s.trim()).filter(Boolean) as Method[];
    const bad = methods.filter((m) => !(ALL_METHODS as readonly string[]).includes(m));
    if (bad.length) return usage(`unknown method(s) ${bad.join(', ')} (known: ${ALL_METHODS.join(', ')})`);
  }
  let opts: EvaluateOptions;
  try {
    opts = {
      sources: values.sources,
      targets: (values.targets as string[] | undefined)?.flatMap((t) => t.split(',')).map((s) => s.trim()).filter(Boolean),
      model: values.model as string | undefined, methods,
      maxFrames: int('max-frames'), window: int('window'), threads: int('threads'),
      uniform: !values['no-uniform'], cycle: !values['no-cycle'],
      plotClips: int('plot-clips'), plotTarget: values['plot-target'] as string | undefined,
      log: values.quiet ? undefined : (s) => process.stderr.write(s + '\n'),
    };
  } catch (e) {
    return usage(reason(e));
  }
  const report = await runEvaluate(opts);
  const model = report.model;
  const header = [
    `# Evaluation: ${report.sources.length} clips, ${report.targets.length} targets, methods ${Object.keys(report.methods).join(', ')} (${report.seconds} s)`,
    model ? `model: ${model.dir}${model.name ? ` (${model.name}, ${model.steps ?? '?'} steps)` : ''}${model.untrained ? ' -- UNTRAINED: a dry run, the tdcn numbers mean nothing' : ''}${model.error ? ` -- not loaded: ${model.error}` : ''}` : 'model: none (tdcn not run)',
    '',
  ];
  process.stdout.write(header.join('\n') + markdownTables(report) + '\n');
  const plotsDir = values.plots as string | undefined;
  const { plots, ...rest } = report;
  if (values.out) {
    const out = values.out as string;
    mkdirSync(dirname(resolve(out)), { recursive: true });
    writeFileSync(out, resultsJson(reportFile(rest)) + '\n');
    process.stderr.write(`evaluate: report -> ${out}\n`);
  }
  if (plotsDir) {
    if (!plots?.length) {
      process.stderr.write(`evaluate: no plot series (target '${opts.plotTarget ?? 'preset:child'}' not evaluated); no plots\n`);
    } else {
      mkdirSync(plotsDir, { recursive: true });
      // The series (every frame of a few clips) go to --plots-data when given, else to a temporary file.
      const keep = values['plots-data'] as string | undefined;
      const tmp = keep ? null : mkdtempSync(join(tmpdir(), 'tdcn-plots-'));
      const dataPath = keep ?? join(tmp!, 'plots.json');
      writeFileSync(dataPath, JSON.stringify({ model: rest.model, methods: rest.methods, per_target: rest.per_target, plots }) + '\n');
      const r = spawnSync(python(), [join(REPO, 'tools', 'eval', 'plots.py'), '--data', dataPath, '--out-dir', plotsDir], {
        stdio: ['ignore', 'inherit', 'inherit'], env: { ...process.env, OMP_WAIT_POLICY: 'PASSIVE', MPLBACKEND: 'Agg' },
      });
      if (tmp) rmSync(tmp, { recursive: true, force: true });
      if (r.status !== 0) process.stderr.write(`evaluate: tools/eval/plots.py failed (${r.error?.message ?? `exit ${r.status}`}); the report is complete\n`);
    }
  }
  return 0;
}

const invoked = process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url);
if (invoked) {
  main(process.argv.slice(2)).then((code) => { process.exitCode = code; }, (e) => {
    process.stderr.write(`evaluate: ${e instanceof Error ? e.stack ?? e.message : String(e)}\n`);
    process.exitCode = 1;
  });
}
