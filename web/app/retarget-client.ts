/**
 * The page's side of the inference worker. `retarget()` sends one request; a newer request cancels the
 * older one (its promise rejects with an `AbortError`), so only the latest result ever arrives.
 *
 * ```ts
 * const { client, ready } = RetargetClient.create({ modelUrl: 'models/default/', wasmPaths: 'ort/', executionProviders: ['webgpu', 'wasm'] });
 * await ready;                                    // another model later: await client.init({ ... })
 * const { motion, backend, ms } = await client.retarget(clip, targetSkeleton, { onProgress });
 * ```
 */
import type { Motion, Skeleton } from '../../src/index.js';
import type { Backend, FromWorker, PackedStreamFrame, ToWorker } from './protocol.js';
import { packMotion, packSkeleton, unpackMotion } from './protocol.js';

export interface InitOptions {
  /** Folder URL of the model bundle (model.json + model.onnx). */
  modelUrl: string;
  /** Folder URL of onnxruntime-web's .wasm/.mjs files (served by this site). */
  wasmPaths: string;
  executionProviders: Backend[];
  /** WASM threads; default: the library's (`crossOriginIsolated ? min(4, cores) : 1`). */
  numThreads?: number;
  /** Whether the page found a WebGPU adapter (index.html asks early); undefined: the worker asks. */
  webGpuAdapter?: boolean;
}

export interface WorkerInfo { modelName: string; fps: number; backend: Backend; fallbacks: string[]; padRight: number; causal: boolean }

/** What a live stream tells its owner (web/app/live.ts). */
export interface StreamHandlers {
  /**
   * The answers to pushes, in push order (several at once after a burst): the output frame each completed
   * (null while the latency fills) and each push's time in the worker (ms).
   */
  onFrames(frames: (PackedStreamFrame | null)[], ms: number[]): void;
  onFlushed(frames: PackedStreamFrame[]): void;
  onError(message: string): void;
}

/** A live stream in the worker (see {@link RetargetClient.startStream}). */
export interface StreamHandle {
  /** Resolves with the stream's latency and engine once the worker has made it (rejects with its error). */
  ready: Promise<{ latencyFrames: number; engine: string }>;
  /** Push one canonical source frame (the arrays are copied). */
  push(rotations: Float32Array, root: Float32Array): void;
  flush(): void;
  reset(): void;
  /** Dispose of the stream in the worker; its later answers are dropped. */
  stop(): void;
}

export interface RetargetOptions {
  windowSize?: number;
  onProgress?(done: number, total: number): void;
}

export interface RetargetResult { motion: Motion; backend: Backend; ms: number }

interface Pending {
  resolve(r: RetargetResult): void;
  reject(e: Error): void;
  onProgress?(done: number, total: number): void;
}

export class RetargetClient {
  private nextId = 1;
  private pending = new Map<number, Pending>();
  private initWaiter: { resolve(v: WorkerInfo): void; reject(e: Error): void } | null = null;
  private onLoading?: (loaded: number, total: number) => void;
  private streams = new Map<number, { handlers: StreamHandlers; ready: { resolve(v: { latencyFrames: number; engine: string }): void; reject(e: Error): void } | null }>();

  constructor(private readonly worker: Worker) {
    worker.onmessage = (e: MessageEvent<FromWorker>) => this.onMessage(e.data);
    worker.onerror = (e: ErrorEvent) => {
      const err = new Error(`inference worker failed: ${e.message || 'unknown error'}`);
      this.initWaiter?.reject(err);
      this.initWaiter = null;
      for (const p of this.pending.values()) p.reject(err);
      this.pending.clear();
    };
  }

  /**
   * The inference worker (web/worker.ts) with its first model already loading: the `init` travels in the
   * worker's name, so the worker starts on it as soon as its script runs, without waiting for this thread to
   * deliver a message. `ready` is that `init`'s answer (see {@link init}).
   */
  static create(options: InitOptions, onLoading?: (loaded: number, total: number) => void): { client: RetargetClient; ready: Promise<WorkerInfo> } {
    const init: ToWorker = { type: 'init', ...options };
    const worker = new Worker(new URL('../worker.ts', import.meta.url), { type: 'module', name: JSON.stringify(init) });
    const client = new RetargetClient(worker);
    return { client, ready: client.waitForInit(onLoading) };
  }

  /** Load the model in the worker; `onLoading` hears how much of the WASM runtime has arrived. */
  init(options: InitOptions, onLoading?: (loaded: number, total: number) => void): Promise<WorkerInfo> {
    const ready = this.waitForInit(onLoading);
    this.send({ type: 'init', ...options });
    return ready;
  }

  private waitForInit(onLoading?: (loaded: number, total: number) => void): Promise<WorkerInfo> {
    return new Promise((resolve, reject) => {
      this.initWaiter = { resolve, reject };
      this.onLoading = onLoading;
    });
  }

  retarget(source: Motion, target: Skeleton, options: RetargetOptions = {}): Promise<RetargetResult> {
    this.cancelAll();
    const id = this.nextId++;
    const transfer: Transferable[] = [];
    const msg: ToWorker = {
      type: 'retarget', id,
      source: packMotion(source, transfer), target: packSkeleton(target, transfer),
      windowSize: options.windowSize,
    };
    return new Promise<RetargetResult>((resolve, reject) => {
      this.pending.set(id, { resolve, reject, onProgress: options.onProgress });
      this.worker.postMessage(msg, transfer);
    });
  }

