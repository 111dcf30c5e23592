/**
 * The demo page: wires the library (src/index.ts, its public entry only) to the viewer and the panels.
 *
 * Query parameters: `model` (bundle folder, default `models/default/`), `sample` (the first source clip,
 * default `samples/cmu_01_01_jumps.bvh`), `target` (a preset name, default `child`), `window` (inference
 * window in model frames), `backend` (`wasm` or `webgpu` to force one), `threads` (WASM threads).
 *
 * Test hooks: `document.body.dataset.state` is `loading`, `ready` or `error`; `dataset.backend` is
 * `webgpu` or `wasm`; `window.__tdcn` (see `TestHooks`).
 */
import {
  JOINT_COUNT, MAX_BVH_BYTES, TARGET_PRESETS, addAnimationToGltf, decodeBvhBytes, exportBvh, gltfNodeTracks,
  height, importBvh, presetRig, restPositions, retargetMotion, rigFromGltf, writeVrma,
  type MappingOverride, type Motion, type MotionSource, type Units,
} from '../src/index.js';
import { CHARACTER_FILE, CharacterFigure, readCharacterFiles, type CharacterFiles } from './app/character.js';
import { UnitsSelect } from './app/units-select.js';
import { ErrorBanner, errorMessage } from './app/error-banner.js';
import { bindFilePicker, installFileDrop } from './app/file-drop.js';
import { InferenceStatus } from './app/inference-status.js';
import { renderLegend, type LegendEntry } from './app/legend.js';
import { MappingPanel } from './app/mapping-panel.js';
import { MethodSwitch, type Method } from './app/method-switch.js';
import { Playback } from './app/playback.js';
import type { Backend } from './app/protocol.js';
import { MODEL_URL, first, initOptions, onFirstLoading, params } from './app/early.js';
import { RememberingRetargeter, isAbort, type WorkerInfo } from './app/retarget-client.js';
import { LiveMode, type LiveReport } from './app/live.js';
import type { PosedClip } from './app/viewer.js';
import { createStage } from './app/scene.js';
import { PageState, type CharacterTarget, type Current, type Shown, type SourceFile } from './app/state.js';
import { ClipPicker, FORMAT_LABEL, describeSource, readSource, sourceFileOf } from './app/source-panel.js';
import { TargetPanel, type Proportions } from './app/target-panel.js';
import { TrajectoryView, rootTrack, type Track } from './app/trajectory.js';
import { bindTransport } from './app/transport.js';
import { Viewer } from './app/viewer.js';
import { baseName, downloadBytes, downloadText, slug } from './app/download.js';

const COLORS = { source: 0x5b9dff, retargeted: 0xff9248, ghost: 0xc38bff };
const css = (hex: number): string => `#${hex.toString(16).padStart(6, '0')}`;
const METHOD_LABEL: Record<Method, string> = { tdcn: 'TDCN', copy: 'Copy' };

const $ = <T extends HTMLElement>(sel: string): T => {
  const el = document.querySelector<T>(sel);
  if (!el) throw new Error(`page element ${sel} is missing`);
  return el;
};

const SAMPLE_URL = new URL(params.get('sample') ?? 'samples/cmu_01_01_jumps.bvh', document.baseURI).href;
const DEFAULT_TARGET = params.get('target') ?? 'child';
const WINDOW = params.has('window') ? Number(params.get('window')) : undefined;

// ------------------------------------------------------------------------------------------- elements

const banner = new ErrorBanner($('#error-banner'));
const status = new InferenceStatus({ backend: $('#backend-badge'), time: $('#infer-time'), progress: $('#infer-progress') });
const playback = new Playback();
const methods = new MethodSwitch(
  { tdcn: $('#method-tdcn'), copy: $('#method-copy'), both: $('#show-both') },
  (choice) => {
    Object.assign(state.view, choice);
    refreshView();
    live.modelChanged();
    live.restart(); // live: the same input with the other method
  },
);
const cleanBox = $<HTMLInputElement>('#clean-feet');
cleanBox.addEventListener('change', () => {
  state.view.cleanFeet = cleanBox.checked;
  beginAction();
  // The results of this source and target run through the pipeline again, with the clean-up (the network's answer is remembered).
  if (cleanBox.checked) for (const m of state.uncleaned()) void runMethod(state.currentGeneration, m);
  refreshView();
  live.restart(); // live: the same input, with or without the online clean-up
});
/** The page's state (app/state.ts): everything below reads it and changes it there. */
const state = new PageState({ ...methods.state, cleanFeet: cleanBox.checked });
const trajectory = new TrajectoryView($('#trajectory'));
const sourceUnits = new UnitsSelect($('#source-units-row'), 'source-units', 'Source units',
  (units) => void rereadSource({ units }, `Could not read the source in ${units}`));
