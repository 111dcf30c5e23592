/**
 * The page's live mode in Chromium (WASM inference, WebGL2 renderer), with the default model:
 *  - the loaded sample played as a stream: the stated latency (frames and ms), the per-frame times shown, the
 *    retargeted frame on screen `latency` frames behind the newest source frame; lookahead 0 follows at once;
 *    "Clean feet" runs the online foot clean-up on the stream; leaving live mode brings back what was loaded;
 *  - a WebSocket feed served by this test on 127.0.0.1 (src/cli/ws-server.ts, the server of `stream --serve`):
 *    the header, 40 good frames, a bad line, then nothing: the page names the bad frame and then the stop, the
 *    pose stays, and it equals the library's stream retargeter in Node on the same frames (the bad one replaced
 *    by the last good pose); the socket closing is named too.
 */
import { readFileSync } from 'node:fs';
import path from 'node:path';
import type { Browser } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { createStreamRetargeter, loadBundle, motionPositions, openBvhFeed, presetRig, type StreamFrame } from '../../src/index.js';
import { startWsServer, type WsClient, type WsServer } from '../../src/cli/ws-server.js';
import { dataFile } from '../helpers/data.js';
import { ROOT, bannerText, chromiumMissing, launch, openPage, settledState, startDevServer, type PageRecord, type Server } from './harness.js';

type Live = ReturnType<Window['__tdcn']['live']>;

/** Header (Frame Time 1/30 exactly, Frames: 0 as a live feed) and frame lines of LAFAN1 test.bvh from frame 600. */
function feedLines(n: number): { header: string; frames: string[] } {
  const t = readFileSync(dataFile('test.bvh'), 'utf8').split(/\r?\n/);
  const ft = t.findIndex((l) => l.startsWith('Frame Time'));
  const header = t.slice(0, ft + 1).map((l) => (l.startsWith('Frames:') ? 'Frames: 0' : l.startsWith('Frame Time') ? 'Frame Time: 0.03333333333333333' : l)).join('\n');
  return { header, frames: t.slice(ft + 1).filter((l) => l.trim()).slice(600, 600 + n) };
}

let server: Server;
let browser: Browser;
let rec: PageRecord;
const live = () => rec.page.evaluate(() => window.__tdcn.live()) as Promise<Live>;
const waitLive = (pred: string, timeout = 60_000) =>
  rec.page.waitForFunction(`(() => { const l = window.__tdcn.live(); return ${pred}; })()`, null, { timeout, polling: 100 });

beforeAll(async () => {
  if (chromiumMissing) return;
  server = await startDevServer();
  browser = await launch(false);
  rec = await openPage(browser, server.origin);
}, 120_000);
afterAll(async () => { await browser?.close(); await server?.stop(); });

