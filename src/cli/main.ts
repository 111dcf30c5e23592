#!/usr/bin/env node
/**
 * The tdcn-retarget command line.
 *
 *   tdcn-retarget inspect SRC|CHARACTER.glb [--json] [--positions] [--clip C] [--units U] [--map CANON=FILEJOINT ...]
 *   tdcn-retarget retarget SRC --target TGT.bvh|CHARACTER.glb|PRESET -o OUT.bvh|OUT.glb|OUT.vrma [--method tdcn|copy] [--model default|cmu|DIR] [--clean-feet]
 *   tdcn-retarget batch SRC_DIR --target T -o OUT_DIR [--jobs N] ...
 * SRC is any motion file the library reads (BVH, FBX, glTF/GLB with animations, VRMA), chosen by content,
 * or an ASF/AMC pair (CLIP.amc --asf SKEL.asf, see src/cli/asf.ts).
 *                          [--units U] [--map ...] [--target-units U] [--target-map ...] [--force]
 *   tdcn-retarget canonical SRC.bvh --out OUT.json [--units U]      (used by `python -m training prepare`)
 *   tdcn-retarget presets
 *
 * Errors go to stderr as one line naming the file and the problem; the exit code is 1 (2 for usage errors).
 * Nothing the user has is lost: an output is written to a temporary file next to it and renamed over it only
 * when complete, never over the source or target file (unless --force), and its folder is checked first.
 */