const clipPicker = new ClipPicker($('#source-clip-row'), 'source-clip',
  (clip) => void rereadSource({ clip }, `Could not read clip ${state.source?.source.clips[clip] ?? clip + 1}`));
const targetUnits = new UnitsSelect($('#target-units-row'), 'target-units', 'Target units',
  (units) => rereadTarget({ units }, `Could not read the target in ${units}`));
const mappingSource = new MappingPanel($('#mapping-source'), 'Source', (c, j) => overrideSource(c, j));
const mappingTarget = new MappingPanel($('#mapping-target'), 'Target', (c, j) => overrideTarget(c, j));
mappingSource.clear('No source loaded yet.');
mappingTarget.clear('No target chosen yet.');

const sliderKeys = ['height', 'leg', 'arm', 'torso'] as const;
const targetPanel = new TargetPanel(
  {
    preset: $('#target-preset'),
    input: $('#target-input'),
    sliders: Object.fromEntries(sliderKeys.map((k) => [k, $(`#slider-${k}`)])) as Record<keyof Proportions, HTMLInputElement>,
    values: Object.fromEntries(sliderKeys.map((k) => [k, $(`#value-${k}`)])) as Record<keyof Proportions, HTMLOutputElement>,
    reset: $('#proportions-reset'),
    info: $('#target-info'),
    sliderNote: $('#slider-note'),
  },
  {
    onPreset: (name) => guard(`Could not use the preset ${name}`, () => setPresetTarget(name)),
    onFileTarget: (key) => { const t = state.targetFiles.get(key); if (t) { state.target = t; retargetSoon(0); } },
    onFiles: (files) => void loadTargetFiles(files),
    onProportions: (p) => { state.proportions = p; retargetSoon(120); },
  },
);
targetPanel.setPresets([...TARGET_PRESETS]);

bindTransport(playback, {
  play: $('#play'), back: $('#step-back'), forward: $('#step-forward'), timeline: $('#timeline'),
  counter: $('#frame-counter'), speed: $('#speed'), loop: $('#loop'),
});
bindFilePicker($<HTMLInputElement>('#source-input'), (files) => void loadFiles(files, 'source'));
installFileDrop({
  defaultZone: 'source',
  zones: [{ name: 'target', element: $('#target-panel') }],
  overlay: $('#drop-overlay'),
  onFiles: (files, zone) => void loadFiles(files, zone),
});
$('#export-bvh').addEventListener('click', () => exportCurrent());
$('#export-gltf').addEventListener('click', () => exportCharacter());
$('#export-vrma').addEventListener('click', () => exportVrma());
$('#reframe').addEventListener('click', () => viewer?.reframe());
const followBox = $<HTMLInputElement>('#follow');
followBox.addEventListener('change', () => { if (viewer) viewer.follow = followBox.checked; });

let viewer: Viewer | null = null;

// ----------------------------------------------------------------------------------------- page status

function setState(): void {
  document.body.dataset.state = state.pageState();
  const result = state.result();
  $<HTMLButtonElement>('#export-bvh').disabled = !result;
  $<HTMLButtonElement>('#export-vrma').disabled = !result;
  $<HTMLButtonElement>('#export-gltf').disabled = !result || state.target?.kind !== 'character';
}

function fail(title: string, e: unknown): void {
  console.warn(`${title}: ${errorMessage(e)}`);
  banner.show(title, errorMessage(e));
  state.failed = true;
  setState();
}

/** Start of a user action: the previous error no longer describes the page. */
function beginAction(): void {
  state.failed = false;
  banner.clear();
}

const current = (): Current => state.current();

function guard(title: string, fn: () => void): void {
  try { beginAction(); fn(); } catch (e) { fail(title, e); }
}

// ------------------------------------------------------------------------------------------- loading

/** Show the reader's warnings for a file (e.g. frame lines beyond "Frames:" that were not read); none hides it. */
function showWarnings(el: HTMLElement, warnings: readonly string[]): void {
  el.hidden = warnings.length === 0;
  el.textContent = warnings.map((w) => `⚠ ${w}`).join('\n');
}

/** The text of a BVH target file: UTF-8 or UTF-16, refused at once above the size limit. */
async function fileText(file: File): Promise<string> {
  if (file.size > MAX_BVH_BYTES) {
    throw new Error(`${file.name}: the file is ${(file.size / 2 ** 20).toFixed(0)} MiB, above the limit of ` +
      `${MAX_BVH_BYTES / 2 ** 20} MiB for one BVH file; split the clip into shorter files`);
  }
  return decodeBvhBytes(new Uint8Array(await file.arrayBuffer()));
}

