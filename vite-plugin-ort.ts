/**
 * The Vite plugin of the demo page for onnxruntime-web's runtime files (`ort-wasm-simd-threaded*.wasm` /
 * `.mjs`), which the page must serve from its own origin (never a CDN): served from node_modules in dev,
 * copied into the build (only the variants the bundled code names). Used by vite.config.ts; also runnable on
 * its own to copy them into any folder:
 *
 *   npx tsx vite-plugin-ort.ts [outDir] [variant...]     # default: public/ort, every variant
 *   npx tsx vite-plugin-ort.ts dist-web/ort jsep         # only ort-wasm-simd-threaded.jsep.{wasm,mjs}
 *
 * Variants: '' (plain WASM), 'jsep' (WebGPU + WASM: the default `onnxruntime-web` entry), 'asyncify'
 * (`onnxruntime-web/webgpu`), 'jspi'.
 */
import { copyFileSync, mkdirSync, readFileSync, readdirSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import type { Connect, Plugin } from 'vite';

/** COOP/COEP: the page is cross-origin isolated, so multi-threaded WASM can run. */
export const isolation = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
};

const here = path.dirname(fileURLToPath(import.meta.url));
/** node_modules/onnxruntime-web/dist. */
export const ORT_DIST = path.resolve(here, 'node_modules/onnxruntime-web/dist');
/** File names of the runtime files: `ort-wasm-simd-threaded[.variant].{wasm,mjs}`. */
export const ORT_FILE = /^ort-wasm-simd-threaded(?:\.([a-z]+))?\.(?:wasm|mjs)$/;

/** The runtime files in ORT_DIST, optionally only those of the given variants ('' = plain WASM). */
export function ortFiles(variants?: string[]): string[] {
  return readdirSync(ORT_DIST).filter((f) => {
    const m = ORT_FILE.exec(f);
    return m && (!variants || variants.includes(m[1] ?? ''));
  }).sort();
}

/** Copy runtime files into `outDir` (created if needed). Returns the names copied. */
export function copyOrt(outDir: string, files: string[] = ortFiles()): string[] {
  mkdirSync(outDir, { recursive: true });
  for (const f of files) copyFileSync(path.join(ORT_DIST, f), path.join(outDir, f));
  return files;
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const [outDir = path.resolve(here, 'public/ort'), ...variants] = process.argv.slice(2);
  const names = copyOrt(outDir, ortFiles(variants.length ? variants.map((v) => (v === 'plain' ? '' : v)) : undefined));
  console.log(`copied ${names.length} onnxruntime-web files to ${outDir}: ${names.join(', ')}`);
}

/** Serve `…/ort/<runtime file>` from node_modules (dev) and emit the referenced ones into the build. */
export function onnxRuntimeFiles(): Plugin {
  const middleware: Connect.NextHandleFunction = (req, res, next) => {
    const pathname = (req.url ?? '').split('?')[0];
    const m = /\/ort\/([^/]+)$/.exec(pathname);
    if (!m || !ORT_FILE.test(m[1])) return next();
    const file = path.join(ORT_DIST, m[1]);
    res.setHeader('Content-Type', m[1].endsWith('.wasm') ? 'application/wasm' : 'text/javascript');
    res.setHeader('Cross-Origin-Resource-Policy', 'same-origin');
    // The threaded runtime starts workers from the .mjs: under COEP a worker script needs the headers too.
    for (const [k, v] of Object.entries(isolation)) res.setHeader(k, v);
    res.end(readFileSync(file));
  };
  return {
    name: 'tdcn-onnxruntime-files',
    configureServer(server) { server.middlewares.use(middleware); },
    generateBundle(_options, bundle) {
      // The runtime variants the bundled onnxruntime-web code loads (by file name).
      const wanted = new Set<string>();
      for (const out of Object.values(bundle)) {
        // Worker bundles arrive here as assets holding their code.
        const code = out.type === 'chunk' ? out.code : typeof out.source === 'string' ? out.source : '';
        for (const m of code.matchAll(/ort-wasm-simd-threaded(?:\.[a-z]+)?\.(?:wasm|mjs)/g)) wanted.add(m[0]);
      }
      // Vite may also have emitted hashed copies of the .wasm it saw referenced via import.meta.url;
      // the page loads them from ort/ (wasmPaths), so drop the duplicates.
      for (const [name, asset] of Object.entries(bundle)) {
        if (asset.type === 'asset' && /ort-wasm-simd-threaded.*\.wasm$/.test(name)) delete bundle[name];
      }
      const files = ortFiles().filter((f) => wanted.has(f));
      for (const f of files.length ? files : ortFiles(['jsep'])) {
        this.emitFile({ type: 'asset', fileName: `ort/${f}`, source: readFileSync(path.join(ORT_DIST, f)) });
      }
    },
  };
}