import { realpathSync, statSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { parseArgs, type ParseArgsConfig } from 'node:util';
import { isMainThread } from 'node:worker_threads';
import { cmdBatch, cmdCanonicalMany } from './batch.js';
import { cmdStream } from './stream.js';
import {
  CHARACTER_FILE, FileError, MOTION_FILE, UNITS, UsageError, about, canonicalClipJson, canonicalJointPositions, checkOutput,
  isPreset, load, loadCharacter, mapOption, modelDirOf, named, nested, readLimited, round, targetRig, unitsOption, writeAtomic,
} from './files.js';
import type { AsfPair } from './asf.js';
import {
  BundleError, BvhError, GltfError, METHODS, MappingError, NonFiniteError, SourceError, TARGET_PRESETS,
  addAnimationToGltf, createRetargeter, exportBvh, height, hipHeight, JOINT_COUNT, loadBundle, presetRig, retargetMotion,
  sniffFormat, writeVrma, type Method, type MotionSource, type NetworkRetargeter, type UnitsChoice,
} from '../index.js';


const USAGE = `usage:
  SRC: a motion file (BVH, FBX, glTF/GLB with animations, VRM Animation .vrma), read by its content,
       or an ASF/AMC pair: CLIP.amc --asf SKEL.asf (or SKEL.asf --amc CLIP.amc, told apart by content; an
       AMC alone takes the one .asf in its folder); inspect, retarget and canonical take --asf/--amc
  tdcn-retarget inspect SRC|CHARACTER.glb [--json] [--positions] [--clip NAME|INDEX] [--units cm|m|mm|inch|cmu] [--map Canonical=FileJoint ...]
  tdcn-retarget retarget SRC --target TGT.bvh|.fbx|.vrma|CHARACTER.glb|.gltf|.vrm|PRESET -o OUT.bvh|OUT.glb|OUT.vrma
                         [--clip NAME|INDEX] (the animation of a file with several; the first by default)
                         [--method tdcn|copy] [--model default|cmu|DIR] [--window N]
                         [--clean-feet]  (planted feet pinned, no foot below the floor: leg IK after the retarget)
                         (-o OUT.glb: the character with the animation; needs a character target)
                         (-o OUT.vrma: VRM Animation of the result, for any target)
                         [--units U] [--map Canonical=FileJoint ...]                (the source)
                         [--target-units U] [--target-map Canonical=FileJoint ...]  (a .bvh target; --target-map
                                                                                    also for a character)
                         [--force]       (allow OUT to be the source or target file)
  tdcn-retarget batch SRC_DIR --target T -o OUT_DIR [--method tdcn|copy] [--model M] [--clean-feet]
                      [--jobs N] [--format bvh|glb|vrma] [--force] [--quiet]
                         (every motion file under SRC_DIR; N worker threads, default one per core; a rerun
                          skips outputs newer than their source; failures are listed at the end)
  tdcn-retarget canonical SRC --out OUT.json [--units U]
  tdcn-retarget canonical SRC... --out-dir DIR [--jobs N] [--units U]   (DIR/<stem>.json each; a JSON line per file on stdout)
  tdcn-retarget presets
  tdcn-retarget stream --target TGT.bvh|PRESET [--model default|cmu|DIR] [--lookahead N] [--method tdcn|copy] [--clean-feet] [--units U] [--quiet]
                       [--serve PORT [--pace source|none] [--wait-client]]
                       (a BVH on stdin, read as it arrives -> the target's BVH on stdout frame by frame, N frames
                        behind (default 40); a bad frame line: one stderr line, the last good pose is used;
                        --clean-feet: the online foot clean-up, within the same latency;
                        --serve: to WebSocket clients on 127.0.0.1:PORT instead, paced at the source's rate)`;




type Values = Record<string, string | boolean | string[] | undefined>;

function parse(argv: string[], options: NonNullable<ParseArgsConfig['options']>): { values: Values; positionals: string[] } {
  try {
    const r = parseArgs({ args: argv, options, allowPositionals: true, strict: true });
    return { values: r.values as Values, positionals: r.positionals };
  } catch (e) {
    throw new UsageError((e as Error).message);
  }
}









/** The units line printed for a file: what was used, whether it was detected (and how to change it), the height. */
function unitsLine(file: string, c: UnitsChoice | undefined, heightCm: number, option: string): string {
  const how = !c ? 'given' : c.detected ? `detected from the rig's size, ${option} to change` : 'given';
  return `${file}: units ${c?.units ?? 'cm'} (${how}), height ${round(heightCm, 1)} cm`;
}










/** `--asf` / `--amc` as given (the other half of an ASF/AMC pair). */
const pairOf = (v: Values): AsfPair => ({ asf: v.asf as string | undefined, amc: v.amc as string | undefined });
/** The pair's other half as an input file (never to be overwritten). */
const pairInputs = (v: Values) => [v.asf, v.amc].filter((p): p is string => typeof p === 'string').map((path) => ({ path, what: 'source' }));

/** Print the reader's warnings (e.g. frame lines beyond `Frames:` that were not read). */
function printWarnings(warnings: readonly string[]): void {
  for (const w of warnings) process.stderr.write(`tdcn-retarget: warning: ${w}\n`);
}




/** The mapping report of a character file (its skeleton; a character has no motion to report). */
async function inspectCharacter(path: string, json: boolean, mappingOverride?: Record<string, string | null>): Promise<void> {
  const { rig } = await loadCharacter(path, mappingOverride);
  const ch = rig.character!;
  const info = {
    file: path,
    kind: 'character',
    humanoidMap: ch.humanoid,
    joints: rig.skeleton.names,
    mapping: rig.report.mapping,
    virtual: rig.report.virtual,
    collapsed: rig.report.collapsed,
    ignored: rig.report.ignored,
    fileJoints: rig.fileSkeleton.names.length,
    heightCm: round(height(rig.skeleton), 3),
    hipHeightCm: round(hipHeight(rig.skeleton), 3),
    bindPoseErrorCm: ch.bindPoseErrorCm === null ? null : round(ch.bindPoseErrorCm, 4),
    warnings: ch.warnings,
  };
  if (json) {
    process.stdout.write(JSON.stringify(info) + '\n');
    return;
  }
  const from = ch.humanoid === 'names' ? 'joint names' : `the ${ch.humanoid === 'vrm0' ? 'VRM 0.x' : 'VRM 1.0'} humanoid bone map`;
  const lines = [
    `${path}: character, ${info.fileJoints} skeleton joints, mapped from ${from}`,
    `height H = ${info.heightCm} cm, hip height = ${info.hipHeightCm} cm` +
      (info.bindPoseErrorCm === null ? '' : `, node pose vs bind pose ${info.bindPoseErrorCm} cm`),
    'mapping (canonical <- file joint):',
    ...rig.skeleton.names.map((n) => `  ${n.padEnd(14)} <- ${rig.report.mapping[n] ?? '(virtual)'}`),
  ];
  if (info.collapsed.length) lines.push(`collapsed (folded into the joint below): ${info.collapsed.join(', ')}`);
  if (info.ignored.length) lines.push(`ignored: ${info.ignored.join(', ')}`);
  for (const w of info.warnings) lines.push(`warning: ${w}`);
  process.stdout.write(lines.join('\n') + '\n');
}

const FORMAT_NAME: Record<MotionSource['format'], string> = {
  bvh: 'BVH', fbx: 'FBX', gltf: 'glTF', vrma: 'VRM Animation', 'asf-amc': 'ASF/AMC',
};

/** Whether a file is a character without motion (a skinned glTF/VRM with no animation): inspected as a target. */
function isStillCharacter(path: string): boolean {
  if (!CHARACTER_FILE.test(path)) return false;
  const s = sniffFormat(readLimited(path));
  return s.format === 'gltf' && !!s.gltf && s.gltf.animations === 0;
}

async function cmdInspect(argv: string[]): Promise<void> {
  const { values, positionals } = parse(argv, {
    json: { type: 'boolean' }, positions: { type: 'boolean' }, units: { type: 'string' }, map: { type: 'string', multiple: true },
    clip: { type: 'string' }, asf: { type: 'string' }, amc: { type: 'string' },
  });
  if (positionals.length !== 1) throw new UsageError('inspect takes one motion or character file');
  if (isStillCharacter(positionals[0])) {
    if (values.positions) throw new UsageError('--positions needs a motion; this character has no animation');
    return inspectCharacter(positionals[0], !!values.json, mapOption(values.map));
  }
  const imp = await load(positionals[0], unitsOption(values.units), mapOption(values.map), values.clip as string | undefined, pairOf(values));
  const { clip, rig } = imp;
  const info = {
    file: imp.fileName,
    format: imp.format,
    clips: imp.clips,
    clip: imp.clips[imp.clipIndex],
    joints: clip.skeleton.names,
    mapping: rig.report.mapping,
    virtual: rig.report.virtual,
    collapsed: rig.report.collapsed,
    ignored: rig.report.ignored,
    lossy: rig.report.lossy,
    frames: clip.frameCount,
    fps: round(clip.fps, 6),
    units: imp.units,
    unitsDetected: imp.unitsChoice.detected,
    unitsReason: imp.unitsChoice.reason,
    scale: round(imp.scale, 6),
    heightCm: round(height(clip.skeleton), 3),
    hipHeightCm: round(hipHeight(clip.skeleton), 3),
    fileJoints: imp.fileMotion.skeleton.names.length,
    warnings: imp.warnings,
  };
  if (values.json || values.positions) {
    const out: Record<string, unknown> = { ...info };
    if (values.positions) out.positions = nested(canonicalJointPositions(imp), clip.frameCount, JOINT_COUNT);
    process.stdout.write(JSON.stringify(out) + '\n');
    return;
  }
  const unitsHow = info.unitsDetected ? `detected: ${info.unitsReason}; --units to change` : info.unitsReason === 'given' ? 'given' : info.unitsReason;
  const lines = [
    `${info.file}: ${FORMAT_NAME[imp.format]}, ${info.frames} frames at ${info.fps} fps (${round(info.frames / info.fps, 2)} s), ${info.fileJoints} joints, units ${info.units} (x${info.scale} to cm, ${unitsHow})`,
  ];
  if (imp.clips.length > 1) {
    lines.push(`clip ${imp.clipIndex}: ${JSON.stringify(info.clip)} of ${imp.clips.length} (--clip NAME|INDEX): ${imp.clips.map((c, i) => `${i} ${JSON.stringify(c)}`).join(', ')}`);
  }
  lines.push(
    `height H = ${info.heightCm} cm, hip height = ${info.hipHeightCm} cm`,
    'mapping (canonical <- file joint):',
    ...clip.skeleton.names.map((n) => `  ${n.padEnd(14)} <- ${rig.report.mapping[n] ?? '(virtual)'}`),
  );
  if (info.collapsed.length) lines.push(`collapsed (folded into the joint below): ${info.collapsed.join(', ')}`);
  if (info.ignored.length) lines.push(`ignored: ${info.ignored.join(', ')}`);
  for (const w of info.warnings) lines.push(`warning: ${w}`);
  if (info.lossy.length) lines.push(`lossy (the joints below move a little): ${info.lossy.map((l) => (l.maxAngleDeg !== undefined ? `${l.joint} rotates up to ${l.maxAngleDeg} deg` : `${l.joint} position channels move up to ${l.maxShiftCm} cm`)).join(', ')}`);
  process.stdout.write(lines.join('\n') + '\n');
}




/** Whether `path` names an existing folder. */
const isFolder = (path: string) => { try { return statSync(path).isDirectory(); } catch { return false; } };

/** The output format `-o` asks for, by its extension. */
function outputFormat(out: string): 'bvh' | 'glb' | 'vrma' {
  if (/\.glb$/i.test(out)) return 'glb';
  if (/\.vrma$/i.test(out)) return 'vrma';
  if (/\.bvh$/i.test(out)) return 'bvh';
  throw new UsageError(`-o '${out}': write .bvh (any target), .glb (a character target) or .vrma (VRM Animation, any target)`);
}

/** The file's base name without its extension (the animation's name in a written GLB/VRMA). */
const stem = (path: string) => path.split(/[\\/]/).pop()!.replace(/\.[^.]+$/, '');

async function cmdRetarget(argv: string[]): Promise<void> {
  const { values, positionals } = parse(argv, {
    target: { type: 'string', short: 't' }, out: { type: 'string', short: 'o' }, method: { type: 'string' },
    model: { type: 'string' }, units: { type: 'string' }, window: { type: 'string' }, quiet: { type: 'boolean', short: 'q' },
    'clean-feet': { type: 'boolean' }, 'lock-feet': { type: 'boolean' }, map: { type: 'string', multiple: true }, 'target-units': { type: 'string' },
    'target-map': { type: 'string', multiple: true }, force: { type: 'boolean' }, clip: { type: 'string' },
    asf: { type: 'string' }, amc: { type: 'string' },
  });
  if (values['lock-feet']) throw new UsageError('--lock-feet was replaced by --clean-feet (contact-aware leg IK; see README.md)');
  if (positionals.length !== 1) throw new UsageError('retarget takes one source motion file');
  if (!values.target) throw new UsageError('retarget needs --target TGT.bvh, a character file or a preset name');
  if (!values.out) throw new UsageError('retarget needs -o OUT.bvh (or OUT.glb for a character target, or OUT.vrma)');
  if (isFolder(values.out as string)) throw new FileError(`${values.out}: is a folder; give a file name with -o`);
  const format = outputFormat(values.out as string);
  const method = (values.method as string | undefined) ?? 'tdcn';
  if (!(METHODS as readonly string[]).includes(method)) throw new UsageError(`--method must be ${METHODS.join(' or ')}, got '${method}'`);
  const windowSize = values.window === undefined ? undefined : Number(values.window);
  if (windowSize !== undefined && !(Number.isInteger(windowSize) && windowSize > 0)) throw new UsageError('--window must be a positive integer');
  const targetSpec = values.target as string;
  const preset = isPreset(targetSpec);
  const character = CHARACTER_FILE.test(targetSpec);
  if (!preset && !character && !MOTION_FILE.test(targetSpec)) {
    throw new UsageError(`--target '${targetSpec}' is neither a .bvh file nor a preset (${TARGET_PRESETS.map((p) => p.name).join(', ')}) nor a .glb, .gltf or .vrm character nor an .fbx or .vrma skeleton`);
  }
  if (format === 'glb' && !character) throw new UsageError('-o OUT.glb needs a character target (.glb, .gltf or .vrm); write OUT.bvh or OUT.vrma for other targets');
  if (preset && (values['target-units'] !== undefined || values['target-map'] !== undefined)) {
    throw new UsageError(`--target-units and --target-map apply to a .bvh target (or an .fbx/.vrma skeleton), not to the preset '${targetSpec}'`);
  }
  if (character && values['target-units'] !== undefined) {
    throw new UsageError(`--target-units applies to a .bvh target; a character file is in metres (glTF)`);
  }
  const out = values.out as string;
  const sourcePath = positionals[0];
  const targetUnits = unitsOption(values['target-units'], '--target-units');
  const targetMap = mapOption(values['target-map'], '--target-map');
  checkOutput(out, [{ path: sourcePath, what: 'source' }, ...pairInputs(values), ...(preset ? [] : [{ path: targetSpec, what: 'target' }])], !!values.force);
  const src = await load(sourcePath, unitsOption(values.units), mapOption(values.map), values.clip as string | undefined, pairOf(values));
  const target = await targetRig(targetSpec, targetUnits, targetMap);
  const rig = target.rig;
  printWarnings([...src.warnings, ...target.warnings]);
  if (!values.quiet) {
    process.stderr.write(unitsLine(sourcePath, src.unitsChoice, height(src.clip.skeleton), '--units') + '\n');
    if (!preset && !character) {
      process.stderr.write(unitsLine(targetSpec, rig.source?.unitsChoice, height(rig.skeleton), '--target-units') + '\n');
    }
  }
  let retargeter: NetworkRetargeter | undefined;
  if (method === 'tdcn') {
    const modelDir = modelDirOf(values.model as string | undefined);
    const bundle = await loadBundle(modelDir).catch((e) => { throw named(modelDir, e); });
    retargeter = await createRetargeter(bundle, { executionProviders: ['wasm'] }).catch((e) => { throw named(modelDir, e); });
  }
  const result = await retargetMotion(src, rig, {
    method: method as Method, retargeter, cleanFeet: !!values['clean-feet'], window: windowSize,
    onProgress: values.quiet ? undefined : (done, total) => process.stderr.write(`\rinference ${done}/${total} frames`),
  }).catch((e) => { throw named(sourcePath, e); });
  if (!values.quiet && result.backend) process.stderr.write(` (${result.backend}, ${Math.round(result.ms)} ms)\n`);
  const { motion } = result;
  const name = stem(src.fileName);
  const data = about(out, () => (format === 'glb'
    ? addAnimationToGltf(target.character!.bytes, motion, rig, { resources: target.character!.resources, name })
    : format === 'vrma' ? writeVrma(motion, rig, { name, fileName: out }) : exportBvh(motion, rig)));
  writeAtomic(out, data);
  if (!values.quiet) {
    process.stderr.write(`wrote ${out} (${motion.frameCount} frames, ${method}${values['clean-feet'] ? ', feet cleaned' : ''}, target ${rig.name})\n`);
  }
}


async function cmdCanonical(argv: string[]): Promise<number> {
  const { values, positionals } = parse(argv, {
    out: { type: 'string', short: 'o' }, units: { type: 'string' }, clip: { type: 'string' },
    'out-dir': { type: 'string' }, jobs: { type: 'string', short: 'j' }, asf: { type: 'string' }, amc: { type: 'string' },
  });
  if (values['out-dir'] !== undefined && (values.asf !== undefined || values.amc !== undefined)) {
    throw new UsageError('--asf/--amc name the other half of one file; with --out-dir each AMC clip takes the one .asf in its folder');
  }
  if (values['out-dir'] !== undefined) return cmdCanonicalMany(values, positionals);
  if (positionals.length !== 1) throw new UsageError('canonical takes one motion file (or several with --out-dir DIR)');
  if (!values.out) throw new UsageError('canonical needs --out OUT.json (or --out-dir DIR for several files)');
  checkOutput(values.out as string, [{ path: positionals[0], what: 'source' }, ...pairInputs(values)], false);
  const imp = await load(positionals[0], unitsOption(values.units), undefined, values.clip as string | undefined, pairOf(values));
  printWarnings(imp.warnings);
  writeAtomic(values.out as string, canonicalClipJson(imp.fileName, imp));
  return 0;
}

function cmdPresets(): void {
  for (const p of TARGET_PRESETS) {
    const rig = presetRig(p.name);
    process.stdout.write(`${p.name.padEnd(11)} H=${height(rig.skeleton).toFixed(1)} cm  ${p.description}\n`);
  }
}

export async function main(argv: string[]): Promise<number> {
  const [cmd, ...rest] = argv;
  try {
    switch (cmd) {
      case 'inspect': await cmdInspect(rest); break;
      case 'retarget': await cmdRetarget(rest); break;
      case 'canonical': return await cmdCanonical(rest);
      case 'presets': cmdPresets(); break;
      case 'stream': return await cmdStream(rest);
      case 'batch': {
        const { values, positionals } = parse(rest, {
          target: { type: 'string', short: 't' }, out: { type: 'string', short: 'o' }, method: { type: 'string' }, model: { type: 'string' },
          'clean-feet': { type: 'boolean' }, jobs: { type: 'string', short: 'j' }, format: { type: 'string' }, window: { type: 'string' },
          'target-units': { type: 'string' }, 'target-map': { type: 'string', multiple: true }, force: { type: 'boolean' }, quiet: { type: 'boolean', short: 'q' },
        });
        return await cmdBatch(values, positionals);
      }
      case undefined: case '-h': case '--help': case 'help':
        process.stdout.write(USAGE + '\n');
        return cmd === undefined ? 2 : 0;
      default: throw new UsageError(`unknown command '${cmd}'`);
    }
    return 0;
  } catch (e) {
    if (e instanceof UsageError) {
      process.stderr.write(`tdcn-retarget: ${e.message}\n${USAGE}\n`);
      return 2;
    }
    const known = e instanceof BvhError || e instanceof MappingError || e instanceof GltfError || e instanceof FileError ||
      e instanceof BundleError || e instanceof NonFiniteError || e instanceof SourceError || (e instanceof Error && e.name === 'FbxError');
    const msg = e instanceof Error ? e.message : String(e);
    process.stderr.write(`tdcn-retarget: ${known ? '' : 'error: '}${msg}\n`);
    return 1;
  }
}

function isEntryPoint(): boolean {
  try {
    return !!process.argv[1] && realpathSync(process.argv[1]) === realpathSync(fileURLToPath(import.meta.url));
  } catch {
    return false;
  }
}
// A worker thread (the batch command's) shares the process's argv: only the main thread is the entry point.
const invokedDirectly = isMainThread && isEntryPoint();
if (invokedDirectly) {
  // A closed pipe (`| head`) ends the output quietly.
  process.stdout.on('error', (e: NodeJS.ErrnoException) => { if (e.code === 'EPIPE') process.exit(0); else throw e; });
  main(process.argv.slice(2)).then((code) => { process.exitCode = code; });
}