/** A source read by the library (`importMotion`, any format): it plays, its panel shows it, and it is retargeted. */
function setSource(source: MotionSource, file: SourceFile, override: MappingOverride = {}, units?: Units): void {
  const s = state.setSource(source, file, override, units);
  viewer?.setSource(s.posed);
  viewer?.setRetargeted(null);
  drawn = null;
  viewer?.setGhost(null);
  playback.setClip(source.clip.frameCount, source.clip.fps);
  playback.play();
  $('#source-name').textContent = file.fileName;
  $('#source-info').textContent = describeSource(source);
  renderSourcePanel();
  retargetNow();
}

/** The source's units (detected, declared by the file or chosen), clip picker, warnings and mapping. */
function renderSourcePanel(): void {
  const s = state.source;
  if (!s) return;
  const { source, units } = s;
  sourceUnits.show(source.unitsChoice, height(source.clip.skeleton), source.format !== 'bvh' && units === undefined ? FORMAT_LABEL[source.format] : undefined);
  clipPicker.show(source.clips, source.clipIndex);
  showWarnings($('#source-warnings'), source.warnings);
  renderSourceMapping();
}

function setPresetTarget(name: string): void {
  const rig = presetRig(name);
  state.target = { kind: 'preset', name, rig };
  targetPanel.select('preset', name);
  retargetNow();
}

function setTargetText(text: string, fileName: string, override: MappingOverride = {}, units?: Units): void {
  const imported = importBvh(text, { fileName, mappingOverride: override, units });
  const key = fileName;
  const t = { kind: 'file' as const, key, fileName, text, override, units, imported };
  state.setFileTarget(t);
  targetPanel.addFileTarget(key, fileName);
  retargetNow();
}

async function loadFiles(files: File[], zone: 'source' | 'target'): Promise<void> {
  if (zone === 'target') return loadTargetFiles(files);
  // Two files dropped at once (not a .gltf with its files): the first is the source, the second the target.
  if (files.length >= 2 && !files.some((f) => /\.gltf$/i.test(f.name))) {
    await loadSourceFiles([files[0]]);
    await loadTargetFiles([files[1]]);
    return;
  }
  await loadSourceFiles(files);
}

/** Motion files as the source, read by content; one that cannot be read is named, and the previous source plays on. */
async function loadSourceFiles(files: File[]): Promise<void> {
  beginAction();
  const name = (files.find((f) => /\.gltf$/i.test(f.name)) ?? files[0]).name;
  try {
    const file = await sourceFileOf(files);
    setSource(await readSource(file, { override: {} }), file);
  } catch (e) {
    fail(`Could not load ${name} as the source`, e);
  }
}

/** The target panel's current choice back in the select after a failed load (the previous target stays). */
function reselectTarget(): void {
  const t = state.target;
  if (t) targetPanel.select(t.kind === 'preset' ? 'preset' : 'file', t.kind === 'preset' ? t.name : t.key);
}

async function loadTargetFiles(files: File[]): Promise<void> {
  if (!files.some((f) => CHARACTER_FILE.test(f.name))) return loadBvhTarget(files[0]);
  beginAction();
  const name = files.find((f) => CHARACTER_FILE.test(f.name))!.name;
  try {
    const cf = (await readCharacterFiles(files))!;
    await setCharacterTarget(cf, {});
  } catch (e) {
    fail(`Could not load ${name} as the target character`, e);
    reselectTarget();
  }
}

/** Read the character's rig (the library) and its scene (three.js); only then make it the target. */
async function setCharacterTarget(files: CharacterFiles, override: MappingOverride, figure?: CharacterFigure): Promise<void> {
  const rig = await rigFromGltf(files.bytes, { fileName: files.fileName, resources: files.resources, mappingOverride: override });
  const fig = figure ?? await CharacterFigure.load(files);
  const key = files.fileName;
  const old = state.targetFiles.get(key);
  if (old?.kind === 'character' && old.figure !== fig) old.figure.dispose();
  const t = { kind: 'character' as const, key, fileName: files.fileName, files, override, rig, figure: fig };
  state.setFileTarget(t);
  targetPanel.addFileTarget(key, files.fileName);
  retargetNow();
}

/** A BVH file as the target; one that cannot be read is named and the previous target stays. */
async function loadBvhTarget(file: File): Promise<void> {
  beginAction();
  try {
    setTargetText(await fileText(file), file.name);
  } catch (e) {
    fail(`Could not load ${file.name} as the target`, e);
    reselectTarget();
  }
}

