/**
 * The learned retargeter: a loaded bundle plus an onnxruntime-web session.
 *
 * `retarget(source, target)`: resample the canonical source clip to the model fps, build the input features
 * for the target skeleton, normalise, run windowed inference, decode, and resample back to the source fps
 * and exact source frame count (a self-referenced model: its correction of the copy is resampled and applied
 * to the source at its own rate, src/model/correction.ts).
 */
import { resampleMotion } from '../retarget/resample.js';
import type { Motion, Skeleton } from '../types.js';
import { BundleError, type ModelBundle, type ModelMeta } from './bundle.js';
import { MAX_BVH_FRAMES } from '../bvh/parse.js';
import { buildInputFeatures, decodeOutput, normaliseFeatures, referenceOffsets } from './features.js';
import { abortError, runWindowed } from './infer.js';
import { correctionAtSourceRate } from './correction.js';
import {
  BackendError, createSession, type Backend, type BackendAttempt, type ExtraInputs, type ModelSession, type SessionOptions,
} from './session.js';

/** Options for {@link createRetargeter}. */
export interface RetargeterOptions {
  /** Providers in preference order; default `['webgpu', 'wasm']`. */
  executionProviders?: Backend[];
  /** WASM threads (before the first session only); see {@link SessionOptions.numThreads}. */
  numThreads?: number;
  /** `ort.env.wasm.wasmPaths` (before the first session only). */
  wasmPaths?: string | Record<string, string>;
  /** Compare a WebGPU session with WASM on a probe window before using it (default true). */
  verifyWebGpu?: boolean;
}

/** Options for one {@link Retargeter.retarget} call. */
export interface RetargetOptions {
  /** Output frames per inference window, at the model fps (default `DEFAULT_WINDOW_SIZE`, 2048). */
  windowSize?: number;
  /** Progress in model-fps frames: called after each window with (done, total). */
  onProgress?: (doneFrames: number, totalFrames: number) => void;
  /** Aborts between windows with an AbortError. */
  signal?: AbortSignal;
}

/** Result of one retarget call. */
export interface RetargetResult {
  /** Canonical motion on the target skeleton, at the source fps with the source frame count. */
  motion: Motion;
  /** The execution provider that ran the network. */
  backend: Backend;
  /** Wall-clock milliseconds of the whole call. */
  ms: number;
}

/** A model ready to retarget clips. */
export interface Retargeter {
  /** The bundle's metadata. */
  readonly meta: ModelMeta;
  /** The execution provider in use. */
  readonly backend: Backend;
  /** Providers that were tried and not used, with reasons (e.g. no WebGPU adapter). */
  readonly fallbacks: BackendAttempt[];
  /**
   * Retarget a canonical clip onto a canonical target skeleton.
   * @param source canonical 22-joint motion (any fps).
   * @param target canonical 22-joint skeleton (offsets `[22, 3]`).
   */
  retarget(source: Motion, target: Skeleton, options?: RetargetOptions): Promise<RetargetResult>;
  /** Release the session; the retargeter cannot be used afterwards. */
  dispose(): Promise<void>;
}

const now = (): number => (typeof performance !== 'undefined' ? performance.now() : Date.now());

function checkCanonical(names: readonly string[], joints: readonly string[], what: string): void {
  if (names.length !== joints.length || names.some((n, i) => n !== joints[i])) {
    throw new Error(`retarget: the ${what} must be on the canonical ${joints.length}-joint skeleton (${joints.join(', ')}); canonicalise it first`);
  }
}

/**
 * The most frames one call runs through the network, at the model fps (the same limit as one BVH clip,
 * `MAX_BVH_FRAMES`): its features take about 0.9 kB per frame, and a clip whose Frame Time is wrong (seconds
 * per frame in the millions) must fail at once rather than allocate terabytes.
 */
export const MAX_MODEL_FRAMES = MAX_BVH_FRAMES;

/**
 * A source whose frame rate is within this fraction of the model's runs through the network frame for frame,
 * without resampling (and its result keeps the source's rate label): a BVH `Frame Time: 0.033333` is 30.0003 fps,
 * the rounding of 1/30 to the 6 (or 5) decimals files are written with, not another rate. Resampling such a clip
 * to 30 fps and back cost two slerps per joint and frame (a third of the time outside the network at 10,000
 * frames) and only blurred it: each output frame was interpolated twice at fractions of up to (T - 1) * 1e-5.
 */
export const SAME_RATE_TOLERANCE = 1e-4;

/** onnxruntime's words for bytes that are not an ONNX model (truncated, random, another format). */
const NOT_ONNX = /protobuf parsing failed|failed to load model|invalid model|ModelProto/i;

