/**
 * The live page's per-frame time in Chromium: `npx tsx tools/bench/live-page.ts [--frames 600] [--rounds 1]`
 *
 * Starts the dev server (`scripts/start.mjs`, as `npm start`), opens the page in Debian's Chromium with no WebGPU
 * flag (`?backend=wasm`: the stream runs on WASM in any case; dev server pages are cross-origin isolated, so
 * onnxruntime may use threads), and turns the live mode on with the sample clip (cmu_01_01_jumps, resampled to
 * 30 fps) onto the child preset, for each case in turn: the default model at lookahead 40, at lookahead 0, and the
 * copy. For each it waits for `--frames` pushes and prints the page's own figures (window.__tdcn.live()): the
 * push's time in the worker (features, the step graph, decoding), median and p99 over the last frames, and the
 * round trip from the page's thread (send to answer), median, and the page's own frame interval
 * (requestAnimationFrame, 3 s; also with live off), which bounds that round trip. Rounds run the cases side by side. `--threads N`:
 * the page's `threads` parameter (onnxruntime's WASM threads; default the library's, min(4, cores) when isolated).
 */
import { parseArgs } from 'node:util';
import { bannerText, launch, openPage, settledState, startDevServer } from '../../tests/e2e/harness.js';

const { values } = parseArgs({ options: { frames: { type: 'string', default: '600' }, rounds: { type: 'string', default: '1' }, verbose: { type: 'boolean' }, threads: { type: 'string' } } });
const FRAMES = Number(values.frames), ROUNDS = Number(values.rounds);

type Live = ReturnType<Window['__tdcn']['live']>;
const cases = [
  { name: 'default, lookahead 40', method: 'tdcn', lookahead: 40 },
  { name: 'default, lookahead 0', method: 'tdcn', lookahead: 0 },
  { name: 'copy', method: 'copy', lookahead: 0 },
] as const;

/** The page's own frame interval (requestAnimationFrame to the next) over 3 s: median and p99, ms. */
async function rafIntervals(page: import('playwright-core').Page): Promise<{ median: number; p99: number }> {
  // a string, not a function: tsx would add its __name helper to a function's text, which the page lacks
  return page.evaluate(`new Promise((resolve) => {
    const d = [];
    let last = performance.now();
    const t0 = last;
    const step = (t) => {
      d.push(t - last);
      last = t;
      if (t - t0 < 3000) { requestAnimationFrame(step); return; }
      d.sort((a, b) => a - b);
      resolve({ median: d[Math.floor(d.length / 2)], p99: d[Math.min(d.length - 1, Math.ceil(d.length * 0.99) - 1)] });
    };
    requestAnimationFrame(step);
  })`);
}

const server = await startDevServer();
const browser = await launch(false);
try {
  const rec = await openPage(browser, server.origin);
  if (values.verbose) rec.page.on('console', (m) => console.log(`[page] ${m.text()}`));
  await rec.page.goto(`${server.origin}/?backend=wasm${values.threads ? `&threads=${values.threads}` : ''}`);
  const st = await settledState(rec.page, 240_000);
  if (st !== 'ready') throw new Error(`the page is ${st}: ${await bannerText(rec.page)}`);
  const idle = await rafIntervals(rec.page);
  console.log(`live off (the sample playing): page frames ${idle.median.toFixed(0)} ms median, ${idle.p99.toFixed(0)} ms p99`);
  const rows: Record<string, Live[]> = {};
  for (let round = 0; round < ROUNDS; round++) {
    for (const c of cases) {
      await rec.page.click(`label:has(#method-${c.method})`);
      if (c.method === 'tdcn') await rec.page.locator('#live-lookahead').fill(String(c.lookahead));
      await rec.page.check('#live-toggle');
      const t0 = Date.now();
      let l: Live;
      for (;;) {
        l = await rec.page.evaluate(() => window.__tdcn.live());
        if (l.samples >= FRAMES) break;
        if (Date.now() - t0 > 120_000) throw new Error(`${c.name}: ${l.samples} frames after 120 s: ${JSON.stringify({ ...l, retargeted: undefined })}`);
        await rec.page.waitForTimeout(500);
      }
      const raf = await rafIntervals(rec.page);
      await rec.page.uncheck('#live-toggle');
      (rows[c.name] ??= []).push(l);
      console.log(`round ${round + 1} ${c.name}: latency ${l.latencyFrames} frames (${l.latencyMs!.toFixed(0)} ms), engine ${l.engine}; ` +
        `per frame ${l.medianMs!.toFixed(3)} ms median, ${l.p99Ms!.toFixed(3)} ms p99; round trip ${l.roundTripMedianMs!.toFixed(3)} ms median (${l.samples} frames); ` +
        `page frames (requestAnimationFrame) ${raf.median.toFixed(0)} ms median, ${raf.p99.toFixed(0)} ms p99`);
    }
  }
  if (ROUNDS > 1) {
    const med = (a: number[]) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];
    for (const [name, ls] of Object.entries(rows)) {
      console.log(`median of rounds, ${name}: per frame ${med(ls.map((l) => l.medianMs!)).toFixed(3)} ms median, ${med(ls.map((l) => l.p99Ms!)).toFixed(3)} ms p99, round trip ${med(ls.map((l) => l.roundTripMedianMs!)).toFixed(3)} ms`);
    }
  }
  if (rec.errors.length) console.log(`page errors: ${rec.errors.join('; ')}`);
} finally {
  await browser.close();
  await server.stop();
}
