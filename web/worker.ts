/**
 * The inference worker: onnxruntime-web runs here, never on the page's thread.
 *
 * Protocol (web/app/protocol.ts): `init` loads the model bundle and creates the retargeter (WebGPU when
 * the worker has a WebGPU adapter, else WASM), answering `loading` messages while the runtime downloads;
 * `retarget` runs one request and answers `progress` messages, then `result` (typed arrays transferred) or
 * `error`. A new `retarget` aborts the older one (AbortController), and so does `cancel`. `stream-*` run the live
 * mode's stream retargeter (one at a time; see `streamStart`).
 *
 * Only the runtime the backend needs is fetched: with a WebGPU adapter (and 'webgpu' asked for), the default
 * `onnxruntime-web` entry and its JSEP runtime `ort-wasm-simd-threaded.jsep.wasm` (29.5 MB; it runs the WASM
 * provider too, for the library's WebGPU check and fallback); without one, `onnxruntime-web/wasm` and the
 * plain `ort-wasm-simd-threaded.wasm` (14.8 MB). The runtime, the onnxruntime code and the model bundle are
 * fetched at once, in parallel.
 */
import {
  createCopyStream, createRetargeter, createStreamRetargeter, loadBundle, useOrt, webGpuAvailability,
  type ModelBundle, type Retargeter, type StreamOutputFrame, type StreamRetargeter,
} from '../src/index.js';
import type { FromWorker, PackedStreamFrame, ToWorker } from './app/protocol.js';
import { packMotion, unpackMotion, unpackSkeleton } from './app/protocol.js';

const scope = self as unknown as DedicatedWorkerGlobalScope;
let retargeter: Promise<Retargeter> | null = null;
let current: { id: number; controller: AbortController } | null = null;
/** The model folder `init` loaded last, and its bundle with the step graph (fetched on the first live stream). */
let modelUrl = '';
let wasmPaths = '';
let streamBundle: { url: string; bundle: Promise<ModelBundle> } | null = null;
/** The live stream (one at a time). */
let live: {
  id: number; stream: Promise<StreamRetargeter>; chain: Promise<void>;
  /** Calls queued and not yet run, and the answers to pushes not yet posted. */
  queued: number; frames: (PackedStreamFrame | null)[]; ms: number[]; transfer: Transferable[];
} | null = null;

function post(msg: FromWorker, transfer: Transferable[] = []): void {
  scope.postMessage(msg, transfer);
}

/** The bytes at `url`, telling `onBytes` how many have arrived (of Content-Length, 0 when unknown). */
async function fetchBytes(url: string, onBytes: (loaded: number, total: number) => void): Promise<Uint8Array> {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`HTTP ${res.status} for ${url}`);
  // A compressed response's Content-Length is the compressed size: no total then.
  const total = res.headers.get('Content-Encoding') ? 0 : Number(res.headers.get('Content-Length')) || 0;
  if (!res.body) return new Uint8Array(await res.arrayBuffer());
  const chunks: Uint8Array[] = [];
  let loaded = 0, told = -1;
  const reader = res.body.getReader();
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    chunks.push(value);
    loaded += value.length;
    const pct = total ? Math.floor((100 * loaded) / total) : Math.floor(loaded / 1e6);
    if (pct !== told) { told = pct; onBytes(loaded, total); }
  }
  if (chunks.length === 1) return chunks[0];
  const out = new Uint8Array(loaded);
  let at = 0;
  for (const c of chunks) { out.set(c, at); at += c.length; }
  return out;
}

/**
 * Load the bundle and create the session. The library tries the providers in order (WebGPU only with an
 * adapter, checked against WASM on a probe window) and sets onnxruntime's wasm paths and threads.
 */