/** Read the source file again with another mapping, other units or another clip, keeping the playback position. */
async function rereadSource(change: { override?: MappingOverride; units?: Units; clip?: number }, title: string): Promise<void> {
  const s = state.source;
  if (!s) return;
  beginAction();
  const keepFrame = playback.frame, wasPlaying = playback.playing;
  const override = change.override ?? s.override;
  const units = 'units' in change ? change.units : s.units;
  const clip = change.clip ?? s.source.clipIndex;
  try {
    const source = await readSource(s.file, { override, units, clip });
    setSource(source, s.file, override, units);
    if (clip !== s.source.clipIndex) return; // another clip starts from its beginning
    playback.seek(keepFrame);
    if (!wasPlaying) playback.pause();
  } catch (e) {
    fail(title, e);
    renderSourcePanel();
  }
}

/** Read the file target again with another mapping or other units. */
function rereadTarget(change: { override?: MappingOverride; units?: Units }, title: string): void {
  const t = state.target;
  if (!t || t.kind !== 'file') return;
  beginAction();
  try {
    setTargetText(t.text, t.fileName, change.override ?? t.override, 'units' in change ? change.units : t.units);
  } catch (e) {
    fail(title, e);
    renderTargetMapping();
    renderTargetInfo();
  }
}

function overrideSource(canonical: string, fileJoint: string | null): void {
  const source = state.source;
  if (!source) return;
  void rereadSource({ override: { ...source.override, [canonical]: fileJoint } },
    `Could not map ${canonical} to ${fileJoint ?? 'a virtual joint'} in ${source.file.fileName}`);
}

function overrideTarget(canonical: string, fileJoint: string | null): void {
  const target = state.target;
  if (target?.kind === 'character') {
    const { files, override, figure } = target;
    beginAction();
    setCharacterTarget(files, { ...override, [canonical]: fileJoint }, figure).catch((e: unknown) => {
      fail(`Could not map ${canonical} to ${fileJoint ?? 'a virtual joint'} in ${files.fileName}`, e);
      renderTargetMapping();
    });
    return;
  }
  if (!target || target.kind !== 'file') return;
  rereadTarget({ override: { ...target.override, [canonical]: fileJoint } },
    `Could not map ${canonical} to ${fileJoint ?? 'a virtual joint'} in ${target.fileName}`);
}

// --------------------------------------------------------------------------------------- retargeting

let retargetTimer: ReturnType<typeof setTimeout> | undefined;

/** Debounced: slider drags coalesce into one run; the running inference is cancelled by the next. */
function retargetSoon(ms: number): void {
  clearTimeout(retargetTimer);
  retargetTimer = setTimeout(() => guard('Could not retarget', retargetNow), ms);
}

function retargetNow(): void {
  clearTimeout(retargetTimer);
  const { source, target } = state;
  if (!source || !target) { setState(); return; }
  const gen = state.startRetarget();
  targetPanel.setSlidersEnabled(target.kind !== 'character',
    'Proportion sliders are off for a character: its mesh is bound to its own bone lengths. Use them with a preset or a BVH target.');
  renderTargetMapping();
  renderTargetInfo();
  void runMethod(gen, 'copy');
  if (state.model !== 'failed') void runMethod(gen, 'tdcn');
  refreshView();
  live.restart(); // live: the new source or target, the same input
}

/**
 * One method on the current source and target through the library's pipeline (`retargetMotion`, the CLI's
 * and the evaluation's too), with the clean-up while "Clean feet" is on; the network runs in the worker.
 * A clean-up that fails turns "Clean feet" off, says why, and the plain result is made instead.
 */
async function runMethod(gen: number, method: Method): Promise<void> {
  const source = state.source!.source, rig = state.targetRig!;
  const clean = state.view.cleanFeet;
  try {
    if (method === 'tdcn') {
      await modelReady;
      if (!state.isCurrent(gen)) return;
      status.running();
    }
    const r = await retargetMotion(source, rig, {
      method, retargeter: network, cleanFeet: clean, contacts: state.contactsOf(source.clip), window: WINDOW,
      onProgress: (done, total) => { if (state.isCurrent(gen)) status.progress(done, total); },
    });
    if (!state.setResult(gen, r)) return;
    if (r.backend) status.done(r.backend, r.ms, r.motion.frameCount);
    // "Clean feet" went on while this ran without it: again with the clean-up (the network's answer is remembered).
    if (state.view.cleanFeet && !clean) void runMethod(gen, method);
    refreshView();
  } catch (e) {
    if (isAbort(e) || !state.isCurrent(gen)) return;
    if (method === 'tdcn' && state.model === 'failed') return;
    if (clean && state.view.cleanFeet) {
      state.view.cleanFeet = cleanBox.checked = false;
      fail('Could not clean up the feet', e);
      void runMethod(gen, method);
      return;
    }
    if (method === 'tdcn') status.idle('inference failed');
    fail(method === 'tdcn' ? 'Retargeting with the network failed' : 'Could not retarget', e);
  }
}

// ------------------------------------------------------------------------------------------- display

/**
 * What the view draws as the retargeted character for the current source: the result of the method on
 * screen, or the copy standing in for the network's (`preview`). Null after a new source until one is drawn.
 */
