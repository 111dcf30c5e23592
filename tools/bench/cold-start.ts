/**
 * Cold start of the built page: `npx tsx tools/bench/cold-start.ts [--runs 3] [--site DIR]... [--label NAME]... [--verbose] [--webgpu]`
 *
 * Builds the page of this tree (`vite build` to a temp dir) unless `--site` names built sites (e.g. a build of
 * the page before a change, for the baseline; several `--site` are measured in turn, run by run, so drift hits
 * them alike). Each site is served by a bare static server (no compression, `Cache-Control: no-store`, no
 * COOP/COEP: single-threaded WASM, as on a plain host) and opened in a fresh Chromium (new profile, cold cache,
 * no WebGPU flag, so the WASM backend) with `?` and nothing else. It prints, per run and as medians:
 *
 * - `motion`: ms from the navigation to the first retargeted frame on screen (the copy, shown while the network
 *   loads: `body[data-shown]` first set; a page without it: `data-state=ready`, the network's result);
 * - `network`: ms to the network's result on screen (`data-shown=tdcn`, or `data-state=ready` without it);
 * - bytes the server sent, by type: wasm, model (`models/`), js (`.js`/`.mjs`), samples, other (html, css...).
 *
 * `--webgpu` launches Chromium with the tests' SwiftShader WebGPU flags instead (the JSEP runtime's path; SwiftShader
 * times say nothing about a real GPU). `--verbose` prints the status line's texts; `COLD_LOG=1` the page's console.
 *
 * `measureColdStart` is also used by tests/e2e/cold-start.test.ts (which asserts the order of things, never times).
 */
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync, statSync } from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import { chromium } from 'playwright-core';
import { BASE_FLAGS, CHROMIUM, ROOT, WEBGPU_FLAGS, freePort } from '../../tests/e2e/harness.js';

export type ByteKind = 'wasm' | 'model' | 'js' | 'samples' | 'other';
export interface Served { path: string; bytes: number; kind: ByteKind; at: number }
export interface ColdStart {
  /** ms from navigation start to the first retargeted frame (copy or network). */
  motionMs: number;
  /** ms from navigation start to the network's result on screen. */
  networkMs: number;
  /** What was shown first (`copy`, `tdcn`), from `body[data-shown]`; `tdcn` for a page without it. */
  firstShown: string;
  bytes: Record<ByteKind, number>;
  files: Served[];
  /** The status line's texts, in order, while it loaded. */
  statusTexts: string[];
  backend: string;
  errors: string[];
}

const TYPES: Record<string, string> = {
  '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.css': 'text/css',
  '.wasm': 'application/wasm', '.json': 'application/json', '.bvh': 'text/plain', '.onnx': 'application/octet-stream',
};

function kindOf(p: string): ByteKind {
  if (p.endsWith('.wasm')) return 'wasm';
  if (p.includes('/models/')) return 'model';
  if (/\.m?js$/.test(p)) return 'js';
  if (p.includes('/samples/')) return 'samples';
  return 'other';
}

/** A bare static server over `dir` that records every file it sends (no caching allowed). */
export async function countingServer(dir: string): Promise<{ origin: string; served: Served[]; stop(): Promise<void> }> {
  const served: Served[] = [];
  const server = http.createServer((req, res) => {
    const rel = decodeURIComponent(new URL(req.url ?? '/', 'http://x').pathname);
    let file = path.join(dir, rel);
    if (!file.startsWith(dir)) { res.writeHead(403).end(); return; }
    if (existsSync(file) && statSync(file).isDirectory()) file = path.join(file, 'index.html');
    if (!existsSync(file)) { res.writeHead(404).end('not found'); return; }
    const body = readFileSync(file);
    res.writeHead(200, { 'Content-Type': TYPES[path.extname(file)] ?? 'application/octet-stream', 'Content-Length': body.length, 'Cache-Control': 'no-store' });
    res.end(body);
    served.push({ path: rel, bytes: body.length, kind: kindOf(rel), at: Date.now() });
    if (process.env.COLD_LOG) console.log('served', rel, Date.now());
  });
  const port = await freePort();
  await new Promise<void>((r) => server.listen(port, '127.0.0.1', () => r()));
  return { origin: `http://127.0.0.1:${port}`, served, stop: () => new Promise<void>((r) => server.close(() => r())) };
}

/** `vite build` of this tree into a fresh temp dir; returns the site's folder. */
export function buildSite(): string {
  const dir = mkdtempSync(path.join(os.tmpdir(), 'tdcn-cold-'));
  execFileSync(process.execPath, [path.join(ROOT, 'node_modules/vite/bin/vite.js'), 'build', '--outDir', dir, '--emptyOutDir', '--logLevel', 'warn'], {
    cwd: ROOT, stdio: 'pipe',
  });
  return dir;
}

/**
 * In the page before its scripts: the times `data-shown` / `data-state` change, and the status line's texts.
 * A string, not a function: tsx's transform would put helpers into a function's text that the page lacks.
 */
export const WATCH_PAGE = `(() => {
  const w = window.__cold = { shown: {}, ready: 0, status: [] };
  const look = () => {
    const b = document.body;
    if (!b) return;
    const s = b.dataset.shown;
    if (s && !(s in w.shown)) w.shown[s] = performance.now();
    if (b.dataset.state === 'ready' && !w.ready) w.ready = performance.now();
    const t = document.getElementById('infer-time')?.textContent ?? '';
    if (t && w.status[w.status.length - 1] !== t) w.status.push(t);
  };
  new MutationObserver(look).observe(document, { subtree: true, attributes: true, childList: true, characterData: true });
})();`;

