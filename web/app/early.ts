/**
 * What starts before the page's code (main.ts, 1.2 MB with three.js) has loaded: the inference worker with
 * its first model (web/boot.ts imports this, then main.ts). The query parameters the worker needs are read
 * here, and main.ts reads them from here too.
 *
 * ```ts
 * import { first, onFirstLoading } from './app/early.js';
 * onFirstLoading((loaded, total) => status.loadProgress(loaded, total));
 * await first.ready;
 * ```
 */
import type { Backend } from './protocol.js';
import { RetargetClient, type InitOptions } from './retarget-client.js';

declare global { interface Window { __tdcnWebGpu?: boolean } }

export const params = new URLSearchParams(location.search);
export const MODEL_URL = new URL(params.get('model') ?? 'models/default/', document.baseURI).href;
export const THREADS = params.has('threads') ? Number(params.get('threads')) : undefined;
export const PROVIDERS: Backend[] = params.get('backend') === 'wasm' ? ['wasm']
  : params.get('backend') === 'webgpu' ? ['webgpu'] : ['webgpu', 'wasm'];

/** The model's load in the worker; with whether index.html's early question found a WebGPU adapter, when answered. */
export function initOptions(url: string): InitOptions {
  return {
    modelUrl: url, wasmPaths: new URL('ort/', document.baseURI).href, executionProviders: PROVIDERS, numThreads: THREADS,
    webGpuAdapter: window.__tdcnWebGpu,
  };
}

let told: [number, number] | null = null;
let listener: ((loaded: number, total: number) => void) | null = null;

/** The worker, loading the first model (`MODEL_URL`) from the moment it starts. */
export const first = RetargetClient.create(initOptions(MODEL_URL), (loaded, total) => {
  told = [loaded, total];
  listener?.(loaded, total);
});

/** Hear the first model's download progress (told at once how far it got before). */
export function onFirstLoading(fn: (loaded: number, total: number) => void): void {
  listener = fn;
  if (told) fn(...told);
}
