/**
 * Streaming retargeting (docs/ARCHITECTURE.md, "Streaming"): frames in one at a time, the target's frames out
 * as soon as the network has the future it needs.
 *
 *   const bundle = await loadBundle(dir, { stream: true });
 *   const s = await createStreamRetargeter({ bundle, source, target, lookahead: 40 });
 *   for (const f of frames) { const out = await s.push(f); if (out) show(out); }
 *   for (const out of await s.flush()) show(out);
 *
 * Two engines, the same output:
 *  - `'step'` (the bundle has `stream` and was loaded with `{ stream: true }`): the step graph model-stream.onnx,
 *    one network frame per push (each layer's past activations are carried as state), so the cost per push does
 *    not depend on the clip length or a window;
 *  - `'window'` (any bundle): the full graph on one window of `receptiveField` frames per push.
 * A lookahead below padRight costs `padRight - lookahead` more network frames per push on the step engine
 * (the missing future is fed speculatively from the committed state and thrown away); at lookahead 0 that is
 * about the cost of one window run (tools/bench/stream.ts).
 *
 * Output equals {@link createRetargeter}'s `retarget` of the same clip (the frame rate being the model's) for every
 * frame when `lookahead = padRight`; for a smaller lookahead, frame f is produced when frame f + lookahead arrives,
 * with frames after it replaced by copies of the newest one (batch inference pads the clip's end the same way),
 * so the last `lookahead` frames (made at `flush`) equal batch and earlier ones differ where the motion's future
 * differs from a held pose. With `cleanFeet` the online foot clean-up (src/retarget/cleanfeet-online.ts) holds
 * min(lookahead, 18) frames of the output and the network gets the rest of the lookahead. Memory is fixed: a
 * ring of `receptiveField` feature frames (window engine) or the step graph's state tensors, whatever the
 * number of frames pushed.
 */
import { FEATURE_JOINTS, INPUT_CHANNELS, OUTPUT_CHANNELS, buildInputFeatures, decodeOutput, normaliseFeatures, referenceOffsets, rootScale } from './features.js';
import type { ModelBundle } from './bundle.js';
import { configureOrt, createSession, loadOrt, type Backend, type ModelSession } from './session.js';
import { checkGraphInputs, graphExtras } from './retargeter.js';
import { copyRetarget } from '../retarget/copy.js';
import { createOnlineCleanFeet, onlineCleanFeetUsefulHold, type OnlineCleanFeet, type OnlineCleanFeetOptions } from '../retarget/cleanfeet-online.js';
import type { Motion, Skeleton } from '../types.js';

/** One frame of canonical motion: local rotations `[22 * 4]` (w, x, y, z; the root's global) and the root `[3]` cm. */
export interface StreamFrame {
  rotations: Float32Array;
  root: Float32Array;
}

/** An output frame: the target's canonical pose, and which input frame (0-based, since the start or `reset`) it is. */
export interface StreamOutputFrame extends StreamFrame {
  index: number;
}

/** Options of {@link createStreamRetargeter}. */
export interface StreamRetargeterOptions {
  /** The model; load it with `loadBundle(dir, { stream: true })` to use its step graph. */
  bundle: ModelBundle;
  /** The source's canonical skeleton (what the frames pushed are posed on). */
  source: Skeleton;
  /** The target's canonical skeleton. */
  target: Skeleton;
  /** Frames of future the caller accepts, `0..padRight`; default padRight (the exact case). */
  lookahead?: number;
  /** The frame rate of the frames pushed; must be the model's (model.json `fps`), the default. */
  fps?: number;
  /** `'step'` (needs `bundle.streamOnnx`) or `'window'`; default `'step'` when the bundle has its step graph loaded. */
  engine?: StreamEngine;
  /** WASM threads (before the first session only). */
  numThreads?: number;
  /** `ort.env.wasm.wasmPaths` (before the first session only). */
  wasmPaths?: string | Record<string, string>;
  /**
   * The online foot clean-up (src/retarget/cleanfeet-online.ts; true for the defaults): it holds `holdFrames`
   * frames (default min(lookahead, 18)) taken out of the lookahead, so `latencyFrames` stays the lookahead.
   */
  cleanFeet?: boolean | OnlineCleanFeetOptions;
}