/** One cold start of the site served at `url` in a fresh browser (cold cache; WASM unless `webgpu`: SwiftShader WebGPU). */
export async function measureColdStart(url: string, served: Served[], timeoutMs = 120_000, webgpu = false): Promise<ColdStart> {
  served.length = 0;
  const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: [...BASE_FLAGS, ...(webgpu ? WEBGPU_FLAGS : [])] });
  try {
    const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
    const page = await context.newPage();
    const errors: string[] = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); if (process.env.COLD_LOG) console.log(m.text()); });
    page.on('pageerror', (e) => errors.push(e.message));
    await page.addInitScript({ content: WATCH_PAGE });
    if (process.env.COLD_LOG) console.log('goto', Date.now());
    await page.goto(url);
    await page.waitForFunction(() => {
      const b = document.body;
      return b.dataset.state === 'error' || b.dataset.shown === 'tdcn' || (b.dataset.state === 'ready' && !b.dataset.shown);
    }, null, { timeout: timeoutMs, polling: 50 });
    const w = await page.evaluate(() => {
      const c = (window as unknown as { __cold: { shown: Record<string, number>; ready: number; status: string[] } }).__cold;
      return { ...c, state: document.body.dataset.state, backend: document.body.dataset.backend ?? '' };
    });
    if (w.state === 'error') errors.push(`page state error: ${await page.evaluate(() => document.querySelector('#error-banner')?.textContent ?? '')}`);
    const order = Object.entries(w.shown).sort((a, b) => a[1] - b[1]);
    const networkMs = w.shown.tdcn ?? w.ready;
    const bytes: Record<ByteKind, number> = { wasm: 0, model: 0, js: 0, samples: 0, other: 0 };
    for (const f of served) bytes[f.kind] += f.bytes;
    return {
      motionMs: order.length ? order[0][1] : w.ready, networkMs, firstShown: order.length ? order[0][0] : 'tdcn',
      bytes, files: served.slice(), statusTexts: w.status, backend: w.backend, errors,
    };
  } finally {
    await browser.close();
  }
}

const median = (xs: number[]): number => {
  const s = xs.slice().sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
};
const mb = (n: number): string => `${(n / 1e6).toFixed(2)} MB`;

export function formatBytes(b: Record<ByteKind, number>): string {
  const total = Object.values(b).reduce((a, x) => a + x, 0);
  return `wasm ${mb(b.wasm)} · model ${mb(b.model)} · js ${mb(b.js)} · samples ${mb(b.samples)} · other ${mb(b.other)} · total ${mb(total)}`;
}

async function main(): Promise<void> {
  const { values } = parseArgs({
    options: { runs: { type: 'string', default: '3' }, verbose: { type: 'boolean', default: false }, webgpu: { type: 'boolean', default: false }, site: { type: 'string', multiple: true }, label: { type: 'string', multiple: true } },
  });
  const runs = Number(values.runs);
  const built = values.site?.length ? null : buildSite();
  const sites = values.site?.map((s) => path.resolve(s)) ?? [built!];
  const labels = sites.map((s, i) => values.label?.[i] ?? (built ? 'this tree' : s));
  const servers = await Promise.all(sites.map((s) => countingServer(s)));
  const results: ColdStart[][] = sites.map(() => []);
  try {
    for (let r = 0; r < runs; r++) {
      // Alternate the order run by run.
      const order = sites.map((_, i) => i);
      if (r % 2) order.reverse();
      for (const i of order) {
        const c = await measureColdStart(`${servers[i].origin}/`, servers[i].served, 300_000, values.webgpu);
        results[i].push(c);
        console.log(`${labels[i]} run ${r + 1}: first motion ${c.motionMs.toFixed(0)} ms (${c.firstShown}) · network result ${c.networkMs.toFixed(0)} ms · ` +
          `${c.backend} · ${formatBytes(c.bytes)}${c.errors.length ? ` · errors: ${c.errors.join(' | ')}` : ''}`);
        const t0 = c.files[0]?.at ?? 0;
        console.log(`  sent (ms after the page's request, file, size): ${c.files.filter((f) => f.bytes > 100_000).map((f) => `${f.at - t0} ${f.path} ${mb(f.bytes)}`).join(', ')}`);
        if (values.verbose) console.log(`  status line: ${c.statusTexts.join(' → ')}`);
      }
    }
    console.log(`\nmedians of ${runs} cold starts (${values.webgpu ? 'WebGPU flags (SwiftShader)' : 'WASM'}, no cache, plain static server, headless Chromium):`);
    for (let i = 0; i < sites.length; i++) {
      const rs = results[i];
      console.log(`${labels[i]}: first motion ${median(rs.map((c) => c.motionMs)).toFixed(0)} ms · network result ${median(rs.map((c) => c.networkMs)).toFixed(0)} ms · ` +
        `${formatBytes(rs[rs.length - 1].bytes)}`);
    }
  } finally {
    await Promise.all(servers.map((s) => s.stop()));
    if (built) rmSync(built, { recursive: true, force: true });
  }
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  main().catch((e: unknown) => { console.error(e); process.exit(1); });
}
