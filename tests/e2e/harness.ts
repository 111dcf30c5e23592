/**
 * Browser end-to-end harness: a dev server (`node scripts/start.mjs --port N`, as `npm start` runs it) or a
 * plain static server over a built site, Debian's /usr/bin/chromium through playwright-core, and a page
 * whose every request is checked to stay on the page's own origin.
 */
import { spawn, type ChildProcess } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, statSync } from 'node:fs';
import http from 'node:http';
import net from 'node:net';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type Browser, type BrowserContext, type JSHandle, type Page } from 'playwright-core';

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const RESULTS = path.join(ROOT, 'test-results');
export const CHROMIUM = process.env.CHROMIUM_PATH ?? '/usr/bin/chromium';
/**
 * The browser suites run unless explicitly turned off with TDCN_SKIP_BROWSER=1; a missing chromium is a
 * failure with a clear message (see `launch`), never a silent skip.
 */
export const chromiumMissing = process.env.TDCN_SKIP_BROWSER === '1';

/** Flags every launch gets (docs/ARCHITECTURE.md, "Browsers the page is tested in"). */
export const BASE_FLAGS = [
  '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--disable-quic',
];
/** WebGPU on SwiftShader: the full set needed for a WebGPU canvas to render. */
export const WEBGPU_FLAGS = ['--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader', '--use-angle=swiftshader'];

export interface Server { origin: string; stop(): Promise<void> }

export async function freePort(): Promise<number> {
  return new Promise((resolve, reject) => {
    const srv = net.createServer();
    srv.unref();
    srv.on('error', reject);
    srv.listen(0, '127.0.0.1', () => {
      const { port } = srv.address() as net.AddressInfo;
      srv.close(() => resolve(port));
    });
  });
}

async function waitForHttp(url: string, child: ChildProcess | null, timeoutMs: number, log: () => string): Promise<void> {
  const t0 = Date.now();
  for (;;) {
    if (child && child.exitCode !== null) throw new Error(`the server exited with code ${child.exitCode}:\n${log()}`);
    try {
      const res = await fetch(url);
      if (res.ok) return;
    } catch { /* not up yet */ }
    if (Date.now() - t0 > timeoutMs) throw new Error(`no answer from ${url} after ${timeoutMs} ms:\n${log()}`);
    await new Promise((r) => setTimeout(r, 250));
  }
}

/** `node scripts/start.mjs --port N` with file watching off (others edit the tree while tests run). */
export async function startDevServer(): Promise<Server> {
  const port = await freePort();
  let out = '';
  const child = spawn(process.execPath, [path.join(ROOT, 'scripts/start.mjs'), '--port', String(port)], {
    cwd: ROOT, env: { ...process.env, TDCN_NO_WATCH: '1', FORCE_COLOR: '0' }, stdio: ['ignore', 'pipe', 'pipe'],
  });
  child.stdout!.on('data', (d) => { out += d; });
  child.stderr!.on('data', (d) => { out += d; });
  const origin = `http://127.0.0.1:${port}`;
  await waitForHttp(`${origin}/`, child, 60_000, () => out);
  return {
    origin,
    stop: () => new Promise<void>((resolve) => {
      if (child.exitCode !== null) return resolve();
      child.once('exit', () => resolve());
      child.kill('SIGTERM');
    }),
  };
}

const TYPES: Record<string, string> = {
  '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.css': 'text/css',
  '.wasm': 'application/wasm', '.json': 'application/json', '.bvh': 'text/plain', '.onnx': 'application/octet-stream',
  '.md': 'text/markdown', '.png': 'image/png', '.svg': 'image/svg+xml',
};

/** A bare static file server over `dir` (no COOP/COEP, no SPA fallback), like any static host. */
export async function startStaticServer(dir: string): Promise<Server> {
  const server = http.createServer((req, res) => {
    const rel = decodeURIComponent(new URL(req.url ?? '/', 'http://x').pathname);
    let file = path.join(dir, rel);
    if (!file.startsWith(dir)) { res.writeHead(403).end(); return; }
    if (existsSync(file) && statSync(file).isDirectory()) file = path.join(file, 'index.html');
    if (!existsSync(file)) { res.writeHead(404).end('not found'); return; }
    res.writeHead(200, { 'Content-Type': TYPES[path.extname(file)] ?? 'application/octet-stream' });
    res.end(readFileSync(file));
  });
  const port = await freePort();
  await new Promise<void>((r) => server.listen(port, '127.0.0.1', () => r()));
  return { origin: `http://127.0.0.1:${port}`, stop: () => new Promise<void>((r) => server.close(() => r())) };
}

export async function launch(webgpu: boolean): Promise<Browser> {
  if (!existsSync(CHROMIUM)) {
    throw new Error(`no chromium at ${CHROMIUM}: apt-get install -y chromium (or set CHROMIUM_PATH; TDCN_SKIP_BROWSER=1 skips these tests)`);
  }
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: [...BASE_FLAGS, ...(webgpu ? WEBGPU_FLAGS : [])],
  });
}