/** Create the session; an ONNX file that onnxruntime cannot read becomes a BundleError naming the file. */
async function openSession(bundle: ModelBundle, options: SessionOptions): Promise<ModelSession> {
  try {
    return await createSession(bundle.onnx, options);
  } catch (e) {
    const reason = e instanceof BackendError ? e.attempts.map((a) => a.reason).find((r) => NOT_ONNX.test(r)) : undefined;
    if (reason === undefined) throw e;
    throw new BundleError(`${bundle.onnxLocation}: not a readable ONNX model (onnxruntime: ${reason.replace(/^.*ERROR_MESSAGE: /, '')}); ` +
      'the file is truncated or not an ONNX file: copy the model bundle again or re-export it', 'onnx.file');
  }
}

/**
 * The graph's other inputs for one clip: a self-referenced graph's `s_ref` `[1, 66]` (the reference target,
 * features.ts `referenceOffsets`); nothing for a plain graph.
 */
export function graphExtras(bundle: ModelBundle, reference: Float32Array): ExtraInputs | undefined {
  const ref = bundle.meta.onnx.referenceInput;
  return bundle.meta.selfReference && ref ? { [ref]: { data: reference, dims: [1, reference.length] } } : undefined;
}

/** A reference input of zeros `[size of the s block]` (for the runs that check the graph, not a clip). */
/**
 * A reference target for probe runs of a self-referenced graph: the s block's normalisation mean (raw cm), so that
 * x_ref is in the training range (all zeros would normalise far outside it, where the two passes' large outputs
 * make the WebGPU check compare rounding of big numbers). Empty for a graph without the block.
 */
function probeReference(bundle: ModelBundle): Float32Array {
  let at = 0;
  for (const b of bundle.meta.inputBlocks) {
    if (b.name === 's') return bundle.mean.slice(at, at + b.size);
    at += b.size;
  }
  return new Float32Array(0);
}

/**
 * The graph's inputs must be what model.json says: `onnx.input` alone, or with `onnx.referenceInput` for a
 * self-referenced model (a bundle whose model.json and model.onnx come from different exports fails here).
 */
export function checkGraphInputs(names: readonly string[] | undefined, bundle: ModelBundle, location = bundle.onnxLocation): void {
  if (!names) return;
  const { onnx, selfReference } = bundle.meta;
  const want = selfReference ? [onnx.input, onnx.referenceInput!] : [onnx.input];
  const missing = want.filter((n) => !names.includes(n));
  const extra = names.filter((n) => !want.includes(n));
  if (missing.length === 0 && extra.length === 0) return;
  const field = selfReference ? 'onnx.referenceInput' : 'selfReference';
  throw new BundleError(`${location}: the graph takes inputs ${names.join(', ')} but model.json ` +
    (selfReference ? `says it is self-referenced with inputs ${want.join(', ')}` : `names only "${onnx.input}" (no "selfReference": true)`) +
    '; model.json and the ONNX file must come from the same export', field);
}

/**
 * The graph must take exactly `pad` frames of context on each side: `2 * pad + 1` input frames give one output
 * frame of `outputChannels`. Anything else (an error, another length) means model.json's `pad` does not fit.
 */
async function checkPad(session: ModelSession, bundle: ModelBundle): Promise<void> {
  const { pad, padLeft, padRight } = bundle.meta;
  const L = padLeft + padRight + 1;
  const fail = (what: string): never => {
    throw new BundleError(`model.json: field "pad" (${pad}) does not fit the graph ${bundle.onnxLocation}: an input of ` +
      `${L} frames ${what}, expected 1 output frame of ${bundle.outputChannels} channels; export the bundle again ` +
      '(model.json and model.onnx must come from the same export)', 'pad');
  };
  let dims: readonly number[];
  try {
    const extra = graphExtras(bundle, probeReference(bundle));
    dims = (await session.run(new Float32Array(L * bundle.inputChannels), [1, L, bundle.inputChannels], extra)).dims;
  } catch (e) {
    return fail(`failed to run (${String((e as Error).message ?? e).replace(/^.*ERROR_MESSAGE: /, '')})`);
  }
  if (dims.length !== 3 || dims[0] !== 1 || dims[1] !== 1 || dims[2] !== bundle.outputChannels) {
    fail(`gave dims [${dims.join(', ')}]`);
  }
}

/**
 * Create a retargeter from a loaded bundle.
 * @param bundle from {@link loadBundle}.
 * @param options execution providers, WASM threads and paths.
 * @throws BackendError when no requested provider works.
 * @throws BundleError when the ONNX file cannot be read as a model, or model.json's `pad` does not fit its graph
 *   (both name the file and say what to do).
 */
