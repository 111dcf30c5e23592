/**
 * The built page's cold start (a fresh Chromium, cold cache, plain static server, WASM): the copy plays
 * first, then the network's result replaces it, the status line saying so in between; only the plain WASM
 * runtime is fetched (not the 29.5 MB JSEP/WebGPU one); a user who picks Copy keeps the copy when the
 * network arrives. Times are printed, never asserted (tools/bench/cold-start.ts measures them properly).
 */
import { cpSync, existsSync, readdirSync, rmSync } from 'node:fs';
import path from 'node:path';
import { chromium, type Browser } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { WATCH_PAGE, buildSite, countingServer, formatBytes, measureColdStart } from '../../tools/bench/cold-start.js';
import { BASE_FLAGS, CHROMIUM, ROOT, chromiumMissing } from './harness.js';

const TRAINED = existsSync(path.join(ROOT, 'public/models/default/model.json'));
const FIXTURE = path.join(ROOT, 'tests/fixtures/tiny-model');

describe.skipIf(chromiumMissing)('cold start of the built page', () => {
  let site: string;
  let server: Awaited<ReturnType<typeof countingServer>>;

  beforeAll(async () => {
    site = buildSite();
    if (!TRAINED) cpSync(FIXTURE, path.join(site, 'models/default'), { recursive: true });
    server = await countingServer(site);
  }, 180_000);
  afterAll(async () => {
    await server?.stop();
    if (site) rmSync(site, { recursive: true, force: true });
  });

  it('ships both runtimes, the plain one for WASM and the JSEP one for WebGPU', () => {
    const ort = readdirSync(path.join(site, 'ort'));
    expect(ort).toContain('ort-wasm-simd-threaded.wasm');
    expect(ort).toContain('ort-wasm-simd-threaded.jsep.wasm');
  });

  it('plays the copy first, then the network result, fetching only the plain WASM runtime', async () => {
    const c = await measureColdStart(`${server.origin}/`, server.served);
    console.log(`cold start: first motion ${c.motionMs.toFixed(0)} ms (${c.firstShown}), network result ${c.networkMs.toFixed(0)} ms; ${formatBytes(c.bytes)}`);
    expect(c.errors).toEqual([]);
    expect(c.backend).toBe('wasm');
    expect(c.firstShown).toBe('copy');
    expect(c.networkMs).toBeGreaterThan(c.motionMs);
    expect(c.statusTexts.some((t) => t.startsWith('Showing the copy while the network'))).toBe(true);
    expect(c.statusTexts[c.statusTexts.length - 1]).toMatch(/ms · \d+ frames$/);
    const fetched = c.files.map((f) => f.path);
    expect(fetched).toContain('/ort/ort-wasm-simd-threaded.wasm');
    expect(fetched.filter((p) => p.includes('jsep'))).toEqual([]);
  }, 180_000);

  it('keeps the copy when the user picked it before the network arrived', async () => {
    let browser: Browser | undefined;
    try {
      browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: BASE_FLAGS });
      const page = await (await browser.newContext()).newPage();
      await page.addInitScript({ content: WATCH_PAGE });
      // The user picks Copy the moment the copy shows (in the page: a test's round trip may come after the network).
      await page.addInitScript({ content: `new MutationObserver((_, obs) => {
        if (document.body?.dataset.shown !== 'copy') return;
        obs.disconnect();
        document.getElementById('method-copy').click();
        window.__pickedCopy = performance.now();
      }).observe(document, { subtree: true, attributes: true, attributeFilter: ['data-shown'] });` });
      await page.goto(`${server.origin}/`);
      // The network's result arrives (the status line says the copy needs no inference), and nothing changes.
      await page.waitForFunction(() => document.querySelector('#infer-time')?.textContent === 'copy (no inference)', null, { timeout: 120_000, polling: 50 });
      const after = await page.evaluate(() => ({
        shown: document.body.dataset.shown, state: document.body.dataset.state, method: window.__tdcn.lastResult()?.method,
        everTdcn: 'tdcn' in (window as unknown as { __cold: { shown: Record<string, number> } }).__cold.shown,
        picked: typeof (window as unknown as { __pickedCopy?: number }).__pickedCopy === 'number',
      }));
      expect(after).toEqual({ shown: 'copy', state: 'ready', method: 'copy', everTdcn: false, picked: true });
    } finally {
      await browser?.close();
    }
  }, 180_000);
});