/** How the network is run per push (module comment). */
export type StreamEngine = 'step' | 'window';

/** A streaming retargeter. Calls are queued: each runs after the previous one has finished. */
export interface StreamRetargeter {
  /**
   * Feed the next source frame (its arrays are copied). Resolves to the target frame that is now complete
   * (input frame `n - latencyFrames` for the n-th frame pushed), or null while the latency is filling.
   * @throws RangeError for arrays of the wrong length or non-finite values; Error after `flush` (call `reset`).
   */
  push(frame: StreamFrame): Promise<StreamOutputFrame | null>;
  /** End of input: the frames not yet returned (the last `latencyFrames`), with the clip's end edge-padded as batch does. */
  flush(): Promise<StreamOutputFrame[]>;
  /** Forget the clip (origin, state, frame count): the next push starts a new one. */
  reset(): Promise<void>;
  /** Frames between a frame pushed and the output it completes: the lookahead (with `cleanFeet`, its hold where that is larger). */
  readonly latencyFrames: number;
  /** The engine in use. */
  readonly engine: StreamEngine | 'copy';
  /** The execution provider (always `'wasm'`; a one-frame graph gains nothing from WebGPU). */
  readonly backend: Backend;
  /** Network frames per push, the steady state: 1 + padRight - lookahead (step), receptiveField (window), 0 (copy). */
  readonly networkFramesPerPush: number;
  /** Release the sessions. */
  dispose(): Promise<void>;
}

function checkCanonical(s: Skeleton, joints: readonly string[], what: string): void {
  if (s.names.length !== joints.length || s.names.some((n, i) => n !== joints[i])) {
    throw new Error(`createStreamRetargeter: the ${what} must be on the canonical ${joints.length}-joint skeleton; canonicalise it first`);
  }
}

function checkFrame(frame: StreamFrame, n: number): void {
  const J = FEATURE_JOINTS;
  if (!(frame?.rotations instanceof Float32Array) || frame.rotations.length !== J * 4) {
    throw new RangeError(`stream: frame ${n}: rotations must be a Float32Array [${J * 4}]`);
  }
  if (!(frame.root instanceof Float32Array) || frame.root.length !== 3) throw new RangeError(`stream: frame ${n}: root must be a Float32Array [3]`);
  for (const v of frame.rotations) if (!Number.isFinite(v)) throw new RangeError(`stream: frame ${n}: a rotation is not finite`);
  for (const v of frame.root) if (!Number.isFinite(v)) throw new RangeError(`stream: frame ${n}: the root is not finite`);
}

/** Serialise async calls: each starts after the previous settled. */
function queue(): <T>(f: () => Promise<T>) => Promise<T> {
  let tail: Promise<unknown> = Promise.resolve();
  return <T>(f: () => Promise<T>): Promise<T> => {
    const p = tail.then(f);
    tail = p.catch(() => undefined);
    return p;
  };
}