export interface PageRecord {
  page: Page;
  context: BrowserContext;
  /** Console errors and uncaught page errors. */
  errors: string[];
  /** Requests that tried to leave the page's origin (all aborted). */
  foreign: string[];
}

/**
 * A page in a fresh context. Every request is routed: other origins are aborted and recorded;
 * `serve` maps URL path prefixes on the page's origin to local folders (e.g. a test model).
 */
export async function openPage(browser: Browser, origin: string, serve: Record<string, string> = {}): Promise<PageRecord> {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  const errors: string[] = [];
  const foreign: string[] = [];
  await context.route('**/*', async (route) => {
    const url = new URL(route.request().url());
    if (url.origin !== origin) { foreign.push(url.href); return route.abort('blockedbyclient'); }
    for (const [prefix, dir] of Object.entries(serve)) {
      if (url.pathname.startsWith(prefix)) {
        const file = path.join(dir, url.pathname.slice(prefix.length));
        if (!existsSync(file)) return route.fulfill({ status: 404, body: 'not found' });
        return route.fulfill({
          status: 200, body: readFileSync(file),
          headers: { 'Content-Type': TYPES[path.extname(file)] ?? 'application/octet-stream', 'Cross-Origin-Resource-Policy': 'same-origin' },
        });
      }
    }
    return route.continue();
  });
  const page = await context.newPage();
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  return { page, context, errors, foreign };
}

/** Drop files (name, bytes) on the element `selector` matches, as a user's drag and drop does. */
export async function dropFiles(page: Page, selector: string, files: { name: string; bytes: Uint8Array }[]): Promise<void> {
  await page.evaluate(({ selector, files }) => {
    const dt = new DataTransfer();
    for (const f of files) {
      const bin = atob(f.b64);
      const u = new Uint8Array(bin.length);
      for (let i = 0; i < bin.length; i++) u[i] = bin.charCodeAt(i);
      dt.items.add(new File([u], f.name));
    }
    const target = document.querySelector(selector)!;
    for (const type of ['dragenter', 'dragover', 'drop']) {
      target.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, { selector, files: files.map((f) => ({ name: f.name, b64: Buffer.from(f.bytes).toString('base64') })) });
}

/** Wait until `body[data-state]` leaves `loading` and return it. */
export async function settledState(page: Page, timeoutMs: number): Promise<string> {
  await page.waitForFunction(() => document.body.dataset.state !== 'loading', null, { timeout: timeoutMs, polling: 100 });
  return page.evaluate(() => document.body.dataset.state ?? '');
}

/** The error banner's text, or '' when hidden. */
export async function bannerText(page: Page): Promise<string> {
  return page.evaluate(() => {
    const b = document.querySelector<HTMLElement>('#error-banner');
    return b && !b.hidden ? (b.textContent ?? '') : '';
  });
}

/**
 * A PNG (a screenshot) decoded in the page, where Image and canvas are: a handle to its pixels, for a
 * `page.evaluate` that counts them there (`page.evaluate((d) => ..., handle)` receives the ImageData).
 */
export async function decodePng(page: Page, png: Buffer): Promise<JSHandle<ImageData>> {
  return page.evaluateHandle(async (b64) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width; c.height = img.height;
    const g = c.getContext('2d')!;
    g.drawImage(img, 0, 0);
    return g.getImageData(0, 0, c.width, c.height);
  }, png.toString('base64'));
}

export interface HalfCounts { leftSource: number; rightSource: number; leftRetargeted: number; rightRetargeted: number }

/**
 * Count source-blue and retargeted-orange pixels in the left and right halves of the 3D view, with the
 * HTML overlays hidden. Also saves the view as `test-results/<name>.png`.
 */
export async function characterPixels(page: Page, name: string): Promise<HalfCounts> {
  mkdirSync(RESULTS, { recursive: true });
  const style = await page.addStyleTag({ content: '.legend, .topview, .view-tools { visibility: hidden !important; }' });
  await page.waitForTimeout(300);
  const png = await page.locator('#view').screenshot({ path: path.join(RESULTS, `${name}.png`) });
  await style.evaluate((el) => (el as HTMLElement).remove());
  const image = await decodePng(page, png);
  const counts = await page.evaluate(({ data: d, width, height }) => {
    const counts = { leftSource: 0, rightSource: 0, leftRetargeted: 0, rightRetargeted: 0 };
    for (let y = 0; y < height; y++) {
      for (let x = 0; x < width; x++) {
        const i = (y * width + x) * 4, r = d[i], gg = d[i + 1], b = d[i + 2];
        const left = x < width / 2;
        if (b > 110 && b > r + 50 && b > gg + 10) { if (left) counts.leftSource++; else counts.rightSource++; }
        if (r > 130 && r > b + 60 && gg > 40 && r > gg + 20) { if (left) counts.leftRetargeted++; else counts.rightRetargeted++; }
      }
    }
    return counts;
  }, image);
  await image.dispose();
  return counts;
}
