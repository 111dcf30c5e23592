/**
 * The demo page end to end, in Debian's Chromium, run twice: with WebGPU (SwiftShader; inference and the
 * renderer on WebGPU) and without any WebGPU flag (inference on WASM, renderer on its WebGL2 fallback).
 * The two runs' network outputs on the bundled sample must agree to 1e-3.
 *
 * Model: the trained bundle in public/models/default/ when it exists (the page's default), else the
 * tiny untrained fixture (tests/fixtures/tiny-model), served by the test on the page's own origin. The
 * untrained fixture puts its character anywhere, so with it the two-characters screenshot uses the copy
 * method.
 */
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import type { Browser } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import {
  copyRetarget, forwardKinematics, importBvh, cleanFeet, parseBvh, presetRig, scaleRig, sourceFootContacts, writeBvh,
  type BvhFile,
} from '../../src/index.js';
import {
  ROOT, RESULTS, bannerText, characterPixels, chromiumMissing, launch, openPage, settledState, startDevServer,
  type PageRecord, type Server,
} from './harness.js';

const TRAINED = existsSync(path.join(ROOT, 'public/models/default/model.json'));
/**
 * The shipped default is self-referenced: the library runs such a graph on WASM even where WebGPU is available
 * (src/model/retargeter.ts: its WebGPU session does not pass the probe check in this Chromium), and says so in
 * the fallbacks (tests/selfref-backend.test.ts). The WebGPU run then checks that choice instead of a WebGPU backend.
 */
const SELF_REFERENCED = TRAINED && JSON.parse(readFileSync(path.join(ROOT, 'public/models/default/model.json'), 'utf8')).selfReference === true;
const backendOf = (run: { webgpu: boolean; backend: string }): string => (run.webgpu && SELF_REFERENCED ? 'wasm' : run.backend);
const FIXTURE = path.join(ROOT, 'tests/fixtures/tiny-model');
/** The CMU-only bundle (issue 11): the model selector's second entry. */
const CMU_MODEL = TRAINED && existsSync(path.join(ROOT, 'public/models/cmu/model.json'));
const SAMPLE = readFileSync(path.join(ROOT, 'public/samples/cmu_01_01_jumps.bvh'), 'utf8');
/** Model frames per inference window: several windows on the sample, short enough for SwiftShader. */
const WINDOW = 64;

/** The first `frames` frames of a BVH text. */
function cutBvh(text: string, frames: number): string {
  const lines = text.split(/\r?\n/);
  const m = lines.findIndex((l) => /^\s*MOTION\s*$/.test(l));
  const head = lines.slice(0, m + 1);
  const frameTime = lines[m + 2];
  const rows = lines.slice(m + 3).filter((l) => l.trim() !== '').slice(0, frames);
  return [...head, `Frames: ${rows.length}`, frameTime, ...rows, ''].join('\n');
}

/** The BVH without the leaf joint `name` (its offset becomes the parent's End Site; its channels go). */
function removeLeaf(bvh: BvhFile, name: string): BvhFile {
  const k = bvh.joints.findIndex((j) => j.name === name);
  const gone = bvh.joints[k];
  const n = gone.channels.length, start = gone.channelStart;
  const joints = bvh.joints.filter((_, i) => i !== k).map((j) => ({
    ...j, parent: j.parent > k ? j.parent - 1 : j.parent, channelStart: j.channelStart > start ? j.channelStart - n : j.channelStart,
  }));
  joints[gone.parent] = { ...joints[gone.parent], endSites: [gone.offset] };
  const C = bvh.channelCount;
  const values = new Float64Array(bvh.frameCount * (C - n));
  for (let f = 0, o = 0; f < bvh.frameCount; f++) {
    for (let c = 0; c < C; c++) if (c < start || c >= start + n) values[o++] = bvh.values[f * C + c];
  }
  return { ...bvh, joints, channelCount: C - n, values };
}

type LastResult = NonNullable<ReturnType<Window['__tdcn']['lastResult']>>;
const outputs: Record<string, LastResult> = {};