/** Per-frame features and decoding, the batch path's arithmetic one frame at a time. */
class FrameCodec {
  private readonly H: number;
  private origin: [number, number] | null = null;
  constructor(private readonly bundle: ModelBundle, private readonly source: Skeleton, private readonly target: Skeleton) {
    this.H = rootScale(source, bundle.meta.rootNormalisation);
    if (!(this.H > 0)) throw new Error('createStreamRetargeter: the source skeleton has no positive root scale');
  }
  reset(): void { this.origin = null; }
  /** Normalised input features `[223]` of one frame. */
  encode(frame: StreamFrame): Float32Array {
    const m: Motion = { skeleton: this.source, fps: this.bundle.meta.fps, frameCount: 1, rotations: frame.rotations, rootPositions: frame.root };
    const { features } = buildInputFeatures(m, this.target.offsets, this.bundle.meta.rootNormalisation);
    this.origin ??= [frame.root[0], frame.root[2]];
    // r relative to the clip's first frame (buildInputFeatures of one frame measured it from this frame)
    const oR = 7 * FEATURE_JOINTS;
    features[oR] = (frame.root[0] - this.origin[0]) / this.H;
    features[oR + 2] = (frame.root[2] - this.origin[1]) / this.H;
    return normaliseFeatures(features, this.bundle.mean, this.bundle.std, this.bundle.clip);
  }
  decode(y: Float32Array, index: number): StreamOutputFrame {
    const m = decodeOutput(y.subarray(0, OUTPUT_CHANNELS), this.target, this.origin!, this.bundle.meta.fps, this.bundle.meta.rootNormalisation);
    return { rotations: m.rotations, root: m.rootPositions, index };
  }
}

interface Engine {
  /** Commit frame `m` (normalised features); return the output for frame `m - lookahead` when there is one. */
  push(x: Float32Array, m: number): Promise<Float32Array | null>;
  /** End of input after `T` frames: outputs of frames `from..T-1`. */
  flush(T: number, from: number): Promise<Float32Array[]>;
  reset(): void;
  release(): Promise<void>;
}

type Ort = Awaited<ReturnType<typeof loadOrt>>;

/** The step graph: one network frame per committed input frame; speculative frames for a short lookahead. */
async function stepEngine(bundle: ModelBundle, lookahead: number, reference: Float32Array): Promise<Engine> {
  const spec = bundle.meta.stream!;
  const ort: Ort = await loadOrt();
  const session = await ort.InferenceSession.create(bundle.streamOnnx!, { executionProviders: ['wasm'], graphOptimizationLevel: 'all' });
  const want = [spec.input, ...spec.states.map((s) => s.input), ...(spec.referenceInput ? [spec.referenceInput] : [])];
  if (want.length !== session.inputNames.length || want.some((n) => !session.inputNames.includes(n))) {
    await session.release();
    throw new Error(`${bundle.streamLocation ?? spec.file}: the step graph takes inputs ${session.inputNames.join(', ')} but model.json "stream" ` +
      `names ${want.join(', ')}; run python -m training export-stream again`);
  }
  // a self-referenced step graph: the reference target [1, 66], the same every frame
  const ref = spec.referenceInput ? { [spec.referenceInput]: new ort.Tensor('float32', reference, [1, reference.length]) } : {};
  const { padLeft, padRight } = bundle.meta;
  const rf = padLeft + padRight + 1;
  type State = Record<string, InstanceType<Ort['Tensor']>>;
  const zeros = (): State => Object.fromEntries(spec.states.map((s) => [s.input, new ort.Tensor('float32', new Float32Array(s.shape[0] * s.shape[1] * s.shape[2]), s.shape)]));
  const outNames = [spec.output, ...spec.states.map((s) => s.output)];
  let state = zeros();
  let fed = 0; // padded frames fed: the next one has padded index `fed`
  let last: Float32Array | null = null;

  const step = async (x: Float32Array, st: State): Promise<{ y: Float32Array; st: State }> => {
    const feeds: State = { ...st, ...ref, [spec.input]: new ort.Tensor('float32', x, [1, 1, x.length]) };
    const r = await session.run(feeds, outNames);
    const next: State = {};
    for (const s of spec.states) next[s.input] = r[s.output] as InstanceType<Ort['Tensor']>;
    return { y: r[spec.output].data as Float32Array, st: next };
  };
  const commit = async (x: Float32Array): Promise<Float32Array> => {
    const r = await step(x, state);
    state = r.st;
    fed++;
    return r.y;
  };
  return {
    async push(x, m) {
      if (m === 0) for (let i = 0; i < padLeft; i++) await commit(x); // the clip's start, edge-padded
      let y = await commit(x);
      last = x;
      const f = m - lookahead;
      if (f < 0) return null;
      if (lookahead === padRight) return fed - 1 - (rf - 1) === f ? y : null;
      // the future beyond m: copies of frame m, from the committed state, not kept
      let st = state;
      for (let k = 0; k < padRight - lookahead; k++) ({ y, st } = await step(x, st));
      return y;
    },
    async flush(T, from) {
      const out: Float32Array[] = [];
      for (let k = 1; k <= padRight; k++) {
        const y = await commit(last!);
        const c = T - 1 - padRight + k;
        if (c >= from && c >= 0) out.push(y);
      }
      return out;
    },
    reset() {
      state = zeros();
      fed = 0;
      last = null;
    },
    release: () => session.release(),
  };
}