  /**
   * A live stream retargeter in the worker on the loaded model (`tdcn`: its step graph; or the copy), from
   * `source` (canonical) to `target` (canonical) with `lookahead` frames of future, frames at `fps`, and the
   * online foot clean-up when `cleanFeet`. A newer stream replaces it.
   */
  startStream(options: { method: 'tdcn' | 'copy'; source: Skeleton; target: Skeleton; lookahead: number; fps: number; cleanFeet: boolean }, handlers: StreamHandlers): StreamHandle {
    const id = this.nextId++;
    for (const sid of this.streams.keys()) this.streams.delete(sid);
    const entry: { handlers: StreamHandlers; ready: { resolve(v: { latencyFrames: number; engine: string }): void; reject(e: Error): void } | null } = { handlers, ready: null };
    const ready = new Promise<{ latencyFrames: number; engine: string }>((resolve, reject) => { entry.ready = { resolve, reject }; });
    this.streams.set(id, entry);
    const transfer: Transferable[] = [];
    this.worker.postMessage({
      type: 'stream-start', id, method: options.method, lookahead: options.lookahead, fps: options.fps, cleanFeet: options.cleanFeet,
      source: packSkeleton(options.source, transfer), target: packSkeleton(options.target, transfer),
    } satisfies ToWorker, transfer);
    return {
      ready,
      push: (rotations, root) => {
        const r = Float32Array.from(rotations), p = Float32Array.from(root);
        this.worker.postMessage({ type: 'stream-push', id, rotations: r, root: p } satisfies ToWorker, [r.buffer, p.buffer]);
      },
      flush: () => this.send({ type: 'stream-flush', id }),
      reset: () => this.send({ type: 'stream-reset', id }),
      stop: () => { this.streams.delete(id); this.send({ type: 'stream-stop', id }); },
    };
  }

  /** Cancel every running request (their promises reject with an AbortError). */
  cancelAll(): void {
    for (const [id, p] of this.pending) {
      this.send({ type: 'cancel', id });
      p.reject(abortError());
    }
    this.pending.clear();
  }

  terminate(): void {
    this.cancelAll();
    this.worker.terminate();
  }

  private send(msg: ToWorker): void { this.worker.postMessage(msg); }

  private onMessage(msg: FromWorker): void {
    switch (msg.type) {
      case 'ready': {
        const { modelName, fps, backend, fallbacks, padRight, causal } = msg;
        this.initWaiter?.resolve({ modelName, fps, backend, fallbacks, padRight, causal });
        this.initWaiter = null;
        break;
      }
      case 'loading': this.onLoading?.(msg.loaded, msg.total); break;
      case 'init-error': this.initWaiter?.reject(new Error(msg.message)); this.initWaiter = null; break;
      case 'progress': this.pending.get(msg.id)?.onProgress?.(msg.done, msg.total); break;
      case 'result': {
        const p = this.pending.get(msg.id);
        this.pending.delete(msg.id);
        p?.resolve({ motion: unpackMotion(msg.motion), backend: msg.backend, ms: msg.ms });
        break;
      }
      case 'error': {
        const p = this.pending.get(msg.id);
        this.pending.delete(msg.id);
        p?.reject(msg.aborted ? abortError() : new Error(msg.message));
        break;
      }
      case 'stream-ready': {
        const s = this.streams.get(msg.id);
        s?.ready?.resolve({ latencyFrames: msg.latencyFrames, engine: msg.engine });
        if (s) s.ready = null;
        break;
      }
      case 'stream-frames': this.streams.get(msg.id)?.handlers.onFrames(msg.frames, msg.ms); break;
      case 'stream-flushed': this.streams.get(msg.id)?.handlers.onFlushed(msg.frames); break;
      case 'stream-error': {
        const s = this.streams.get(msg.id);
        if (s?.ready) { s.ready.reject(new Error(msg.message)); s.ready = null; } else s?.handlers.onError(msg.message);
        break;
      }
    }
  }
}

function abortError(): Error {
  const e = new Error('cancelled');
  e.name = 'AbortError';
  return e;
}

export function isAbort(e: unknown): boolean {
  return e instanceof Error && e.name === 'AbortError';
}

/**
 * The network's answers remembered per source clip and target skeleton (by identity), for `retargetMotion`:
 * the page runs the pipeline again when "Clean feet" is turned on, and the network's part of that run is the
 * answer it already has (or the request still running), not a second inference. A failed or cancelled
 * request is forgotten. `clear()` when the model changes.
 */
export class RememberingRetargeter {
  private answers = new WeakMap<Motion, WeakMap<Skeleton, Promise<RetargetResult>>>();

  constructor(private readonly client: RetargetClient) {}

  retarget(source: Motion, target: Skeleton, options: RetargetOptions = {}): Promise<RetargetResult> {
    let byTarget = this.answers.get(source);
    if (!byTarget) { byTarget = new WeakMap(); this.answers.set(source, byTarget); }
    const known = byTarget.get(target);
    if (known) return known;
    const answer = this.client.retarget(source, target, options);
    byTarget.set(target, answer);
    answer.catch(() => { if (byTarget.get(target) === answer) byTarget.delete(target); });
    return answer;
  }

  /** Forget every answer (another model). */
  clear(): void {
    this.answers = new WeakMap();
  }
}