let drawn: { method: Method; preview: boolean; shown: Shown } | null = null;

function refreshView(): void {
  const c = current();
  const { source, target, targetRig } = state;
  if (viewer && source && !live.active) {
    viewer.setCharacter(target?.kind === 'character' ? target.figure : null);
    // While the network runs for a new target, the previous result stays on screen (same source); until
    // the network's first result for this source, the copy plays in its place (the status line says so).
    const show = c.shown ? { method: c.method, preview: false, shown: c.shown }
      : c.preview && (!drawn || drawn.preview) ? { method: 'copy' as const, preview: true, shown: c.preview } : null;
    if (show) {
      drawn = show;
      viewer.setRetargeted(show.shown.posed);
      if (target?.kind === 'character') playOnCharacter(target, show.shown.motion);
    }
    viewer.setGhost(c.ghost?.posed ?? null);
    viewer.showFrame(playback.frame);
  }
  if (live.active) document.body.dataset.shown = 'live';
  else if (drawn) document.body.dataset.shown = drawn.method;
  else delete document.body.dataset.shown;
  const standIn = !c.shown && !!drawn?.preview;
  const targetLabel = targetRig ? targetRig.name.replace(/^preset:/, '') : '';
  const entries: LegendEntry[] = [];
  if (source) {
    const cleanNote = c.feetCleaned ? ' · feet cleaned' : '';
    entries.push({ color: css(COLORS.source), label: 'Source', detail: sourceLabel(source.source) });
    entries.push(standIn
      ? { color: css(COLORS.retargeted), label: `Retargeted · Copy${state.view.cleanFeet ? ' · feet cleaned' : ''}`, detail: `${targetLabel} · until the network's result` }
      : { color: css(COLORS.retargeted), label: `Retargeted · ${METHOD_LABEL[c.method]}${cleanNote}`, detail: c.result ? targetLabel : 'working…' });
    if (c.ghost) entries.push({ color: css(COLORS.ghost), label: `Ghost · ${METHOD_LABEL[c.otherMethod]}`, detail: targetLabel, ghost: true });
  }
  if (!live.active) renderLegend($('#legend'), entries);
  if (source) {
    const origin: [number, number] = [source.posed.positions[0], source.posed.positions[2]];
    const J = source.posed.skeleton.names.length;
    const track = (p: { positions: Float32Array; frameCount: number }, joints: number) => rootTrack(p.positions, p.frameCount, joints, origin);
    const tracks: Track[] = [{ label: 'source', color: css(COLORS.source), xz: track(source.posed, J) }];
    if (c.shown) tracks.push({ label: METHOD_LABEL[c.method], color: css(COLORS.retargeted), xz: track(c.shown.posed, JOINT_COUNT) });
    else if (standIn && drawn) tracks.push({ label: 'Copy', color: css(COLORS.retargeted), xz: track(drawn.shown.posed, JOINT_COUNT) });
    if (c.ghost) tracks.push({ label: METHOD_LABEL[c.otherMethod], color: css(COLORS.ghost), xz: track(c.ghost.posed, JOINT_COUNT), dashed: true });
    trajectory.setTracks(tracks);
  }
  status.showingCopy(standIn);
  if (state.model === 'failed') status.noModel();
  else if (c.method === 'copy' && state.model === 'ready') status.idle('copy (no inference)');
  else if (c.method === 'tdcn' && c.tdcn?.backend && c.tdcn.ms !== undefined) status.done(c.tdcn.backend, c.tdcn.ms, c.tdcn.motion.frameCount);
  setState();
}

/** The node tracks last given to each character, so a refresh with the same motion does not rebuild them. */
const playing = new WeakMap<CharacterFigure, Motion>();
function playOnCharacter(t: CharacterTarget, motion: Motion): void {
  if (playing.get(t.figure) === motion) return;
  t.figure.setMotion(gltfNodeTracks(motion, t.rig), motion.fps);
  playing.set(t.figure, motion);
}

function renderSourceMapping(): void {
  if (!state.source) return;
  const { source, override } = state.source;
  mappingSource.render({
    title: sourceLabel(source), report: source.rig.report,
    fileJoints: source.fileMotion.skeleton.names, overrides: override, editable: true,
  });
}

/** The source's file name, with the clip's name for a file of several. */
function sourceLabel(s: MotionSource): string {
  return s.clips.length > 1 ? `${s.fileName} · ${s.clips[s.clipIndex]}` : s.fileName;
}