/** The full graph on one window of receptiveField frames per output frame (a ring of the last rf frames). */
async function windowEngine(bundle: ModelBundle, lookahead: number, reference: Float32Array, numThreads?: number,
  wasmPaths?: string | Record<string, string>): Promise<Engine> {
  const { padLeft, padRight } = bundle.meta;
  const rf = padLeft + padRight + 1;
  const C = INPUT_CHANNELS;
  const session: ModelSession = await createSession(bundle.onnx, {
    executionProviders: ['wasm'], numThreads, wasmPaths, inputName: bundle.meta.onnx.input, outputName: bundle.meta.onnx.output,
  });
  try {
    checkGraphInputs(session.inputNames, bundle);
  } catch (e) {
    await session.release();
    throw e;
  }
  const extra = graphExtras(bundle, reference);
  const ring = new Float32Array(rf * C);
  const win = new Float32Array(rf * C);
  const run = async (f: number, end: number): Promise<Float32Array> => {
    // input i is frame clamp(f - padLeft + i, 0, end), as runWindowed pads the clip
    for (let i = 0; i < rf; i++) {
      const g = Math.min(end, Math.max(0, f - padLeft + i)) % rf;
      win.set(ring.subarray(g * C, (g + 1) * C), i * C);
    }
    const y = await session.run(win, [1, rf, C], extra);
    return y.data.slice(0, OUTPUT_CHANNELS);
  };
  return {
    async push(x, m) {
      ring.set(x, (m % rf) * C);
      const f = m - lookahead;
      return f < 0 ? null : run(f, m);
    },
    async flush(T, from) {
      const out: Float32Array[] = [];
      for (let f = Math.max(0, from); f < T; f++) out.push(await run(f, T - 1));
      return out;
    },
    reset() { ring.fill(0); },
    release: () => session.release(),
  };
}

/**
 * Create a streaming retargeter (module comment).
 * @throws RangeError for a lookahead outside `0..padRight` or a frame rate that is not the model's; Error for a
 *   non-canonical skeleton or `engine: 'step'` on a bundle without its step graph.
 */