export async function createRetargeter(bundle: ModelBundle, options: RetargeterOptions = {}): Promise<Retargeter> {
  const { meta } = bundle;
  // A self-referenced graph (two passes, subtracted) fails its WebGPU probe check in the Chromium the page is tested
  // in (SwiftShader): it runs on WASM, and the reason is listed with the fallbacks (docs/ARCHITECTURE.md).
  const asked = options.executionProviders ?? ['webgpu', 'wasm'];
  const skipped: BackendAttempt | null = meta.selfReference && asked.includes('webgpu') && asked.includes('wasm')
    ? { provider: 'webgpu', reason: 'not used for a self-referenced graph: in the Chromium this project is tested in, its WebGPU session does not pass the probe check against WASM; WASM runs it' }
    : null;
  const providers = skipped ? asked.filter((p) => p !== 'webgpu') : options.executionProviders;
  const sessionOptions: SessionOptions = {
    executionProviders: providers,
    numThreads: options.numThreads,
    wasmPaths: options.wasmPaths,
    inputName: meta.onnx.input,
    outputName: meta.onnx.output,
    verifyWebGpu: options.verifyWebGpu,
    probeDims: [1, meta.padLeft + meta.padRight + 8, bundle.inputChannels],
    probeExtra: graphExtras(bundle, probeReference(bundle)),
  };
  let session: ModelSession | null = await openSession(bundle, sessionOptions);
  const live = session;
  if (skipped) live.fallbacks.unshift(skipped);
  try {
    checkGraphInputs(live.inputNames, bundle);
    await checkPad(live, bundle);
  } catch (e) {
    await live.release().catch(() => undefined);
    throw e;
  }

  return {
    meta,
    backend: live.backend,
    fallbacks: live.fallbacks,
    async retarget(source: Motion, target: Skeleton, opts: RetargetOptions = {}): Promise<RetargetResult> {
      if (!session) throw new Error('retarget: this retargeter has been disposed');
      const t0 = now();
      if (opts.signal?.aborted) throw abortError();
      checkCanonical(source.skeleton.names, meta.joints, 'source');
      checkCanonical(target.names, meta.joints, 'target');
      if (source.frameCount < 1) throw new Error('retarget: the source clip has no frames');

      // Cover the whole source duration (the last model frame may lie past the end; it holds the last frame).
      const sameRate = Math.abs(source.fps - meta.fps) <= SAME_RATE_TOLERANCE * meta.fps;
      const modelFrames = sameRate ? source.frameCount
        : Math.ceil(((source.frameCount - 1) * meta.fps) / source.fps - 1e-6) + 1;
      if (!(modelFrames <= MAX_MODEL_FRAMES)) {
        throw new RangeError(`retarget: the clip lasts ${+(source.frameCount / source.fps).toPrecision(4)} s ` +
          `(${source.frameCount} frames at ${+source.fps.toPrecision(6)} fps); at the model's ${meta.fps} fps that is ` +
          `${modelFrames} frames, above the limit of ${MAX_MODEL_FRAMES}: check the file's Frame Time, or split the clip`);
      }
      const atModelFps = sameRate ? source : resampleMotion(source, meta.fps, modelFrames);
      const T = atModelFps.frameCount;
      const { features, origin } = buildInputFeatures(atModelFps, target.offsets, meta.rootNormalisation);
      normaliseFeatures(features, bundle.mean, bundle.std, bundle.clip);
      const y = await runWindowed(session, features, T, {
        pad: meta.pad,
        padLeft: meta.padLeft,
        padRight: meta.padRight,
        windowSize: opts.windowSize,
        onProgress: opts.onProgress,
        signal: opts.signal,
        extra: graphExtras(bundle, referenceOffsets(atModelFps.skeleton, target, meta.rootNormalisation)),
      });
      const decoded = decodeOutput(y, target, origin, meta.fps, meta.rootNormalisation);
      // A self-referenced model's output is a correction of the copy: carried to the source's rate as one
      // (correction.ts), so that where it is zero the result is the source's own copy, at any frame rate.
      const motion = sameRate ? { ...decoded, fps: source.fps }
        : meta.selfReference ? correctionAtSourceRate(source, atModelFps, decoded, target, meta.rootNormalisation)
          : resampleMotion(decoded, source.fps, source.frameCount);
      return { motion, backend: live.backend, ms: now() - t0 };
    },
    async dispose(): Promise<void> {
      const s = session;
      session = null;
      if (s) await s.release();
    },
  };
}