function renderTargetMapping(): void {
  const target = state.target;
  if (!target) return;
  if (target.kind === 'preset') {
    mappingTarget.render({
      title: `preset ${target.name}`, report: target.rig.report,
      fileJoints: target.rig.fileSkeleton.names, overrides: {}, editable: false,
    });
  } else if (target.kind === 'character') {
    const { rig, override, fileName, files } = target;
    mappingTarget.render({
      title: `${fileName}${files.convertedFrom ? ' (FBX, converted to glTF in the page)' : ''}`, report: rig.report,
      fileJoints: rig.fileSkeleton.names, overrides: override, editable: true,
    });
  } else {
    const { imported, override } = target;
    mappingTarget.render({
      title: imported.fileName, report: imported.rig.report,
      fileJoints: imported.bvh.joints.map((j) => j.name), overrides: override, editable: true,
    });
  }
}

function renderTargetInfo(): void {
  const { target, targetRig } = state;
  if (!targetRig || !target) return;
  if (target.kind === 'file') {
    targetUnits.show(target.imported.unitsChoice, height(target.imported.rig.skeleton));
    showWarnings($('#target-warnings'), target.imported.warnings);
  } else {
    targetUnits.hide();
    showWarnings($('#target-warnings'), []);
  }
  const s = targetRig.skeleton;
  const positions = restPositions(s.parents, s.offsets);
  let lo = Infinity, hi = -Infinity;
  for (let j = 0; j < s.names.length; j++) { lo = Math.min(lo, positions[j * 3 + 1]); hi = Math.max(hi, positions[j * 3 + 1]); }
  const desc = target.kind === 'preset'
    ? TARGET_PRESETS.find((p) => p.name === target.name)?.description ?? ''
    : target.kind === 'character'
      ? `character ${target.fileName} · ${target.rig.fileSkeleton.names.length} joints · ${target.figure.meshCount} meshes`
      : `from ${target.fileName}`;
  targetPanel.setInfo(`${desc}${desc ? ' · ' : ''}rest height ${Math.round(hi - lo)} cm (feet to head joint)`);
}

// -------------------------------------------------------------------------------------------- export

/** What an exported file's name ends with: the method shown, `_clean` with the feet cleaned. */
const exportSuffix = (c: Current): string => `${c.method}${c.feetCleaned ? '_clean' : ''}`;

function exportCurrent(): void {
  const c = current();
  const { source, targetRig } = state;
  if (!source || !targetRig || !c.shown) return;
  try {
    const text = exportBvh(c.shown.motion, targetRig);
    const targetName = slug(targetRig.name.replace(/^preset:/, ''));
    downloadText(`${baseName(source.file.fileName)}_to_${targetName}_${exportSuffix(c)}.bvh`, text, 'application/octet-stream');
  } catch (e) {
    fail('Could not export the BVH', e);
  }
}

/** The character with the retargeted motion (the method on screen) as one GLB. */
function exportCharacter(): void {
  const c = current();
  const { source, target: t } = state;
  if (!source || !c.shown || t?.kind !== 'character') return;
  try {
    const name = `${baseName(source.file.fileName)}_${exportSuffix(c)}`;
    const glb = addAnimationToGltf(t.files.bytes, c.shown.motion, t.rig, { resources: t.files.resources, name, fileName: t.fileName });
    downloadBytes(`${baseName(source.file.fileName)}_on_${slug(baseName(t.fileName))}_${exportSuffix(c)}.glb`, glb, 'model/gltf-binary');
  } catch (e) {
    fail('Could not export the glTF', e);
  }
}

/** The motion on screen on the target's canonical skeleton as a VRM Animation (any target): `<source>-<target>.vrma`. */
function exportVrma(): void {
  const c = current();
  const { source, targetRig } = state;
  if (!source || !targetRig || !c.shown) return;
  try {
    const name = `${baseName(source.file.fileName)}-${slug(baseName(targetRig.name.replace(/^preset:/, '')))}`;
    downloadBytes(`${name}.vrma`, writeVrma(c.shown.motion, targetRig, { name, fileName: `${name}.vrma` }), 'model/gltf-binary');
  } catch (e) {
    fail('Could not export the VRM Animation', e);
  }
}

// ------------------------------------------------------------------------------------------ test hooks

export interface TestHooks {
  /** The retargeted clip on screen: world positions `[F, J, 3]` flattened (J = JOINT_COUNT), its method and backend. */
  lastResult(): {
    positions: number[]; frameCount: number; jointCount: number; method: Method; backend: Backend | 'none'; ms: number;
    source: string; target: string; targetOffsets: number[]; feetCleaned: boolean;
  } | null;
  /** The source's file name, frame count, format, the file's clips and the one read. */
  source(): { fileName: string; frameCount: number; format: string; clips: string[]; clipIndex: number } | null;
  renderer(): 'webgpu' | 'webgl2' | null;
  /**
   * The skinned character on screen (null for a preset or BVH target): its file, mesh count, the canonical
   * joints it maps, and those joints' world positions (cm, displacement removed, `[n, 3]` flattened) at the
   * shown frame, read from the three.js scene after the mixer posed it.
   */
  character(): { fileName: string; meshCount: number; frame: number; joints: number[]; positions: number[] } | null;
  /** Hide or show the character's meshes (to see what they draw). */
  setCharacterVisible(visible: boolean): void;
  /** The live mode: on or off, input, latency, per-frame times, the retargeted pose on screen, its message. */
  live(): LiveReport;
}

