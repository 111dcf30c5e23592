/**
 * Windowed inference: a clip of any length through a TDCN whose graph maps `[1, W + 2*pad, C_in]` to
 * `[1, W, C_out]`. The clip is edge-padded with `pad` copies of its first and last frame; each window of W
 * output frames is fed with its `pad` frames of context on each side, so the stitched result equals
 * whole-sequence inference. Working memory is bounded by the window size, whatever the clip length (only the
 * `[T, C_out]` result grows with T). A model with different context on each side (model.json `padLeft`,
 * `padRight`; a causal model has padRight 0) is padded with `padLeft` copies of the first frame and `padRight`
 * of the last.
 */
import type { ExtraInputs, ModelSession } from './session.js';

/** Options for {@link runWindowed}. */
export interface WindowedOptions {
  /** Context frames per side consumed by the graph (model.json `pad`, 40 for the TDCN). */
  pad: number;
  /** Context frames before each output frame when they differ from `pad` (model.json `padLeft`; a causal model's 80). */
  padLeft?: number;
  /** Context frames after each output frame when they differ from `pad` (model.json `padRight`; 0 for a causal model). */
  padRight?: number;
  /** Output frames per window (default {@link DEFAULT_WINDOW_SIZE}, 2048). */
  windowSize?: number;
  /** Called after each window with the number of output frames done so far and the total T. */
  onProgress?: (doneFrames: number, totalFrames: number) => void;
  /** Checked before each window; when aborted the promise rejects with an AbortError. */
  signal?: AbortSignal;
  /** The graph's other inputs, the same for every window (a self-referenced graph's `s_ref` `[1, 66]`). */
  extra?: ExtraInputs;
}

/**
 * Default number of output frames per window. 2048 rather than 512: the context frames each window computes
 * again fall from 14 % to 4 % of the work and onnxruntime's convolutions get longer rows, so a long clip runs
 * about 15 % faster on one WASM thread (docs/PERFORMANCE.md, "Window size"), with bit-identical output (windows
 * of 512 frames or more give the same float32 values; tests/model-infer.test.ts). Working memory stays about
 * 2 MB per activation.
 */
export const DEFAULT_WINDOW_SIZE = 2048;

/**
 * An AbortError: `DOMException('Aborted', 'AbortError')` where DOMException exists, else an Error named
 * AbortError.
 */
export function abortError(): Error {
  if (typeof DOMException === 'function') return new DOMException('Aborted', 'AbortError');
  const e = new Error('Aborted');
  e.name = 'AbortError';
  return e;
}

/**
 * Run a clip through the session window by window.
 * @param session a {@link ModelSession} (graph `[1, L, C_in] -> [1, L - 2*pad, C_out]`).
 * @param features `[T, C_in]` float32, normalised, not padded.
 * @param T frame count (>= 1).
 * @param options pad, window size, progress callback, abort signal.
 * @returns `[T, C_out]` float32.
 * @throws AbortError when `signal` is aborted before or between windows.
 */
export async function runWindowed(
  session: ModelSession,
  features: Float32Array,
  T: number,
  options: WindowedOptions,
): Promise<Float32Array> {
  const { pad, signal, onProgress } = options;
  const padLeft = options.padLeft ?? pad, padRight = options.padRight ?? pad;
  const W = options.windowSize ?? DEFAULT_WINDOW_SIZE;
  if (!Number.isInteger(T) || T < 1) throw new Error(`runWindowed: T must be a positive integer, got ${T}`);
  for (const [k, v] of [['pad', pad], ['padLeft', padLeft], ['padRight', padRight]] as const) {
    if (!Number.isInteger(v) || v < 0) throw new Error(`runWindowed: ${k} must be a non-negative integer, got ${v}`);
  }
  if (!Number.isInteger(W) || W < 1) throw new Error(`runWindowed: windowSize must be a positive integer, got ${W}`);
  if (features.length % T !== 0 || features.length === 0) {
    throw new Error(`runWindowed: features length ${features.length} is not T=${T} times a channel count`);
  }
  const C = features.length / T;
  if (signal?.aborted) throw abortError();

  let out: Float32Array | null = null; // [T, C_out], allocated once the output width is known
  let cOut = 0;
  let buffer: Float32Array | null = null; // [W + 2*pad, C] reused for full windows
  for (let start = 0; start < T; start += W) {
    if (signal?.aborted) throw abortError();
    const w = Math.min(W, T - start);
    const L = w + padLeft + padRight;
    let x: Float32Array;
    if (w === W) x = buffer ??= new Float32Array(L * C);
    else x = new Float32Array(L * C);
    // Input frame i of the window is clip frame clamp(start - padLeft + i, 0, T - 1) (edge padding).
    const first = start - padLeft;
    for (let i = 0; i < L; i++) {
      const f = Math.min(T - 1, Math.max(0, first + i));
      x.set(features.subarray(f * C, (f + 1) * C), i * C);
    }
    const y = await session.run(x, [1, L, C], options.extra);
    const dims = y.dims;
    if (dims.length !== 3 || dims[0] !== 1 || dims[1] !== w) {
      throw new Error(`runWindowed: the graph returned dims [${dims.join(', ')}] for input [1, ${L}, ${C}]; expected [1, ${w}, C_out] (${padLeft === padRight ? `is pad=${pad} right?` : `are padLeft=${padLeft}, padRight=${padRight} right?`})`);
    }
    if (!out) {
      cOut = dims[2];
      out = new Float32Array(T * cOut);
    } else if (dims[2] !== cOut) {
      throw new Error(`runWindowed: output width changed from ${cOut} to ${dims[2]}`);
    }
    out.set(y.data.subarray(0, w * cOut), start * cOut);
    onProgress?.(start + w, T);
  }
  return out!;
}
