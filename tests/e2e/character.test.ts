/**
 * A skinned character as the target, in the page, run twice like page.test.ts (WebGPU on SwiftShader, and
 * no WebGPU flag: WASM inference, WebGL2 renderer): drop the character on the target panel, the page gets
 * ready, the mesh is drawn (pixels that change when it is hidden), the skinned joints posed by three.js's
 * AnimationMixer sit where the library's FK puts them (0.01 cm), *Export glTF* downloads a GLB with one
 * animation of the source's length, a VRM maps by its bone map, an FBX (written by tests/helpers/fbx.ts)
 * is converted in the page and plays the same way, and broken or skinless files leave the previous target
 * in place. The character is one of ../shared/characters/valid when present, else a
 * humanoid made with three.js (tests/helpers/characters.ts).
 */
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import type { Browser, Page } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { readGltf } from '../../src/index.js';
import { avatarFiles, loadGlb, makeHumanoidGlb, readAvatar } from '../helpers/characters.js';
import { makeHumanoidFbx } from '../helpers/fbx.js';
import {
  ROOT, RESULTS, bannerText, chromiumMissing, decodePng, dropFiles, launch, openPage, settledState, startDevServer, type PageRecord, type Server,
} from './harness.js';

const TRAINED = existsSync(path.join(ROOT, 'public/models/default/model.json'));
const FIXTURE = path.join(ROOT, 'tests/fixtures/tiny-model');
const WINDOW = 64;
const SAMPLE_FRAMES = 600;

const runs = [
  { name: 'webgpu', webgpu: true },
  { name: 'wasm', webgpu: false },
] as const;

const drop = dropFiles;

/** Pixels of the 3D view that differ by more than 40 (sum of RGB) between two screenshots. */
async function changedPixels(page: Page, a: Buffer, b: Buffer): Promise<number> {
  const images = [await decodePng(page, a), await decodePng(page, b)] as const;
  const n = await page.evaluate(([{ data: p }, { data: q }]) => {
    let n = 0;
    for (let i = 0; i < p.length; i += 4) if (Math.abs(p[i] - q[i]) + Math.abs(p[i + 1] - q[i + 1]) + Math.abs(p[i + 2] - q[i + 2]) > 40) n++;
    return n;
  }, images);
  await Promise.all(images.map((h) => h.dispose()));
  return n;
}

let server: Server;
beforeAll(async () => { if (!chromiumMissing) server = await startDevServer(); }, 120_000);
afterAll(async () => { await server?.stop(); });

