/**
 * Vite config of the demo page (web/). `npm start` runs the dev server, `npm run build:web` writes a
 * static site to dist-web/ that works from any folder of any static server (base './').
 *
 * onnxruntime-web's .wasm/.mjs runtime files are served by the site itself under `ort/` (the page sets
 * `wasmPaths` to `<page>/ort/`): in dev and preview from node_modules, and copied into the build (only the
 * variants the bundled code names). COOP/COEP headers make the page cross-origin isolated in dev and
 * preview, so multi-threaded WASM can run there; without them (a plain static server) it runs one thread.
 */
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { defineConfig } from 'vite';
import { isolation, onnxRuntimeFiles } from './vite-plugin-ort.js';

const root = path.dirname(fileURLToPath(import.meta.url));

export default defineConfig({
  root: path.join(root, 'web'),
  publicDir: path.join(root, 'public'),
  base: './',
  // Missing files are 404s (a missing model says so), not the index page.
  appType: 'mpa',
  plugins: [onnxRuntimeFiles()],
  server: {
    headers: isolation,
    fs: { allow: [root] },
    // TDCN_NO_WATCH=1 (the e2e tests): no file watching or reloads while others edit the tree.
    ...(process.env.TDCN_NO_WATCH ? { watch: null, hmr: false } : {}),
  },
  preview: { headers: isolation },
  worker: { format: 'es' },
  optimizeDeps: { exclude: ['onnxruntime-web'] },
  build: {
    outDir: path.join(root, 'dist-web'),
    emptyOutDir: true,
    target: 'es2022',
    chunkSizeWarningLimit: 2500,
  },
});