export async function createStreamRetargeter(options: StreamRetargeterOptions): Promise<StreamRetargeter> {
  const { bundle, source, target } = options;
  const { meta } = bundle;
  checkCanonical(source, meta.joints, 'source');
  checkCanonical(target, meta.joints, 'target');
  const lookahead = options.lookahead ?? meta.padRight;
  if (!Number.isInteger(lookahead) || lookahead < 0 || lookahead > meta.padRight) {
    throw new RangeError(`createStreamRetargeter: lookahead must be an integer in 0..${meta.padRight} (the model's padRight), got ${lookahead}`);
  }
  if (options.fps !== undefined && options.fps !== meta.fps) {
    throw new RangeError(`createStreamRetargeter: the frames must come at the model's ${meta.fps} fps, got ${options.fps}; resample the source first`);
  }
  // tools/bench/stream.ts (WASM, 1 thread): a push costs 0.19 ms on the step engine at lookahead 40, 1.5 ms at
  // lookahead 0 (41 step runs, back to back), and 1.5 ms on the window engine at any lookahead: step by default.
  const hasStep = !!(bundle.streamOnnx && meta.stream);
  const engine: StreamEngine = options.engine ?? (hasStep ? 'step' : 'window');
  if (engine === 'step' && !(bundle.streamOnnx && meta.stream)) {
    throw new Error(`createStreamRetargeter: the bundle has no step graph loaded (model.json "stream" and loadBundle(dir, { stream: true })); ` +
      "use engine 'window' or run python -m training export-stream");
  }
  // The clean-up's hold comes out of the lookahead: the network gets the rest (feetPlan).
  const { hold, net, feet } = feetPlan(options.cleanFeet, lookahead, meta.fps, source, target);
  await configureOrt({ numThreads: options.numThreads, wasmPaths: options.wasmPaths });
  const codec = new FrameCodec(bundle, source, target);
  const reference = referenceOffsets(source, target, meta.rootNormalisation); // used by a self-referenced graph only
  const eng = engine === 'step' ? await stepEngine(bundle, net, reference)
    : await windowEngine(bundle, net, reference, options.numThreads, options.wasmPaths);
  return wrap(engine, net + hold, engine === 'step' ? 1 + meta.padRight - net : meta.padLeft + meta.padRight + 1, {
    encode: (f) => codec.encode(f),
    decode: (y, i) => codec.decode(y, i),
    reset: () => codec.reset(),
  }, eng, feet);
}

/**
 * How a stream with `lookahead` frames of latency splits it with the online foot clean-up: `hold` frames held
 * by the clean-up (default min(lookahead, its useful hold); more than the lookahead adds latency), `net` the
 * network's (or the copy's) lookahead, and the filter (null without the clean-up).
 */
function feetPlan(cleanFeet: boolean | OnlineCleanFeetOptions | undefined, lookahead: number, fps: number, source: Skeleton, target: Skeleton):
  { hold: number; net: number; feet: OnlineCleanFeet | null } {
  if (!cleanFeet) return { hold: 0, net: lookahead, feet: null };
  const options: OnlineCleanFeetOptions = cleanFeet === true ? {} : { ...cleanFeet };
  const hold = options.holdFrames ?? Math.min(lookahead, onlineCleanFeetUsefulHold(fps, options));
  if (!Number.isInteger(hold) || hold < 0) throw new RangeError(`stream: cleanFeet.holdFrames must be an integer >= 0, got ${hold}`);
  delete options.holdFrames;
  const net = Math.max(0, lookahead - hold);
  return { hold, net, feet: createOnlineCleanFeet({ source, target, fps, hold, lead: net, options }) };
}

interface Codec {
  encode(frame: StreamFrame): Float32Array;
  decode(y: Float32Array, index: number): StreamOutputFrame;
  reset(): void;
}

function wrap(engine: StreamEngine | 'copy', latency: number, perPush: number, codec: Codec, eng: Engine, feet: OnlineCleanFeet | null): StreamRetargeter {
  const serial = queue();
  let n = 0; // frames pushed
  let next = 0; // next output frame
  let flushed = false;
  let disposed = false;
  const alive = (): void => {
    if (disposed) throw new Error('stream: this stream retargeter has been disposed');
  };
  return {
    latencyFrames: latency,
    engine,
    backend: 'wasm',
    networkFramesPerPush: perPush,
    push(frame) {
      checkFrame(frame, n);
      const copy: StreamFrame = { rotations: Float32Array.from(frame.rotations), root: Float32Array.from(frame.root) };
      return serial(async () => {
        alive();
        if (flushed) throw new Error('stream: push after flush; call reset() to start a new clip');
        const m = n++; // counted when it runs: pushes not awaited are queued in call order
        const y = await eng.push(codec.encode(copy), m);
        const out = y ? codec.decode(y, next++) : null;
        return feet ? feet.push(copy, out) : out;
      });
    },
    flush() {
      return serial(async () => {
        alive();
        if (flushed || n === 0) return [];
        flushed = true;
        const ys = await eng.flush(n, next);
        const outs = ys.map((y) => codec.decode(y, next++));
        return feet ? feet.flush(outs) : outs;
      });
    },
    reset() {
      return serial(async () => {
        alive();
        eng.reset();
        codec.reset();
        feet?.reset();
        n = 0;
        next = 0;
        flushed = false;
      });
    },
    dispose() {
      return serial(async () => {
        if (disposed) return;
        disposed = true;
        await eng.release();
      });
    },
  };
}