async function init(msg: Extract<ToWorker, { type: 'init' }>): Promise<Retargeter> {
  const bundle = loadBundle(msg.modelUrl);
  bundle.catch(() => undefined); // awaited below
  // Whether WebGPU will be tried: the page's answer when it has one (asking here too, while the page's 3D
  // view starts, can take a second), else this worker's.
  let providers = msg.executionProviders;
  const notUsed: string[] = [];
  if (providers.includes('webgpu')) {
    const probe = msg.webGpuAdapter === false ? { ok: false as const, reason: 'the page found no WebGPU adapter' } : await webGpuAvailability();
    if (!probe.ok) {
      // Not asked again by the library: the WASM runtime alone is loaded.
      providers = providers.filter((p) => p !== 'webgpu');
      notUsed.push(`webgpu: ${probe.reason}`);
    }
  }
  const webgpu = providers.includes('webgpu');
  const runtime = new URL(webgpu ? 'ort-wasm-simd-threaded.jsep.wasm' : 'ort-wasm-simd-threaded.wasm', msg.wasmPaths).href;
  const [ort, wasmBinary] = await Promise.all([
    webgpu ? import('onnxruntime-web') : import('onnxruntime-web/wasm'),
    fetchBytes(runtime, (loaded, total) => post({ type: 'loading', loaded, total })),
  ]);
  ort.env.wasm.wasmBinary = wasmBinary;
  useOrt(ort);
  const r = await createRetargeter(await bundle, {
    // Providers left: none when only WebGPU was asked for and there is none (the library says so).
    executionProviders: providers.length ? providers : msg.executionProviders,
    numThreads: msg.numThreads,
    wasmPaths: msg.wasmPaths,
  });
  post({
    type: 'ready', modelName: r.meta.name, fps: r.meta.fps, backend: r.backend,
    fallbacks: [...notUsed, ...r.fallbacks.map((f) => `${f.provider}: ${f.reason}`)],
    padRight: r.meta.padRight, causal: r.meta.causal ?? false,
  });
  return r;
}
async function run(msg: Extract<ToWorker, { type: 'retarget' }>): Promise<void> {
  current?.controller.abort();
  const controller = new AbortController();
  current = { id: msg.id, controller };
  try {
    if (!retargeter) throw new Error('the model is not loaded');
    const r = await retargeter;
    if (controller.signal.aborted) throw new DOMException('cancelled', 'AbortError');
    const result = await r.retarget(unpackMotion(msg.source), unpackSkeleton(msg.target), {
      windowSize: msg.windowSize,
      signal: controller.signal,
      onProgress: (done: number, total: number) => {
        if (!controller.signal.aborted) post({ type: 'progress', id: msg.id, done, total });
      },
    });
    if (controller.signal.aborted) throw new DOMException('cancelled', 'AbortError');
    const transfer: Transferable[] = [];
    const motion = packMotion(result.motion, transfer);
    post({ type: 'result', id: msg.id, motion, backend: result.backend, ms: result.ms }, transfer);
  } catch (e) {
    const aborted = controller.signal.aborted || (e instanceof Error && e.name === 'AbortError');
    post({ type: 'error', id: msg.id, message: e instanceof Error ? e.message : String(e), aborted });
  } finally {
    if (current?.controller === controller) current = null;
  }
}

function startInit(msg: Extract<ToWorker, { type: 'init' }>): void {
  modelUrl = msg.modelUrl;
  wasmPaths = msg.wasmPaths;
  retargeter = init(msg);
  retargeter.catch((err: unknown) => post({ type: 'init-error', message: err instanceof Error ? err.message : String(err) }));
}

// ------------------------------------------------------------------------------------------ live stream

function packFrame(f: StreamOutputFrame, transfer: Transferable[]): PackedStreamFrame {
  transfer.push(f.rotations.buffer, f.root.buffer);
  return { rotations: f.rotations, root: f.root, index: f.index };
}

/**
 * A live stream on the loaded model: its bundle is loaded again with the step graph (`{ stream: true }`; the
 * browser's cache has model.json and model.onnx), after `init` has set up onnxruntime. Pushes are answered in
 * order (the stream queues them); each answer carries the push's own time.
 */