declare global { interface Window { __tdcn: TestHooks } }

window.__tdcn = {
  lastResult() {
    const c = current();
    const { source, targetRig } = state;
    const r = c.result, v = c.shown;
    if (!r || !v || !source || !targetRig) return null;
    return {
      positions: Array.from(v.posed.positions), frameCount: v.posed.frameCount, jointCount: v.posed.skeleton.names.length,
      method: c.method, backend: r.backend ?? 'none', ms: r.ms ?? 0, source: source.file.fileName, target: targetRig.name,
      targetOffsets: Array.from(r.motion.skeleton.offsets), feetCleaned: c.feetCleaned,
    };
  },
  source() {
    const s = state.source;
    return s ? {
      fileName: s.file.fileName, frameCount: s.source.clip.frameCount, format: s.source.format,
      clips: [...s.source.clips], clipIndex: s.source.clipIndex,
    } : null;
  },
  renderer() { return stageBackend; },
  character() {
    if (state.target?.kind !== 'character') return null;
    const { rig, figure, fileName } = state.target;
    const joints = rig.fileJoint.reduce<number[]>((a, fj, c) => (fj >= 0 ? [...a, c] : a), []);
    return {
      fileName, meshCount: figure.meshCount, frame: playback.frame, joints,
      positions: figure.nodePositions(joints.map((c) => rig.character!.nodes[rig.fileJoint[c]])),
    };
  },
  setCharacterVisible(visible) {
    if (state.target?.kind === 'character') state.target.figure.object.visible = visible;
  },
  live: () => live.report(),
};

// -------------------------------------------------------------------------------------------- start-up

document.body.dataset.state = 'loading';
status.loadingModel('loading model…');
const onLoading = (loaded: number, total: number) => status.loadProgress(loaded, total);
// The worker has been loading the first model since before this code loaded (app/early.ts).
onFirstLoading(onLoading);
const client = first.client;
/** What `retargetMotion` runs the network with: the worker, its answers remembered per clip and target. */
const network = new RememberingRetargeter(client);
/** The loaded model's answer (name, rate, padRight); null while loading or after a failure. */
let modelInfo: WorkerInfo | null = null;

// ------------------------------------------------------------------------------------------- live mode

/** The live mode draws one-frame clips whose positions it overwrites (the viewer poses frame 0). */
let liveSource: PosedClip | null = null, liveTarget: PosedClip | null = null;
let liveShown = { source: false, target: false };
let liveWasPlaying = false;
const live = new LiveMode({
  toggle: $('#live-toggle'), lookahead: $('#live-lookahead'), lookaheadValue: $('#live-lookahead-value'),
  url: $('#live-url'), connect: $('#live-connect'), info: $('#live-info'), message: $('#live-message'),
}, {
  client,
  model: () => modelInfo,
  method: () => state.view.method,
  cleanFeet: () => state.view.cleanFeet,
  target: () => state.targetRig?.skeleton ?? null,
  clip: () => state.source?.source.clip ?? null,
  begin(source, target) {
    if (!live.active || !liveSource) liveWasPlaying = playback.playing;
    playback.pause();
    liveSource = { skeleton: source, positions: new Float32Array(source.names.length * 3), frameCount: 1 };
    liveTarget = { skeleton: target, positions: new Float32Array(target.names.length * 3), frameCount: 1 };
    liveShown = { source: false, target: false };
    viewer?.setCharacter(null); // a skinned character plays whole clips; live shows the mannequin
    viewer?.setGhost(null);
    viewer?.setRetargeted(null);
    document.body.dataset.shown = 'live';
    renderLegend($('#legend'), [
      { color: css(COLORS.source), label: 'Source · live', detail: '' },
      { color: css(COLORS.retargeted), label: `Retargeted · live · ${METHOD_LABEL[state.view.method]}${state.view.cleanFeet ? ' · feet cleaned' : ''}`, detail: state.targetRig?.name.replace(/^preset:/, '') ?? '' },
    ]);
  },
  showSource(p) {
    if (!viewer || !liveSource) return;
    liveSource.positions.set(p);
    if (!liveShown.source) { viewer.setSource(liveSource); liveShown.source = true; viewer.reframe(); }
    viewer.showFrame(0);
  },
  showRetargeted(p) {
    if (!viewer || !liveTarget || !liveShown.source) return;
    liveTarget.positions.set(p);
    if (!liveShown.target) { viewer.setRetargeted(liveTarget); liveShown.target = true; }
    viewer.showFrame(0);
  },
  end() {
    liveSource = liveTarget = null;
    if (viewer && state.source) viewer.setSource(state.source.posed);
    drawn = null;
    refreshView();
    viewer?.reframe();
    if (liveWasPlaying) playback.play();
  },
});