const runs = [
  { name: 'webgpu', webgpu: true, backend: 'webgpu', renderer: 'webgpu' },
  { name: 'wasm', webgpu: false, backend: 'wasm', renderer: 'webgl2' },
] as const;

let server: Server;
beforeAll(async () => { if (!chromiumMissing) server = await startDevServer(); }, 120_000);
afterAll(async () => { await server?.stop(); });

describe.skipIf(chromiumMissing).each(runs)('page ($name)', (run) => {
  let browser: Browser;
  let rec: PageRecord;
  const url = () => `${server.origin}/?window=${WINDOW}` + (TRAINED ? '' : '&model=e2e-model/');
  const state = () => rec.page.evaluate(() => document.body.dataset.state);
  const last = () => rec.page.evaluate(() => window.__tdcn.lastResult()) as Promise<LastResult | null>;
  const waitReady = async (timeout = 240_000) => {
    const s = await settledState(rec.page, timeout);
    expect(s, await bannerText(rec.page)).toBe('ready');
  };

  beforeAll(async () => {
    browser = await launch(run.webgpu);
    rec = await openPage(browser, server.origin, TRAINED ? {} : { '/e2e-model/': FIXTURE });
  }, 60_000);
  afterAll(async () => { await browser?.close(); });

  it('loads with the model and the sample retargeted and playing, without console errors', async () => {
    await rec.page.goto(url());
    await waitReady();
    const info = await rec.page.evaluate(() => ({
      backend: document.body.dataset.backend, renderer: window.__tdcn.renderer(), source: window.__tdcn.source(),
      counter: document.querySelector('#frame-counter')?.textContent,
    }));
    expect(info.backend).toBe(backendOf(run));
    expect(info.renderer).toBe(run.renderer);
    expect(info.source).toEqual({ fileName: 'cmu_01_01_jumps.bvh', frameCount: 600, format: 'bvh', clips: ['cmu_01_01_jumps.bvh'], clipIndex: 0 });
    const r = await last();
    expect(r).not.toBeNull();
    expect(r!.method).toBe('tdcn');
    expect(r!.backend).toBe(backendOf(run));
    expect(r!.frameCount).toBe(600);
    expect(r!.positions.length).toBe(600 * 22 * 3);
    expect(r!.positions.every(Number.isFinite)).toBe(true);
    outputs[run.name] = r!;
    // Playing: the frame counter moves.
    const f0 = await rec.page.evaluate(() => document.querySelector('#frame-counter')!.textContent);
    await rec.page.waitForFunction((t) => document.querySelector('#frame-counter')!.textContent !== t, f0, { timeout: 20_000 });
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('shows both characters side by side (screenshot)', async () => {
    await rec.page.screenshot({ path: path.join(RESULTS, `page-${run.name}.png`) });
    if (!TRAINED) {
      await rec.page.click('label:has(#method-copy)');
      await waitReady(30_000);
    }
    const counts = await characterPixels(rec.page, `view-${run.name}`);
    expect(counts.leftSource, JSON.stringify(counts)).toBeGreaterThan(400);
    expect(counts.rightRetargeted, JSON.stringify(counts)).toBeGreaterThan(150);
    expect(counts.rightSource, JSON.stringify(counts)).toBeLessThan(counts.leftSource / 4);
    expect(counts.leftRetargeted, JSON.stringify(counts)).toBeLessThan(counts.rightRetargeted / 4);
    // With both shown, a ghost of the other method joins the retargeted character.
    await rec.page.check('#show-both');
    await rec.page.waitForTimeout(500);
    await rec.page.screenshot({ path: path.join(RESULTS, `page-${run.name}-both.png`) });
    expect(await rec.page.locator('#legend .swatch.ghost').count()).toBe(1);
    await rec.page.uncheck('#show-both');
    if (!TRAINED) {
      await rec.page.click('label:has(#method-tdcn)');
      await waitReady(30_000);
    }
  }, 120_000);

  it('"Clean feet" shows and reports the library\'s cleanFeet of the result (copy method, the sample)', async () => {
    await rec.page.click('label:has(#method-copy)');
    await waitReady(30_000);
    const plain = (await last())!;
    expect(plain.feetCleaned).toBe(false);
    await rec.page.check('#clean-feet');
    const cleaned = (await last())!;
    expect(cleaned.feetCleaned).toBe(true);
    expect(await rec.page.locator('#legend').textContent()).toMatch(/feet cleaned/);
    // The same numbers as the library on the same clip and target (to 1e-3 cm).
    const clip = importBvh(SAMPLE).clip;
    const rig = presetRig(plain.target.replace(/^preset:/, ''));
    const m = cleanFeet(copyRetarget(clip, rig.skeleton), sourceFootContacts(clip));
    const expected = forwardKinematics(m.skeleton.parents, m.skeleton.offsets, m.rotations, m.rootPositions).positions;
    let worst = 0;
    for (let i = 0; i < expected.length; i++) worst = Math.max(worst, Math.abs(expected[i] - cleaned.positions[i]));
    expect(worst).toBeLessThan(1e-3);
    expect(cleaned.positions.some((x, i) => Math.abs(x - plain.positions[i]) > 1)).toBe(true); // it did move
    await rec.page.uncheck('#clean-feet');
    expect((await last())!.positions).toEqual(plain.positions);
    await rec.page.click('label:has(#method-tdcn)');
    await waitReady();
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('retargets a BVH dropped on the page', async () => {
    const text = cutBvh(SAMPLE, 240);
    await rec.page.evaluate((t) => {
      const dt = new DataTransfer();
      dt.items.add(new File([t], 'dropped_walk.bvh', { type: 'text/plain' }));
      const target = document.querySelector('#view')!;
      for (const type of ['dragenter', 'dragover', 'drop']) {
        target.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
      }
    }, text);
    await rec.page.waitForFunction(() => window.__tdcn.source()?.fileName === 'dropped_walk.bvh', null, { timeout: 10_000 });
    await waitReady();
    const r = await last();
    expect(r!.source).toBe('dropped_walk.bvh');
    expect(r!.frameCount).toBe(240);
    expect(r!.backend).toBe(backendOf(run));
    expect(await rec.page.locator('#source-name').textContent()).toBe('dropped_walk.bvh');
  }, 300_000);

  it('re-runs when the target preset changes', async () => {
    const before = await last();
    await rec.page.selectOption('#target-preset', 'tall');
    await rec.page.waitForFunction(() => window.__tdcn.lastResult()?.target === 'preset:tall', null, { timeout: 240_000, polling: 200 });
    await waitReady();
    const after = await last();
    expect(after!.frameCount).toBe(before!.frameCount);
    const diff = Math.max(...after!.positions.map((v, i) => Math.abs(v - before!.positions[i])));
    expect(diff).toBeGreaterThan(1);
  }, 300_000);

  it.skipIf(!CMU_MODEL)('switches to the CMU-only model and back, keeping the loaded clip and target', async () => {
    // onto 'tall' (the CMU rig scaled uniformly, the sample's own proportions) both self-referenced models give
    // the copy exactly: compare them on a target of other proportions
    const tall = await last();
    await rec.page.selectOption('#target-preset', 'child');
    await rec.page.waitForFunction((g) => { const r = window.__tdcn.lastResult(); return !!r && r.method === 'tdcn' && JSON.stringify(r.positions.slice(0, 6)) !== g; },
      JSON.stringify(tall!.positions.slice(0, 6)), { timeout: 240_000, polling: 200 });
    await waitReady();
    const before = await last();
    const source = await rec.page.evaluate(() => window.__tdcn.source());
    await rec.page.selectOption('#model-select', 'models/cmu/');
    await rec.page.waitForFunction(() => document.querySelector('#model-name')?.textContent === 'cmu', null, { timeout: 240_000 });
    await rec.page.waitForFunction((g) => { const r = window.__tdcn.lastResult(); return !!r && r.method === 'tdcn' && JSON.stringify(r.positions.slice(0, 6)) !== g; },
      JSON.stringify(before!.positions.slice(0, 6)), { timeout: 240_000, polling: 200 });
    await waitReady();
    expect(await rec.page.evaluate(() => window.__tdcn.source())).toEqual(source);
    const r = await last();
    expect(r!.target).toBe(before!.target);
    expect(r!.frameCount).toBe(before!.frameCount);
    expect(r!.positions.every(Number.isFinite)).toBe(true);
    await rec.page.selectOption('#model-select', 'models/default/');
    await rec.page.waitForFunction(() => document.querySelector('#model-name')?.textContent === 'default', null, { timeout: 240_000 });
    await waitReady();
    await rec.page.selectOption('#target-preset', 'tall'); // the later tests expect the tall target
    await rec.page.waitForFunction((n) => window.__tdcn.lastResult()?.target === n, tall!.target, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect(rec.errors).toEqual([]);
  }, 600_000);

  it('exports a BVH with the target rig and the source frame count', async () => {
    const [download] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-bvh')]);
    expect(download.suggestedFilename()).toMatch(/\.bvh$/);
    const file = await download.path();
    const text = readFileSync(file, 'utf8');
    const out = parseBvh(text, { fileName: download.suggestedFilename() });
    const template = presetRig('tall').source!.bvh;
    expect(out.frameCount).toBe(240);
    expect(out.frameTime).toBeCloseTo(1 / 120, 6);
    expect(out.joints.map((j) => j.name)).toEqual(template.joints.map((j) => j.name));
    for (let j = 0; j < out.joints.length; j++) {
      for (let k = 0; k < 3; k++) expect(out.joints[j].offset[k]).toBeCloseTo(template.joints[j].offset[k], 3);
    }
    expect(Array.from(out.values).every(Number.isFinite)).toBe(true);
  }, 60_000);

  it('reports a broken file by name and keeps the loaded clip playing', async () => {
    const before = await last();
    const broken = 'HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n  CHANNELS 6 Xposition\n';
    await rec.page.setInputFiles('#source-input', { name: 'broken.bvh', mimeType: 'text/plain', buffer: Buffer.from(broken) });
    await rec.page.waitForFunction(() => document.body.dataset.state === 'error', null, { timeout: 10_000 });
    const banner = await bannerText(rec.page);
    expect(banner).toContain('broken.bvh');
    expect(banner).toMatch(/broken\.bvh:\d+/);
    expect(await rec.page.evaluate(() => window.__tdcn.source()?.fileName)).toBe('dropped_walk.bvh');
    const after = await last();
    expect(after!.target).toBe(before!.target);
    expect(after!.positions).toEqual(before!.positions);
    const f0 = await rec.page.evaluate(() => document.querySelector('#frame-counter')!.textContent);
    await rec.page.waitForFunction((t) => document.querySelector('#frame-counter')!.textContent !== t, f0, { timeout: 20_000 });
    // The console carries the page's own warning about the file, not an error.
    expect(rec.errors).toEqual([]);
  }, 60_000);

  it('re-runs once, debounced, while a proportion slider moves; the last value wins', async () => {
    for (const v of ['1.1', '1.2', '1.3', '1.4']) await rec.page.fill('#slider-leg', v);
    await rec.page.waitForFunction(() => /scaled/.test(window.__tdcn.lastResult()?.target ?? ''), null, { timeout: 240_000, polling: 200 });
    await waitReady();
    const r = await last();
    const expected = scaleRig(presetRig('tall'), { height: 1, leg: 1.4, arm: 1, torso: 1 }).skeleton.offsets;
    expect(r!.targetOffsets.length).toBe(expected.length);
    for (let i = 0; i < expected.length; i++) expect(r!.targetOffsets[i]).toBeCloseTo(expected[i], 3);
    expect(await rec.page.locator('#value-leg').textContent()).toBe('×1.40');
    await rec.page.click('#proportions-reset');
    await rec.page.waitForFunction(() => window.__tdcn.lastResult()?.target === 'preset:tall', null, { timeout: 240_000, polling: 200 });
    await waitReady();
  }, 300_000);

  it('reports virtual joints and takes a manual mapping override', async () => {
    // A rig without a left toe joint: LeftToeBase becomes virtual, and the page says so.
    const text = writeBvh(removeLeaf(parseBvh(cutBvh(SAMPLE, 120)), 'LeftToeBase'));
    await rec.page.setInputFiles('#source-input', { name: 'no_left_toe.bvh', mimeType: 'text/plain', buffer: Buffer.from(text) });
    await rec.page.waitForFunction(() => window.__tdcn.source()?.fileName === 'no_left_toe.bvh', null, { timeout: 10_000 });
    await waitReady();
    const virtualNote = rec.page.locator('#mapping-source .note-virtual');
    expect(await virtualNote.textContent()).toContain('LeftToeBase');
    expect(await rec.page.locator('#mapping-source select[data-canonical="LeftToeBase"]').inputValue()).toBe('');
    expect(await rec.page.locator('#mapping-source tr.virtual').count()).toBe(1);
    // Override: Spine2 made virtual by hand, then mapped back to the file's Spine1.
    const spine2 = rec.page.locator('#mapping-source select[data-canonical="Spine2"]');
    expect(await spine2.inputValue()).toBe('Spine1');
    await spine2.selectOption('');
    await rec.page.waitForFunction(() => document.querySelectorAll('#mapping-source tr.virtual').length === 2, null, { timeout: 10_000 });
    await waitReady();
    expect(await virtualNote.textContent()).toContain('Spine2');
    expect(await rec.page.locator('#mapping-source tr.overridden').count()).toBe(1);
    await rec.page.locator('#mapping-source select[data-canonical="Spine2"]').selectOption('Spine1');
    await rec.page.waitForFunction(() => document.querySelectorAll('#mapping-source tr.virtual').length === 1, null, { timeout: 10_000 });
    await waitReady();
    expect((await last())!.frameCount).toBe(120);
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('takes a BVH dropped on the target panel as the target skeleton', async () => {
    // The sample's rig with every bone 30% longer, dropped on the target panel.
    const bvh = parseBvh(cutBvh(SAMPLE, 30));
    const big = writeBvh({
      ...bvh,
      joints: bvh.joints.map((j) => ({
        ...j, offset: j.offset.map((v) => v * 1.3) as [number, number, number],
        endSites: j.endSites.map((e) => e.map((v) => v * 1.3) as [number, number, number]),
      })),
    });
    await rec.page.evaluate((t) => {
      const dt = new DataTransfer();
      dt.items.add(new File([t], 'big_target.bvh', { type: 'text/plain' }));
      const panel = document.querySelector('#target-panel h2')!;
      for (const type of ['dragenter', 'dragover', 'drop']) {
        panel.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
      }
    }, big);
    await rec.page.waitForFunction(() => window.__tdcn.lastResult()?.target === 'big_target.bvh', null, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect(await rec.page.evaluate(() => window.__tdcn.source()?.fileName)).toBe('no_left_toe.bvh');
    expect(await rec.page.locator('#mapping-target select').count()).toBe(22);
    const [download] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-bvh')]);
    const out = parseBvh(readFileSync(await download.path(), 'utf8'));
    expect(out.frameCount).toBe(120);
    const target = parseBvh(big);
    expect(out.joints.map((j) => j.name)).toEqual(target.joints.map((j) => j.name));
    for (let j = 0; j < out.joints.length; j++) {
      for (let k = 0; k < 3; k++) expect(out.joints[j].offset[k]).toBeCloseTo(target.joints[j].offset[k], 3);
    }
  }, 300_000);

  it('shows the units of the source and of a file target, and redoes the retarget when they are changed', async () => {
    // State from the previous test: source no_left_toe.bvh (CMU units), target big_target.bvh (the same rig 1.3x).
    expect(await rec.page.locator('#source-units-row').isVisible()).toBe(true);
    expect(await rec.page.locator('#source-units').inputValue()).toBe('cmu');
    expect(await rec.page.locator('#source-units-note').textContent()).toMatch(/^detected from the rig's size · height 13\d cm$/);
    expect(await rec.page.locator('#target-units-row').isVisible()).toBe(true);
    expect(await rec.page.locator('#target-units').inputValue()).toBe('cmu');
    const before = (await last())!;
    // The target read as cm instead: every target bone is 1/5.64 as long, and the retarget is redone.
    await rec.page.selectOption('#target-units', 'cm');
    const size = (o: number[]) => o.reduce((a, v) => a + Math.abs(v), 0);
    await rec.page.waitForFunction((s0) => {
      const r = window.__tdcn.lastResult();
      return !!r && r.targetOffsets.reduce((a, v) => a + Math.abs(v), 0) < 0.5 * s0;
    }, size(before.targetOffsets), { timeout: 240_000, polling: 200 });
    await waitReady();
    const asCm = (await last())!;
    for (let i = 0; i < asCm.targetOffsets.length; i++) expect(asCm.targetOffsets[i]).toBeCloseTo(before.targetOffsets[i] * 0.45 / 2.54, 3);
    expect(await rec.page.locator('#target-units-note').textContent()).toMatch(/^chosen · height \d+ cm$/);
    // The source read as inches: its root path, so the result, changes; the note says it was chosen.
    await rec.page.selectOption('#source-units', 'inch');
    await rec.page.waitForFunction(() => document.querySelector('#source-units-note')?.textContent?.startsWith('chosen'), null, { timeout: 10_000 });
    await waitReady();
    const asInch = (await last())!;
    expect(asInch.frameCount).toBe(before.frameCount);
    expect(Math.max(...asInch.positions.map((v, i) => Math.abs(v - asCm.positions[i])))).toBeGreaterThan(1);
    expect(await rec.page.locator('#source-units').inputValue()).toBe('inch');
    // A preset target has no units to choose.
    await rec.page.selectOption('#target-preset', 'child');
    await rec.page.waitForFunction(() => window.__tdcn.lastResult()?.target === 'preset:child', null, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect(await rec.page.locator('#target-units-row').isVisible()).toBe(false);
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('shows the reader\'s warning for frame lines beyond "Frames:"', async () => {
    const rows = cutBvh(SAMPLE, 60).replace('Frames: 60', 'Frames: 50');
    await rec.page.setInputFiles('#source-input', { name: 'short_header.bvh', mimeType: 'text/plain', buffer: Buffer.from(rows) });
    await rec.page.waitForFunction(() => window.__tdcn.source()?.fileName === 'short_header.bvh', null, { timeout: 10_000 });
    await waitReady();
    const warning = rec.page.locator('#source-warnings');
    expect(await warning.isVisible()).toBe(true);
    expect(await warning.textContent()).toMatch(/short_header\.bvh: 10 frame line\(s\) after the 50 declared by "Frames:" were ignored/);
    expect((await last())!.frameCount).toBe(50);
    // A clean file clears it; a UTF-16 file is read like any other.
    await rec.page.setInputFiles('#source-input', { name: 'utf16.bvh', mimeType: 'text/plain', buffer: Buffer.from('\ufeff' + cutBvh(SAMPLE, 40), 'utf16le') });
    await rec.page.waitForFunction(() => window.__tdcn.source()?.fileName === 'utf16.bvh', null, { timeout: 10_000 });
    await waitReady();
    expect(await warning.isVisible()).toBe(false);
    expect((await last())!.frameCount).toBe(40);
    expect(await rec.page.locator('#source-units').inputValue()).toBe('cmu'); // a new file: detected again
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('made no request outside its own origin', () => {
    expect(rec.foreign).toEqual([]);
  });
});

describe.skipIf(chromiumMissing)('backends', () => {
  // Only meaningful when the WebGPU run ran on WebGPU (not for a self-referenced default: see SELF_REFERENCED).
  it.skipIf(SELF_REFERENCED)('WebGPU and WASM outputs agree to 1e-3', () => {
    const a = outputs.webgpu, b = outputs.wasm;
    expect(a && b, 'both runs produced a result').toBeTruthy();
    expect(a.positions.length).toBe(b.positions.length);
    let max = 0, scale = 1;
    for (let i = 0; i < a.positions.length; i++) {
      max = Math.max(max, Math.abs(a.positions[i] - b.positions[i]));
      scale = Math.max(scale, Math.abs(b.positions[i]));
    }
    console.log(`max |webgpu - wasm| over ${a.positions.length} coordinates: ${max.toExponential(3)} cm (max |x| ${scale.toFixed(1)} cm)`);
    expect(max / scale).toBeLessThan(1e-3);
  });
});