function streamStart(msg: Extract<ToWorker, { type: 'stream-start' }>): void {
  const old = live;
  const stream = (async () => {
    if (old) await (await old.stream.catch(() => null))?.dispose();
    const source = unpackSkeleton(msg.source), target = unpackSkeleton(msg.target);
    if (msg.method === 'copy') return createCopyStream({ source, target, fps: msg.fps, lookahead: msg.lookahead, cleanFeet: msg.cleanFeet });
    if (!retargeter) throw new Error('the model is not loaded');
    await retargeter;
    if (streamBundle?.url !== modelUrl) streamBundle = { url: modelUrl, bundle: loadBundle(modelUrl, { stream: true }) };
    const bundle = await streamBundle.bundle.catch((e: unknown) => { streamBundle = null; throw e; });
    return createStreamRetargeter({ bundle, source, target, lookahead: msg.lookahead, cleanFeet: msg.cleanFeet, wasmPaths });
  })();
  live = { id: msg.id, stream, chain: stream.then(() => undefined, () => undefined), queued: 0, frames: [], ms: [], transfer: [] };
  stream.then(
    (s) => post({ type: 'stream-ready', id: msg.id, latencyFrames: s.latencyFrames, engine: s.engine }),
    (e: unknown) => post({ type: 'stream-error', id: msg.id, message: e instanceof Error ? e.message : String(e) }),
  );
}

type StreamCall = Extract<ToWorker, { type: 'stream-push' | 'stream-flush' | 'stream-reset' | 'stream-stop' }>;

/** Run the stream's calls one after another here, so a push's time is its own, not its wait behind others. */
function streamCall(msg: StreamCall): void {
  if (live?.id !== msg.id) return; // an older stream's message
  const mine = live;
  mine.queued++;
  mine.chain = mine.chain.then(() => runStreamCall(msg, mine)).finally(() => {
    mine.queued--;
    if (mine.queued === 0) postAnswers(mine);
  });
}

/** The answers gathered so far, in one message (when no call waits, or before a flush's frames). */
function postAnswers(mine: NonNullable<typeof live>): void {
  if (!mine.frames.length) return;
  post({ type: 'stream-frames', id: mine.id, frames: mine.frames, ms: mine.ms }, mine.transfer);
  mine.frames = []; mine.ms = []; mine.transfer = [];
}

async function runStreamCall(msg: StreamCall, mine: NonNullable<typeof live>): Promise<void> {
  try {
    const s = await mine.stream;
    if (msg.type === 'stream-push') {
      const t0 = performance.now();
      const f = await s.push({ rotations: msg.rotations, root: msg.root });
      mine.ms.push(performance.now() - t0);
      mine.frames.push(f ? packFrame(f, mine.transfer) : null);
    } else if (msg.type === 'stream-flush') {
      postAnswers(mine);
      const transfer: Transferable[] = [];
      const frames = (await s.flush()).map((f) => packFrame(f, transfer));
      post({ type: 'stream-flushed', id: msg.id, frames }, transfer);
    } else if (msg.type === 'stream-reset') {
      await s.reset();
    } else {
      if (live === mine) live = null;
      await s.dispose();
    }
  } catch (e) {
    post({ type: 'stream-error', id: msg.id, message: e instanceof Error ? e.message : String(e) });
  }
}

// The first `init` comes in the worker's name (see RetargetClient.create): it starts as the worker does, not
// when the page's thread, busy with its first render, gets round to delivering a message.
if (scope.name.startsWith('{')) startInit(JSON.parse(scope.name) as Extract<ToWorker, { type: 'init' }>);

scope.onmessage = (e: MessageEvent<ToWorker>) => {
  const msg = e.data;
  if (msg.type === 'init') {
    startInit(msg);
  } else if (msg.type === 'retarget') {
    void run(msg);
  } else if (msg.type === 'cancel') {
    if (current?.id === msg.id) current.controller.abort();
  } else if (msg.type === 'stream-start') {
    streamStart(msg);
  } else {
    streamCall(msg);
  }
};