/** Options of {@link createCopyStream}. */
export interface CopyStreamOptions {
  source: Skeleton;
  target: Skeleton;
  /** Frames per second of the frames pushed (the clean-up's durations; default 30). */
  fps?: number;
  /** Frames of latency the caller accepts (default 0); used with `cleanFeet` only (the copy itself needs none). */
  lookahead?: number;
  /** The online foot clean-up, as {@link StreamRetargeterOptions.cleanFeet}: the latency is then the lookahead (or the hold where larger). */
  cleanFeet?: boolean | OnlineCleanFeetOptions;
}

/**
 * The classical copy (`copyRetarget`) as a stream: latency 0 (with `cleanFeet`, the lookahead), no
 * network; the root is scaled about the first frame's horizontal position, as the batch copy does.
 * @throws RangeError for a lookahead that is not an integer >= 0
 */
export function createCopyStream(options: CopyStreamOptions): StreamRetargeter {
  const { source, target } = options;
  const lookahead = options.lookahead ?? 0;
  if (!Number.isInteger(lookahead) || lookahead < 0) throw new RangeError(`createCopyStream: lookahead must be an integer >= 0, got ${lookahead}`);
  const { hold, net, feet } = feetPlan(options.cleanFeet, lookahead, options.fps ?? 30, source, target);
  let first: Float32Array | null = null;
  const codec: Codec = {
    encode: (f) => {
      first ??= Float32Array.from(f.root);
      const out = new Float32Array(FEATURE_JOINTS * 4 + 3);
      out.set(f.rotations);
      out.set(f.root, FEATURE_JOINTS * 4);
      return out;
    },
    decode: (y, index) => {
      // copyRetarget on a two-frame clip (the first frame, this one): the same arithmetic as on the whole clip
      const rot = new Float32Array(2 * FEATURE_JOINTS * 4);
      rot.set(y.subarray(0, FEATURE_JOINTS * 4), FEATURE_JOINTS * 4);
      const root = new Float32Array(6);
      root.set(first!, 0);
      root.set(y.subarray(FEATURE_JOINTS * 4), 3);
      const m = copyRetarget({ skeleton: source, fps: 30, frameCount: 2, rotations: rot, rootPositions: root }, target);
      return { rotations: m.rotations.slice(FEATURE_JOINTS * 4), root: m.rootPositions.slice(3), index };
    },
    reset: () => { first = null; },
  };
  // With the clean-up, the copy is delayed by the lookahead it does not hold, so the clean-up sees that much of
  // the source's future (its floor and contacts), as behind a network.
  const delay = feet ? net : 0;
  const ring: Float32Array[] = new Array(delay + 1);
  const eng: Engine = {
    push: async (x, m) => {
      ring[m % (delay + 1)] = x;
      return m >= delay ? ring[(m - delay) % (delay + 1)] : null;
    },
    flush: async (T, from) => {
      const out: Float32Array[] = [];
      for (let f = Math.max(0, from); f < T; f++) out.push(ring[f % (delay + 1)]);
      return out;
    },
    reset: () => undefined,
    release: async () => undefined,
  };
  return wrap('copy', delay + hold, 0, codec, eng, feet);
}