describe.skipIf(chromiumMissing).each(runs)('character target ($name)', (run) => {
  let browser: Browser;
  let rec: PageRecord;
  const avatar = avatarFiles()[0];
  let character: { name: string; bytes: Uint8Array };
  const url = () => `${server.origin}/?window=${WINDOW}` + (TRAINED ? '' : '&model=e2e-model/');
  const waitReady = async (timeout = 240_000) => {
    const s = await settledState(rec.page, timeout);
    expect(s, await bannerText(rec.page)).toBe('ready');
  };
  const hook = () => rec.page.evaluate(() => window.__tdcn.character());

  beforeAll(async () => {
    character = avatar ? { name: avatar, bytes: readAvatar(avatar) } : { name: 'made.glb', bytes: await makeHumanoidGlb({ prefix: 'mixamorig:' }) };
    browser = await launch(run.webgpu);
    rec = await openPage(browser, server.origin, TRAINED ? {} : { '/e2e-model/': FIXTURE });
    await rec.page.goto(url());
    await waitReady();
  }, 300_000);
  afterAll(async () => { await browser?.close(); });

  it('takes a character dropped on the target panel, draws its mesh, and poses it as the library computes', async () => {
    await drop(rec.page, '#target-panel h2', [character]);
    await rec.page.waitForFunction((n) => window.__tdcn.character()?.fileName === n && window.__tdcn.lastResult()?.target === n, character.name, { timeout: 240_000, polling: 200 });
    await waitReady();
    const info = (await hook())!;
    expect(info.meshCount).toBeGreaterThan(0);
    expect(info.joints.length).toBe(22);
    expect(await rec.page.locator('#mapping-target select').count()).toBe(22);
    expect(await rec.page.locator('#slider-leg').isDisabled()).toBe(true);
    expect(await rec.page.locator('#slider-note').textContent()).toMatch(/off for a character/);

    // Pause, then read the skinned character's joints and the library's FK of the same frame together.
    await rec.page.click('#play');
    await rec.page.waitForTimeout(200);
    const both = await rec.page.evaluate(() => ({ c: window.__tdcn.character()!, r: window.__tdcn.lastResult()! }));
    let worst = 0;
    both.c.joints.forEach((j, k) => {
      for (let a = 0; a < 3; a++) worst = Math.max(worst, Math.abs(both.c.positions[k * 3 + a] - both.r.positions[(both.c.frame * 22 + j) * 3 + a]));
    });
    expect(worst).toBeLessThan(0.01);

    // The mesh is drawn: hiding it changes many pixels of the view.
    const style = await rec.page.addStyleTag({ content: '.legend, .topview, .view-tools { visibility: hidden !important; }' });
    await rec.page.waitForTimeout(300);
    // SwiftShader on a loaded 2-core machine can take seconds a frame: give the screenshots time.
    const shown = await rec.page.locator('#view').screenshot({ path: path.join(RESULTS, `character-${run.name}.png`), timeout: 120_000 });
    await rec.page.evaluate(() => window.__tdcn.setCharacterVisible(false));
    await rec.page.waitForTimeout(300);
    const hidden = await rec.page.locator('#view').screenshot({ timeout: 120_000 });
    await rec.page.evaluate(() => window.__tdcn.setCharacterVisible(true));
    await style.evaluate((el) => (el as HTMLElement).remove());
    const changed = await changedPixels(rec.page, shown, hidden);
    expect(changed).toBeGreaterThan(1500);
    await rec.page.screenshot({ path: path.join(RESULTS, `character-page-${run.name}.png`), timeout: 120_000 });
    await rec.page.click('#play');
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('exports the character with one animation of the source length as a GLB that three.js loads without warnings', async () => {
    const [download] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-gltf')]);
    expect(download.suggestedFilename()).toMatch(/\.glb$/);
    const bytes = new Uint8Array(readFileSync(await download.path()));
    const doc = readGltf(bytes);
    const original = readGltf(character.bytes);
    expect(doc.json.animations).toHaveLength((original.json.animations?.length ?? 0) + 1);
    const anim = doc.json.animations![doc.json.animations!.length - 1];
    expect(doc.json.accessors![anim.samplers[0].input].count).toBe(SAMPLE_FRAMES);
    expect(doc.json.meshes).toEqual(original.json.meshes);
    expect(doc.json.materials).toEqual(original.json.materials);
    expect(doc.json.extensionsUsed).toEqual(original.json.extensionsUsed);
    const { warnings } = await loadGlb(bytes);
    expect(warnings).toEqual([]);
    // Export BVH still works on the character's skeleton.
    const [bvh] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-bvh')]);
    const rootName = avatar ? 'Hips' : 'mixamorig:Hips'; // the made humanoid (no ../shared) carries Mixamo's prefix
    expect(readFileSync(await bvh.path(), 'utf8').startsWith(`HIERARCHY\nROOT ${rootName}\n`)).toBe(true);
  }, 120_000);

  it('a broken or skinless file shows an error naming it and keeps the previous target', async () => {
    const before = await rec.page.evaluate(() => window.__tdcn.lastResult()!.target);
    const doc = readGltf(await makeHumanoidGlb({}));
    const rock = structuredClone(doc.json);
    delete rock.skins;
    rock.nodes!.forEach((n) => delete n.skin);
    const { writeGlb } = await import('../../src/index.js');
    for (const [name, bytes, message] of [
      ['broken.glb', new Uint8Array([0x67, 0x6c, 0x54, 0x46, 2, 0, 0, 0, 0xff, 0xff, 0, 0]), /broken\.glb: truncated GLB/],
      ['rock.glb', writeGlb(rock, doc.buffers[0]), /rock\.glb: has no skin/],
    ] as const) {
      await rec.page.setInputFiles('#target-input', { name, mimeType: 'model/gltf-binary', buffer: Buffer.from(bytes) });
      await rec.page.waitForFunction((n) => document.body.dataset.state === 'error' && !!document.querySelector('#error-banner')?.textContent?.includes(n), name, { timeout: 20_000 });
      expect(await bannerText(rec.page)).toMatch(message);
      expect(await rec.page.evaluate(() => window.__tdcn.character()?.fileName)).toBe(character.name);
      expect(await rec.page.evaluate(() => window.__tdcn.lastResult()!.target)).toBe(before);
      expect(await rec.page.locator('#target-preset').inputValue()).toBe(`file:${character.name}`);
    }
  }, 120_000);

  it('maps a VRM by its humanoid bone map', async () => {
    await drop(rec.page, '#target-panel h2', [{ name: 'made.vrm', bytes: await makeHumanoidGlb({ naming: 'vrm', vrm: 1, aPose: true }) }]);
    await rec.page.waitForFunction(() => window.__tdcn.lastResult()?.target === 'made.vrm', null, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect(await rec.page.locator('#mapping-target select[data-canonical="LeftForeArm"]').inputValue()).toBe('J_Bip_L_LowerArm');
    expect((await hook())!.joints.length).toBe(22);
    expect(rec.foreign).toEqual([]);
  }, 300_000);

  it('takes a .gltf dropped together with its .bin, and exports one self-contained GLB', async () => {
    const doc = readGltf(await makeHumanoidGlb({ aPose: true }));
    const json = structuredClone(doc.json);
    json.buffers = [{ byteLength: json.buffers![0].byteLength, uri: 'body.bin' }];
    await drop(rec.page, '#target-panel h2', [
      { name: 'split.gltf', bytes: new TextEncoder().encode(JSON.stringify(json)) },
      { name: 'body.bin', bytes: doc.buffers[0]!.subarray(0, json.buffers[0].byteLength) },
    ]);
    await rec.page.waitForFunction(() => window.__tdcn.lastResult()?.target === 'split.gltf', null, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect((await hook())!.meshCount).toBe(1);
    const [download] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-gltf')]);
    const out = readGltf(new Uint8Array(readFileSync(await download.path())));
    expect(out.json.buffers!.every((b) => b.uri === undefined)).toBe(true);
    expect(out.json.animations).toHaveLength(1);
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('converts an FBX in the page and poses its skinned mesh as the library computes', async () => {
    await drop(rec.page, '#target-panel h2', [{ name: 'made.fbx', bytes: new TextEncoder().encode(makeHumanoidFbx()) }]);
    await rec.page.waitForFunction(() => window.__tdcn.lastResult()?.target === 'made.fbx', null, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect(await rec.page.locator('#mapping-target').textContent()).toMatch(/FBX, converted to glTF in the page/);
    expect(await rec.page.locator('#mapping-target select[data-canonical="LeftForeArm"]').inputValue()).toBe('mixamorigLeftForeArm');
    const both = await rec.page.evaluate(() => ({ c: window.__tdcn.character()!, r: window.__tdcn.lastResult()! }));
    expect(both.c.joints.length).toBe(22);
    let worst = 0;
    both.c.joints.forEach((j, k) => {
      for (let a = 0; a < 3; a++) worst = Math.max(worst, Math.abs(both.c.positions[k * 3 + a] - both.r.positions[(both.c.frame * 22 + j) * 3 + a]));
    });
    expect(worst).toBeLessThan(0.01);
    // FBX centimetres are read as centimetres: 151 cm from the toes to the head joint in the canonical T-pose
    // (metres read as centimetres would give 1.5 cm, centimetres read as metres 15,100 cm).
    const info = (await rec.page.locator('#target-info').textContent())!;
    expect(Number(/rest height (\d+) cm/.exec(info)?.[1]), info).toBeGreaterThan(140);
    expect(Number(/rest height (\d+) cm/.exec(info)?.[1]), info).toBeLessThan(160);
    const [download] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-gltf')]);
    const doc = readGltf(new Uint8Array(readFileSync(await download.path())));
    expect(doc.json.animations).toHaveLength(1);
    const { gltf, warnings } = await loadGlb(new Uint8Array(readFileSync(await download.path())));
    expect(warnings).toEqual([]);
    const hips = gltf.scene.getObjectByName('mixamorigHips')!;
    expect(hips).toBeDefined();
    expect(rec.errors).toEqual([]);
  }, 300_000);
});
