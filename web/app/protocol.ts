/**
 * Messages between the page and the inference worker (web/worker.ts). Motions and skeletons travel as
 * typed arrays that are transferred, not copied; `packMotion` copies the arrays first so the sender keeps
 * its own.
 */
import type { Motion, Skeleton } from '../../src/index.js';

import type { Backend } from '../../src/index.js';

export type { Backend };

export interface PackedSkeleton {
  names: string[];
  parents: Int32Array;
  offsets: Float32Array;
}

export interface PackedMotion {
  skeleton: PackedSkeleton;
  fps: number;
  frameCount: number;
  rotations: Float32Array;
  rootPositions: Float32Array;
  translations?: Float32Array;
}

export type ToWorker =
  /** `webGpuAdapter`: whether the page found a WebGPU adapter (undefined: not known yet; the worker asks itself). */
  | { type: 'init'; modelUrl: string; wasmPaths: string; executionProviders: Backend[]; numThreads?: number; webGpuAdapter?: boolean }
  | { type: 'retarget'; id: number; source: PackedMotion; target: PackedSkeleton; windowSize?: number }
  | { type: 'cancel'; id: number }
  /**
   * Live mode (web/app/live.ts): a stream retargeter on the loaded model (`tdcn`, its step graph) or the copy;
   * `id` names the stream (a newer `stream-start` replaces the older one). Frames are pushed one message each.
   */
  | { type: 'stream-start'; id: number; method: 'tdcn' | 'copy'; source: PackedSkeleton; target: PackedSkeleton; lookahead: number; fps: number; cleanFeet: boolean }
  | { type: 'stream-push'; id: number; rotations: Float32Array; root: Float32Array }
  | { type: 'stream-flush'; id: number }
  | { type: 'stream-reset'; id: number }
  | { type: 'stream-stop'; id: number };

/** One output frame of the live stream: the target's canonical pose and the input frame it belongs to. */
export interface PackedStreamFrame { rotations: Float32Array; root: Float32Array; index: number }

export type FromWorker =
  /** `padRight`: the model's frames of future (the live lookahead's maximum; 0 for a causal model). */
  | { type: 'ready'; modelName: string; fps: number; backend: Backend; fallbacks: string[]; padRight: number; causal: boolean }
  | { type: 'init-error'; message: string }
  /** The WASM runtime's download while `init` runs (the model, a tenth of its size, arrives alongside): bytes so far, of `total` (0: unknown). */
  | { type: 'loading'; loaded: number; total: number }
  | { type: 'progress'; id: number; done: number; total: number }
  | { type: 'result'; id: number; motion: PackedMotion; backend: Backend; ms: number }
  | { type: 'error'; id: number; message: string; aborted: boolean }
  | { type: 'stream-ready'; id: number; latencyFrames: number; engine: string }
  /**
   * The answers to the pushes run since the last such message, in order (one message for a burst of pushes: a
   * page whose thread is slow reads one message per rendered frame): for each, the frame it completed (null
   * while the latency fills) and the push's time in the worker (ms).
   */
  | { type: 'stream-frames'; id: number; frames: (PackedStreamFrame | null)[]; ms: number[] }
  | { type: 'stream-flushed'; id: number; frames: PackedStreamFrame[] }
  | { type: 'stream-error'; id: number; message: string };

export function packSkeleton(s: Skeleton, transfer: Transferable[]): PackedSkeleton {
  const parents = Int32Array.from(s.parents);
  const offsets = Float32Array.from(s.offsets);
  transfer.push(parents.buffer, offsets.buffer);
  return { names: [...s.names], parents, offsets };
}

export function packMotion(m: Motion, transfer: Transferable[]): PackedMotion {
  const rotations = Float32Array.from(m.rotations);
  const rootPositions = Float32Array.from(m.rootPositions);
  transfer.push(rotations.buffer, rootPositions.buffer);
  let translations: Float32Array | undefined;
  if (m.translations) { translations = Float32Array.from(m.translations); transfer.push(translations.buffer); }
  return { skeleton: packSkeleton(m.skeleton, transfer), fps: m.fps, frameCount: m.frameCount, rotations, rootPositions, translations };
}

/** The inverse of packing: the arrays are used as they are (they were transferred to us). */
export function unpackSkeleton(p: PackedSkeleton): Skeleton {
  return { names: p.names, parents: p.parents, offsets: p.offsets };
}

export function unpackMotion(p: PackedMotion): Motion {
  const m: Motion = {
    skeleton: unpackSkeleton(p.skeleton), fps: p.fps, frameCount: p.frameCount,
    rotations: p.rotations, rootPositions: p.rootPositions,
  };
  if (p.translations) m.translations = p.translations;
  return m;
}