let modelReady: Promise<void> = loadModel(MODEL_URL, first.ready);

/**
 * (Re)load the model bundle at `url` in the worker (or await the load `started` already); the loaded clips
 * and target stay, the network result is redone.
 */
function loadModel(url: string, started?: Promise<WorkerInfo>): Promise<void> {
  state.model = 'loading';
  modelInfo = null;
  if (live.active && state.view.method === 'tdcn') live.stop(); // its stream is on the old model
  live.modelChanged();
  const ready = (started ?? client.init(initOptions(url), onLoading)).then((info) => {
    state.model = 'ready';
    modelInfo = info;
    live.modelChanged();
    methods.setTdcnAvailable(true);
    status.setBackend(info.backend);
    $('#backend-badge').title += info.fallbacks.length ? `\nNot used: ${info.fallbacks.join('; ')}` : '';
    $('#model-name').textContent = info.modelName;
  });
  ready.catch((e: unknown) => {
    state.model = 'failed';
    methods.setTdcnAvailable(false, 'The model could not be loaded');
    Object.assign(state.view, methods.state); // the switch went to copy
    status.noModel();
    fail(`Could not load the model from ${url}; showing the classical copy`, e);
    refreshView();
  });
  return ready;
}

const modelSelect = $<HTMLSelectElement>('#model-select');
{
  const known = [...modelSelect.options].find((o) => new URL(o.value, document.baseURI).href === MODEL_URL);
  if (known) modelSelect.value = known.value;
  else modelSelect.add(new Option(params.get('model') ?? MODEL_URL, MODEL_URL, true, true));
}
/**
 * More models than index.html names: public/models/index.json lists the bundles the site ships (e.g. a causal
 * model for the live mode); asked once the first model is loaded, so it never delays the start.
 */
async function listModels(): Promise<void> {
  const res = await fetch(new URL('models/index.json', document.baseURI));
  if (!res.ok) return;
  const list = (await res.json()) as { models?: { dir: string; label?: string }[] };
  for (const m of list.models ?? []) {
    const value = `models/${m.dir}/`;
    if ([...modelSelect.options].some((o) => o.value === value)) continue;
    modelSelect.add(new Option(m.label ?? m.dir, value));
  }
}
modelReady.then(() => listModels()).catch((e: unknown) => console.warn(`models/index.json: ${errorMessage(e)}`));

modelSelect.addEventListener('change', () => {
  status.loadingModel('loading model…');
  state.dropTdcn();
  network.clear();
  modelReady = loadModel(new URL(modelSelect.value, document.baseURI).href);
  modelReady.then(() => retargetNow(), () => undefined);
});

let stageBackend: 'webgpu' | 'webgl2' | null = null;
const stageReady = createStage($('#view')).then((stage) => {
  stageBackend = stage.backendName;
  document.body.dataset.renderer = stage.backendName;
  $('#renderer-name').textContent = stage.backendName === 'webgpu' ? 'WebGPU' : 'WebGL2';
  viewer = new Viewer(stage, { colors: COLORS });
  viewer.follow = followBox.checked;
  stage.onFrame((dt) => playback.advance(dt));
  playback.onChange((s) => { if (!live.active) viewer?.showFrame(s.frame); trajectory.setFrame(s.frame); });
  if (state.source) viewer.setSource(state.source.posed);
  refreshView();
  viewer.reframe();
}).catch((e: unknown) => fail('Could not start the 3D view', e));

async function start(): Promise<void> {
  try {
    setPresetTarget(TARGET_PRESETS.some((p) => p.name === DEFAULT_TARGET) ? DEFAULT_TARGET : TARGET_PRESETS[0].name);
  } catch (e) {
    fail(`Could not build the target preset ${DEFAULT_TARGET}`, e);
  }
  try {
    const res = await fetch(SAMPLE_URL);
    if (!res.ok) throw new Error(`HTTP ${res.status} for ${SAMPLE_URL}`);
    const fileName = decodeURIComponent(new URL(SAMPLE_URL).pathname.split('/').pop() || 'sample.bvh');
    const file = { fileName, bytes: new Uint8Array(await res.arrayBuffer()), resources: {} };
    setSource(await readSource(file, { override: {} }), file);
  } catch (e) {
    fail('Could not load the sample clip', e);
  }
  await stageReady;
}

void start();