describe.skipIf(chromiumMissing)('live mode', () => {
  it('plays the loaded clip as a stream: latency 40 frames (1333 ms), per-frame times; lookahead 0 follows at once; off brings the clip back', async () => {
    await rec.page.goto(`${server.origin}/?backend=wasm`);
    expect(await settledState(rec.page, 240_000), await bannerText(rec.page)).toBe('ready');
    const before = await rec.page.evaluate(() => ({ source: window.__tdcn.source(), result: window.__tdcn.lastResult() }));
    expect(before.result).not.toBeNull();
    expect(await rec.page.inputValue('#live-lookahead')).toBe('40');
    expect(await rec.page.getAttribute('#live-lookahead', 'max')).toBe('40'); // the default model's padRight
    await rec.page.check('#live-toggle');
    await waitLive('l.framesOut > 30 && l.samples > 60');
    let l = await live();
    expect(l).toMatchObject({ on: true, input: 'clip', method: 'tdcn', latencyFrames: 40, engine: 'step' });
    expect(l.latencyMs).toBeCloseTo(1333.3, 0);
    // each output comes with the push of the frame 40 later; on screen it trails at least that (answers in flight)
    expect(l.lagFrames).toBe(40);
    expect(l.framesIn - 1 - l.shownIndex).toBeGreaterThanOrEqual(40);
    expect(l.retargeted.length).toBe(66);
    expect(l.retargeted.every(Number.isFinite)).toBe(true);
    expect(l.medianMs).toBeGreaterThan(0);
    expect(l.p99Ms!).toBeGreaterThanOrEqual(l.medianMs!);
    const info = await rec.page.textContent('#live-info');
    expect(info).toMatch(/latency 40 frames \(1333 ms\), step · per frame [\d.]+ ms median, [\d.]+ ms p99/);
    expect(await rec.page.evaluate(() => document.body.dataset.shown)).toBe('live');
    // the retargeted character moves (it follows the clip)
    const p0 = l.retargeted;
    await rec.page.waitForTimeout(500);
    expect((await live()).retargeted).not.toEqual(p0);

    await rec.page.locator('#live-lookahead').fill('0'); // input + change: a new stream at lookahead 0
    await waitLive('l.latencyFrames === 0 && l.framesOut > 10');
    l = await live();
    expect(l.latencyMs).toBe(0);
    expect(l.lagFrames).toBe(0);
    expect(await rec.page.textContent('#live-info')).toMatch(/latency 0 frames \(0 ms\)/);

    // "Clean feet" while live: the same clip through the stream with the online foot clean-up
    await rec.page.check('#clean-feet');
    await waitLive('l.cleanFeet && l.latencyFrames !== null && l.framesOut > 10');
    l = await live();
    expect(l.retargeted.every(Number.isFinite)).toBe(true);
    expect(l.lagFrames).toBe(l.latencyFrames);
    expect(await rec.page.textContent('#live-info')).toMatch(/feet cleaned online/);
    await rec.page.uncheck('#clean-feet');

    await rec.page.uncheck('#live-toggle');
    l = await live();
    expect(l.on).toBe(false);
    const after = await rec.page.evaluate(() => ({ source: window.__tdcn.source(), result: window.__tdcn.lastResult(), shown: document.body.dataset.shown }));
    expect(after.source).toEqual(before.source);
    expect(after.result!.positions).toEqual(before.result!.positions); // nothing loaded was lost
    expect(after.shown).toBe('tdcn');
    expect(rec.errors).toEqual([]);
  }, 300_000);

  it('a WebSocket feed: a bad line is named, then the stop; the last good pose stays and is the library\'s stream output', async () => {
    const { header, frames } = feedLines(40);
    const bad = '1 2 3';
    let wsServer: WsServer | null = null;
    const clients: WsClient[] = [];
    try {
      wsServer = await startWsServer({ port: 0, onConnect: (c) => clients.push(c) });
      await rec.page.locator('#live-lookahead').fill('0');
      await rec.page.fill('#live-url', `ws://127.0.0.1:${wsServer.port}/`);
      await rec.page.click('#live-connect');
      for (let i = 0; i < 200 && !clients.length; i++) await new Promise((r) => setTimeout(r, 50));
      expect(clients.length).toBe(1);
      const c = clients[0];
      c.send(header);
      // two frames in one message (accepted), then one line per message at 30 fps
      c.send(`${frames[0]}\n${frames[1]}`);
      for (const f of frames.slice(2)) { c.send(f); await new Promise((r) => setTimeout(r, 33)); }
      c.send(bad); // frame 40
      await waitLive('l.message.includes("the feed stopped")', 30_000);
      const l = await live();
      expect(l).toMatchObject({ on: true, input: 'websocket', latencyFrames: 0, framesIn: 41 });
      expect(l.message).toMatch(/Live: frame 40 is bad: expected \d+ values, got 3; the last good pose is kept/);
      expect(l.message).toMatch(/Live: the feed stopped: no frame for [\d.]+ s after frame 40; the last good pose is kept/);
      await waitLive('l.shownIndex === 40');
      const pose = (await live()).retargeted;
      await rec.page.waitForTimeout(1500);
      expect((await live()).retargeted).toEqual(pose); // it stays

      // the same frames through the library in Node (frame 40 = the last good pose), at lookahead 0
      const feed = openBvhFeed(header);
      const stream = await createStreamRetargeter({
        bundle: await loadBundle(path.join(ROOT, 'public/models/default'), { stream: true }),
        source: feed.skeleton, target: presetRig('child').skeleton, lookahead: 0,
      });
      let out = null;
      const good = frames.map((f) => feed.frame(f) as StreamFrame);
      for (const f of [...good, good[39]]) out = await stream.push(f);
      await stream.dispose();
      const want = motionPositions({ skeleton: presetRig('child').skeleton, fps: 30, frameCount: 1, rotations: out!.rotations, rootPositions: out!.root });
      let d = 0;
      for (let i = 0; i < want.length; i++) d = Math.max(d, Math.abs(want[i] - pose[i]));
      expect(d).toBeLessThan(1e-3); // cm

      // the socket closes: named, the pose stays
      await wsServer.close(1000, 'end of input');
      wsServer = null;
      await waitLive('l.message.includes("the feed closed")', 10_000);
      const closed = await live();
      expect(closed.message).toMatch(/Live: the feed closed after frame 40 \(code 1000: end of input\); the last good pose is kept/);
      await rec.page.waitForTimeout(300);
      expect((await live()).retargeted).toEqual(pose);
      expect(await rec.page.isVisible('#live-message')).toBe(true);
      // leaving live mode: the loaded sample is back
      await rec.page.uncheck('#live-toggle');
      expect((await rec.page.evaluate(() => window.__tdcn.source()))?.fileName).toBe('cmu_01_01_jumps.bvh');
      expect(rec.errors).toEqual([]);
    } finally {
      await wsServer?.close();
    }
  }, 300_000);
});
