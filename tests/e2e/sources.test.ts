/**
 * Every motion format the library reads, as the page's source (one run, no WebGPU flag: WASM inference,
 * WebGL2 renderer; page.test.ts covers the two backends on BVH): an FBX exported by Blender
 * (tests/helpers/blender.ts), a skinned GLB with two animations exported by three.js's GLTFExporter
 * (tests/helpers/gltf-clips.ts), and a VRMA written by the library's `writeVrma`, each dropped on the source
 * panel, each played onto a preset and onto a character (a GLB made by tests/helpers/characters.ts) with both
 * methods and the clean-up; the clip picker switching the GLB's animations; one clear message for files that
 * are no source (an image, a GLB or FBX character without animation) with the previous source still playing; and
 * *Export VRMA*, a file `importMotion` reads back with the shown clip's frame count.
 */
import { existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import type { Browser } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { copyRetarget, importBvh, importMotion, presetRig, writeVrma } from '../../src/index.js';
import { blenderExport } from '../helpers/blender.js';
import { makeHumanoidGlb } from '../helpers/characters.js';
import { makeHumanoidFbx } from '../helpers/fbx.js';
import { bvhFrames, bvhPair, exportGlb } from '../helpers/gltf-clips.js';
import { readData } from '../helpers/data.js';
import {
  ROOT, bannerText, chromiumMissing, dropFiles, launch, openPage, settledState, startDevServer, type PageRecord, type Server,
} from './harness.js';

const TRAINED = existsSync(path.join(ROOT, 'public/models/default/model.json'));
const FIXTURE = path.join(ROOT, 'tests/fixtures/tiny-model');
const WINDOW = 64;

type LastResult = NonNullable<ReturnType<Window['__tdcn']['lastResult']>>;
interface Fixture { name: string; bytes: Uint8Array; format: string; frames: number }

/** The three sources and the character, made once (Blender's FBX is cached under .cache/exporters). */
async function makeFixtures(): Promise<{ fbx: Fixture; glb: Fixture & { clips: string[]; frames2: number }; vrma: Fixture; character: Fixture }> {
  const dir = path.join(tmpdir(), 'tdcn-page-sources');
  mkdirSync(dir, { recursive: true });
  const bvh = path.join(dir, 'walk90.bvh');
  writeFileSync(bvh, bvhFrames(readData('test.bvh'), 0, 90));
  // test.bvh is in cm: 0.01 makes Blender's scene metres, which its FBX export writes as cm.
  const fbx = new Uint8Array(readFileSync(blenderExport(bvh, { format: 'fbx', scale: 0.01, frames: 90 })));
  const walk = bvhPair('test.bvh', 0, 90, 'walk'), turn = bvhPair('test.bvh', 300, 45, 'turn');
  const glb = await exportGlb(walk.bones, [walk.clip, turn.clip], true); // skinned: a character with animations
  const rig = presetRig('tall');
  const jumps = importBvh(bvhFrames(readFileSync(path.join(ROOT, 'public/samples/cmu_01_01_jumps.bvh'), 'utf8'), 0, 150));
  const vrma = writeVrma(copyRetarget(jumps.clip, rig.skeleton), rig, { name: 'jumps on tall' });
  return {
    fbx: { name: 'blender_walk.fbx', bytes: fbx, format: 'fbx', frames: 90 },
    glb: { name: 'two_clips.glb', bytes: glb, format: 'gltf', frames: 90, clips: ['walk', 'turn'], frames2: 45 },
    vrma: { name: 'jumps.vrma', bytes: vrma, format: 'vrma', frames: 150 },
    character: { name: 'made.glb', bytes: await makeHumanoidGlb({ prefix: 'mixamorig:' }), format: 'gltf', frames: 0 },
  };
}

let server: Server;
let browser: Browser;
let rec: PageRecord;
let fx: Awaited<ReturnType<typeof makeFixtures>>;
const last = () => rec.page.evaluate(() => window.__tdcn.lastResult()) as Promise<LastResult | null>;
const source = () => rec.page.evaluate(() => window.__tdcn.source());
const waitReady = async (timeout = 240_000) => {
  const s = await settledState(rec.page, timeout);
  expect(s, await bannerText(rec.page)).toBe('ready');
};
/** Drop a source file on the source panel and wait until it is retargeted onto the current target. */
async function dropSource(f: Fixture, target: string): Promise<void> {
  await dropFiles(rec.page, '#source-panel h2', [f]);
  await rec.page.waitForFunction(({ n, t }) => window.__tdcn.source()?.fileName === n && window.__tdcn.lastResult()?.source === n && window.__tdcn.lastResult()?.target === t,
    { n: f.name, t: target }, { timeout: 240_000, polling: 200 });
  await waitReady();
}
/** Both methods and the clean-up on what is loaded: each shows a finite result of the source's length. */
async function bothMethodsAndCleanFeet(frames: number): Promise<void> {
  for (const method of ['copy', 'tdcn'] as const) {
    await rec.page.click(`label:has(#method-${method})`);
    await waitReady();
    await rec.page.check('#clean-feet');
    await waitReady();
    const r = (await last())!;
    expect([r.method, r.feetCleaned, r.frameCount]).toEqual([method, true, frames]);
    expect(r.positions.every(Number.isFinite)).toBe(true);
    await rec.page.uncheck('#clean-feet');
    await waitReady();
    expect((await last())!.feetCleaned).toBe(false);
  }
}

beforeAll(async () => {
  if (chromiumMissing) return;
  fx = await makeFixtures();
  server = await startDevServer();
  browser = await launch(false);
  rec = await openPage(browser, server.origin, TRAINED ? {} : { '/e2e-model/': FIXTURE });
  await rec.page.goto(`${server.origin}/?window=${WINDOW}${TRAINED ? '' : '&model=e2e-model/'}`);
  await waitReady();
}, 300_000);
afterAll(async () => { await browser?.close(); await server?.stop(); });

describe.skipIf(chromiumMissing)('sources', () => {
  it("plays a Blender FBX onto a preset, with the units the file declares (or the user's), both methods and the clean-up", async () => {
    await dropSource(fx.fbx, 'preset:child');
    expect(await source()).toMatchObject({ format: 'fbx', frameCount: 90, clips: ['Scene'], clipIndex: 0 });
    expect((await last())!.frameCount).toBe(90);
    expect(await rec.page.locator('#source-info').textContent()).toMatch(/^FBX · 90 frames · 30 fps/);
    expect(await rec.page.locator('#source-units').inputValue()).toBe('cm');
    expect(await rec.page.locator('#source-units-note').textContent()).toMatch(/^declared by the FBX file · height \d+ cm$/);
    expect(await rec.page.locator('#source-clip-row').isVisible()).toBe(false);
    expect(await rec.page.locator('#mapping-source select').count()).toBe(22);
    await bothMethodsAndCleanFeet(90);
    // The units selector overrides what the file declares: read as mm, the rig is a tenth as tall.
    const tall = Number(/height (\d+) cm/.exec((await rec.page.locator('#source-units-note').textContent())!)![1]);
    await rec.page.selectOption('#source-units', 'mm');
    await rec.page.waitForFunction(() => document.querySelector('#source-units-note')?.textContent?.startsWith('chosen'), null, { timeout: 20_000 });
    await waitReady();
    const small = Number(/height (\d+) cm/.exec((await rec.page.locator('#source-units-note').textContent())!)![1]);
    expect(Math.abs(small - tall / 10)).toBeLessThanOrEqual(1);
    expect((await source())!.frameCount).toBe(90);
    expect(rec.errors).toEqual([]);
  }, 600_000);

  it('reads a GLB with two animations; the clip picker lists them and switches', async () => {
    await dropSource(fx.glb, 'preset:child');
    expect(await source()).toMatchObject({ format: 'gltf', frameCount: 90, clips: fx.glb.clips, clipIndex: 0 });
    expect(await rec.page.locator('#source-units-note').textContent()).toMatch(/^declared by the glTF file/);
    expect(await rec.page.locator('#source-clip-row').isVisible()).toBe(true);
    expect(await rec.page.locator('#source-clip option').allTextContents()).toEqual(fx.glb.clips);
    await rec.page.selectOption('#source-clip', '1');
    await rec.page.waitForFunction(() => window.__tdcn.source()?.clipIndex === 1 && window.__tdcn.lastResult()?.frameCount === 45, null, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect(await source()).toMatchObject({ fileName: fx.glb.name, frameCount: fx.glb.frames2, clipIndex: 1 });
    expect(await rec.page.locator('#source-clip').inputValue()).toBe('1');
    expect(await rec.page.locator('#legend').textContent()).toContain(`${fx.glb.name} · turn`);
    await rec.page.selectOption('#source-clip', '0');
    await rec.page.waitForFunction(() => window.__tdcn.source()?.clipIndex === 0 && window.__tdcn.lastResult()?.frameCount === 90, null, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect(rec.errors).toEqual([]);
  }, 600_000);

  it('reads a VRMA written by writeVrma, and exports a VRMA that importMotion reads back with the same frame count', async () => {
    await dropSource(fx.vrma, 'preset:child');
    expect(await source()).toMatchObject({ format: 'vrma', frameCount: 150 });
    const r = (await last())!;
    const [download] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-vrma')]);
    expect(download.suggestedFilename()).toBe('jumps-child.vrma');
    const back = await importMotion(new Uint8Array(readFileSync(await download.path())), { fileName: 'jumps-child.vrma' });
    expect(back.format).toBe('vrma');
    expect(back.clip.frameCount).toBe(r.frameCount);
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('plays each source onto a character, with both methods and the clean-up, and exports it as VRMA', async () => {
    await dropFiles(rec.page, '#target-panel h2', [fx.character]);
    await rec.page.waitForFunction((n) => window.__tdcn.character()?.fileName === n && window.__tdcn.lastResult()?.target === n, fx.character.name, { timeout: 240_000, polling: 200 });
    await waitReady();
    for (const f of [fx.fbx, fx.glb, fx.vrma]) {
      await dropSource(f, fx.character.name);
      expect((await source())!.format).toBe(f.format);
      const info = (await rec.page.evaluate(() => window.__tdcn.character()))!;
      expect(info.joints.length).toBe(22);
      expect(info.positions.every(Number.isFinite)).toBe(true);
      expect((await last())!.frameCount).toBe(f.frames);
    }
    await bothMethodsAndCleanFeet(fx.vrma.frames);
    const [download] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-vrma')]);
    expect(download.suggestedFilename()).toBe('jumps-made.vrma');
    const back = await importMotion(new Uint8Array(readFileSync(await download.path())), { fileName: 'jumps-made.vrma' });
    expect(back.clip.frameCount).toBe(fx.vrma.frames);
    expect(rec.errors).toEqual([]);
  }, 900_000);

  it('an image or a character (GLB, FBX) without animation is refused with one message, and the previous source plays on', async () => {
    const before = (await last())!;
    const png = new Uint8Array([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0, 13, 0x49, 0x48, 0x44, 0x52]);
    for (const [name, bytes, message] of [
      ['photo.png', png, /Could not load photo\.png as the source.*photo\.png: is a PNG image, not a motion file/],
      ['still.glb', fx.character.bytes, /still\.glb: a glTF file \(GLB\) has no animation; drop it on the target panel to use it as a character/],
      ['still.fbx', new TextEncoder().encode(makeHumanoidFbx()), /still\.fbx: ASCII FBX has no animation; drop it on the target panel to use it as a character/],
    ] as const) {
      await dropFiles(rec.page, '#source-panel h2', [{ name, bytes }]);
      await rec.page.waitForFunction((n) => document.body.dataset.state === 'error' && !!document.querySelector('#error-banner')?.textContent?.includes(n), name, { timeout: 20_000 });
      expect(await bannerText(rec.page)).toMatch(message);
      expect((await source())!.fileName).toBe(fx.vrma.name);
      const after = (await last())!;
      expect([after.source, after.target]).toEqual([before.source, before.target]);
      expect(await rec.page.evaluate(() => window.__tdcn.character()?.fileName)).toBe(fx.character.name);
    }
    const f0 = await rec.page.evaluate(() => document.querySelector('#frame-counter')!.textContent);
    await rec.page.waitForFunction((t) => document.querySelector('#frame-counter')!.textContent !== t, f0, { timeout: 20_000 });
    expect(rec.foreign).toEqual([]);
  }, 120_000);

  it('plays a glTF source onto a BVH rig dropped on the target panel, and exports it as BVH and VRMA', async () => {
    await dropSource(fx.glb, (await last())!.target);
    const rigText = bvhFrames(readData('test.bvh'), 0, 2);
    await dropFiles(rec.page, '#target-panel h2', [{ name: 'lafan_rig.bvh', bytes: new TextEncoder().encode(rigText) }]);
    await rec.page.waitForFunction(() => window.__tdcn.lastResult()?.target === 'lafan_rig.bvh', null, { timeout: 240_000, polling: 200 });
    await waitReady();
    expect((await last())!.frameCount).toBe(fx.glb.frames);
    const [bvh] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-bvh')]);
    expect(readFileSync(await bvh.path(), 'utf8')).toMatch(/^HIERARCHY\nROOT Hips\n[\s\S]*\nFrames: 90\n/);
    const [vrma] = await Promise.all([rec.page.waitForEvent('download'), rec.page.click('#export-vrma')]);
    expect(vrma.suggestedFilename()).toBe('two_clips-lafan_rig.vrma');
    expect((await importMotion(new Uint8Array(readFileSync(await vrma.path())))).clip.frameCount).toBe(fx.glb.frames);
    expect(rec.errors).toEqual([]);
  }, 300_000);
});
