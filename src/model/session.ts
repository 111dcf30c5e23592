/**
 * onnxruntime-web sessions with execution-provider fallback.
 *
 * Providers are tried in preference order (default `['webgpu', 'wasm']`). WebGPU is tried only when
 * `navigator.gpu` exists and yields an adapter; when it is unavailable or session creation fails, the next
 * provider is tried. Because onnxruntime-web's WebGPU Conv kernels have known miscomputations on some
 * graphs (docs/ARCHITECTURE.md, "Browsers the page is tested in"), a WebGPU session is by default checked against a WASM
 * session on a small deterministic probe window and discarded in favour of WASM when they disagree.
 *
 * onnxruntime-web is imported lazily (the first session), so importing the library stays light. Under Node
 * its `node` export runs the WASM provider. `ort.env.wasm.numThreads` and `ort.env.wasm.wasmPaths` are
 * process-wide and only take effect before the first session is created.
 */
import type * as OrtModule from 'onnxruntime-web';

/** An execution provider this library knows how to use. */
export type Backend = 'webgpu' | 'wasm';

/** Options for {@link createSession}. */
export interface SessionOptions {
  /** Providers in preference order; default `['webgpu', 'wasm']`. */
  executionProviders?: Backend[];
  /**
   * WASM threads (`ort.env.wasm.numThreads`), applied before the first session only. Default: 1 under Node;
   * in the browser `crossOriginIsolated ? min(4, hardwareConcurrency) : 1` (threads need COOP/COEP).
   */
  numThreads?: number;
  /** `ort.env.wasm.wasmPaths`: where the page serves the ort-wasm files (a URL prefix or a file map). */
  wasmPaths?: string | Record<string, string>;
  /** Graph input name (default: the session's first input). */
  inputName?: string;
  /** Graph output name (default: the session's first output). */
  outputName?: string;
  /**
   * Check a WebGPU session against WASM on a probe input before using it (only when 'wasm' is also among the
   * providers and a probe shape is given). Default true.
   */
  verifyWebGpu?: boolean;
  /** Probe input shape `[1, L, C]` for the WebGPU check (for the TDCN: `[1, 2 * pad + 8, 223]`). */
  probeDims?: readonly [number, number, number];
  /** The graph's other inputs for the probe run (a self-referenced graph's `s_ref`). */
  probeExtra?: ExtraInputs;
  /** Allowed max abs difference on the probe, relative to max(1, max|y_wasm|). Default 1e-3. */
  verifyTolerance?: number;
}

/** One provider that was tried and not used, and why. */
export interface BackendAttempt {
  provider: Backend;
  reason: string;
}

/** Inputs of a graph besides the main one, by name (a self-referenced graph's `s_ref` `[N, 66]`). */
export type ExtraInputs = Readonly<Record<string, { data: Float32Array; dims: readonly number[] }>>;

/** Output of one run: data `[N, T, C]` row-major and its dims. */
export interface RunOutput {
  data: Float32Array;
  dims: number[];
}

/** A model session independent of the onnxruntime API: float32 `[N, L, C_in]` in, `[N, T, C_out]` out. */
export interface ModelSession {
  /** The provider that runs this session. */
  readonly backend: Backend;
  /** Providers tried before this one, with the reason each was not used. */
  readonly fallbacks: BackendAttempt[];
  readonly inputName: string;
  /** Every input the graph takes (the main one and, for a self-referenced graph, `s_ref`). */
  readonly inputNames?: readonly string[];
  readonly outputName: string;
  /**
   * Run the graph on one input. Calls are serialised (one run at a time per session).
   * @param input `[N, L, C_in]` float32, row-major.
   * @param dims `[N, L, C_in]`.
   * @param extra the graph's other inputs, by name.
   */
  run(input: Float32Array, dims: readonly number[], extra?: ExtraInputs): Promise<RunOutput>;
  /** Free the session. */
  release(): Promise<void>;
}

/** Thrown when no requested provider could create a session; `attempts` lists each provider's failure. */
export class BackendError extends Error {
  readonly attempts: BackendAttempt[];
  constructor(attempts: BackendAttempt[]) {
    super(
      'could not create an onnxruntime-web session with ' +
        (attempts.map((a) => `'${a.provider}' (${a.reason})`).join('; ') || 'no execution providers') +
        (attempts.some((a) => a.provider === 'wasm') ? '' : ". Add 'wasm' to executionProviders to fall back to WebAssembly."),
    );
    this.name = 'BackendError';
    this.attempts = attempts;
  }
}

type Ort = typeof OrtModule;
let ortPromise: Promise<Ort> | null = null;
let ortConfigured = false;

/** The onnxruntime-web module, imported once on first use (unless {@link useOrt} gave one). */
export function loadOrt(): Promise<Ort> {
  ortPromise ??= import('onnxruntime-web');
  return ortPromise;
}

/**
 * Use this onnxruntime-web module for every session instead of importing `onnxruntime-web` (whose runtime
 * is the WebGPU-capable JSEP build, 29.5 MB): e.g. `await import('onnxruntime-web/wasm')`, the WASM-only
 * build (14.8 MB of runtime), where WebGPU will not be used. Takes effect only before the first session (or
 * `loadOrt`/`configureOrt` call); returns false, changing nothing, once a module is in use.
 */
export function useOrt(ort: Ort): boolean {
  if (ortPromise) return false;
  ortPromise = Promise.resolve(ort);
  return true;
}

function isNode(): boolean {
  return typeof process !== 'undefined' && typeof process.versions?.node === 'string';
}

/** Default WASM thread count: 1 under Node; in a browser `crossOriginIsolated ? min(4, cores) : 1`. */
export function defaultNumThreads(): number {
  if (isNode()) return 1;
  const g = globalThis as { crossOriginIsolated?: boolean; navigator?: { hardwareConcurrency?: number } };
  if (!g.crossOriginIsolated) return 1;
  return Math.max(1, Math.min(4, g.navigator?.hardwareConcurrency ?? 1));
}

/**
 * Set `ort.env.wasm` options. Only the first call before the first session takes effect (onnxruntime
 * initialises WASM once per page/process); later calls return false and change nothing.
 */
export async function configureOrt(options: { numThreads?: number; wasmPaths?: string | Record<string, string> } = {}): Promise<boolean> {
  const ort = await loadOrt();
  if (ortConfigured) return false;
  ortConfigured = true;
  const n = options.numThreads ?? defaultNumThreads();
  if (!Number.isInteger(n) || n < 1) throw new Error(`numThreads must be a positive integer, got ${n}`);
  ort.env.wasm.numThreads = n;
  if (options.wasmPaths !== undefined) ort.env.wasm.wasmPaths = options.wasmPaths as never;
  return true;
}

/** Whether WebGPU can be tried here: `navigator.gpu` exists and yields an adapter. */
export async function webGpuAvailability(): Promise<{ ok: true } | { ok: false; reason: string }> {
  const nav = (globalThis as { navigator?: { gpu?: { requestAdapter(): Promise<unknown> } } }).navigator;
  if (!nav?.gpu) return { ok: false, reason: 'navigator.gpu is not available' };
  try {
    const adapter = await nav.gpu.requestAdapter();
    if (!adapter) return { ok: false, reason: 'navigator.gpu.requestAdapter() returned no adapter' };
  } catch (e) {
    return { ok: false, reason: `navigator.gpu.requestAdapter() failed: ${(e as Error).message}` };
  }
  return { ok: true };
}

function message(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

/** Dependencies of {@link chooseSession}; injectable for tests. @internal */
export interface ChooseDeps {
  /** Whether a provider can be tried at all. */
  available(provider: Backend): Promise<{ ok: true } | { ok: false; reason: string }>;
  /** Create a session on one provider (may throw). */
  create(provider: Backend, fallbacks: BackendAttempt[]): Promise<ModelSession>;
}

/** Deterministic probe input of shape `dims` (`[1, L, C]`) for the WebGPU check. */
function probeInput(dims: readonly number[]): Float32Array {
  const n = dims.reduce((a, b) => a * b, 1);
  const x = new Float32Array(n);
  for (let i = 0; i < n; i++) x[i] = Math.sin(0.37 * i) + 0.25 * Math.cos(0.013 * i);
  return x;
}

/**
 * Try providers in order and return the first working session (see the module comment).
 * @internal exported for tests; use {@link createSession}.
 */
export async function chooseSession(
  providers: readonly Backend[],
  deps: ChooseDeps,
  verify?: { dims: readonly number[]; tolerance: number; extra?: ExtraInputs },
): Promise<ModelSession> {
  if (providers.length === 0) throw new BackendError([]);
  const attempts: BackendAttempt[] = [];
  for (let k = 0; k < providers.length; k++) {
    const provider = providers[k];
    if (provider !== 'webgpu' && provider !== 'wasm') {
      throw new Error(`unknown execution provider '${String(provider)}' (use 'webgpu' or 'wasm')`);
    }
    const avail = await deps.available(provider);
    if (!avail.ok) {
      attempts.push({ provider, reason: avail.reason });
      continue;
    }
    let session: ModelSession;
    try {
      session = await deps.create(provider, attempts.slice());
    } catch (e) {
      attempts.push({ provider, reason: `session creation failed: ${message(e)}` });
      continue;
    }
    if (provider === 'webgpu' && verify && providers.slice(k + 1).includes('wasm')) {
      // The reference session exposes this array as its `fallbacks`, so a failed check can be recorded.
      const referenceFallbacks: BackendAttempt[] = attempts.slice();
      let reference: ModelSession | null = null;
      try {
        reference = await deps.create('wasm', referenceFallbacks);
      } catch {
        return session; // no WASM to compare with: keep WebGPU
      }
      const x = probeInput(verify.dims);
      let reason: string | null = null;
      try {
        const b = await reference.run(x, verify.dims, verify.extra);
        try {
          const a = await session.run(x, verify.dims, verify.extra);
          let maxDiff = a.data.length === b.data.length ? 0 : Infinity, maxRef = 1;
          for (let i = 0; i < b.data.length && maxDiff < Infinity; i++) {
            maxDiff = Math.max(maxDiff, Math.abs(a.data[i] - b.data[i]));
            maxRef = Math.max(maxRef, Math.abs(b.data[i]));
          }
          if (!(maxDiff <= verify.tolerance * maxRef)) {
            reason = `WebGPU output differs from WASM on a probe window (max abs diff ${maxDiff.toExponential(2)})`;
          }
        } catch (e) {
          reason = `WebGPU failed on a probe window: ${message(e)}`;
        }
      } catch {
        // The WASM reference itself failed: nothing to compare with, keep WebGPU.
      }
      if (reason) {
        await session.release().catch(() => undefined);
        referenceFallbacks.push({ provider: 'webgpu', reason });
        return reference;
      }
      await reference.release().catch(() => undefined);
    }
    return session;
  }
  throw new BackendError(attempts);
}

/**
 * Create an onnxruntime-web session for a model, choosing the execution provider.
 * @param model the ONNX file's bytes.
 * @param options providers, threads, wasm paths, input/output names, WebGPU check.
 * @returns a {@link ModelSession}; `backend` says which provider runs it, `fallbacks` why others were skipped.
 * @throws BackendError when no requested provider works (e.g. `['webgpu']` alone where WebGPU is missing:
 *   there is no silent fallback to a provider that was not requested).
 */
export async function createSession(model: Uint8Array, options: SessionOptions = {}): Promise<ModelSession> {
  const ort = await loadOrt();
  await configureOrt({ numThreads: options.numThreads, wasmPaths: options.wasmPaths });
  const providers = options.executionProviders ?? ['webgpu', 'wasm'];
  const deps: ChooseDeps = {
    available: async (p) => (p === 'webgpu' ? webGpuAvailability() : { ok: true }),
    create: async (provider, fallbacks) => {
      const session = await ort.InferenceSession.create(model, {
        executionProviders: [provider],
        graphOptimizationLevel: 'all',
      });
      try {
        return wrapSession(ort, session, provider, fallbacks, options);
      } catch (e) {
        await session.release().catch(() => undefined);
        throw e;
      }
    },
  };
  const verify = options.verifyWebGpu !== false && options.probeDims
    ? { dims: options.probeDims, tolerance: options.verifyTolerance ?? 1e-3, extra: options.probeExtra }
    : undefined;
  return chooseSession(providers, deps, verify);
}

function wrapSession(
  ort: Ort, session: OrtModule.InferenceSession, backend: Backend, fallbacks: BackendAttempt[], options: SessionOptions,
): ModelSession {
  const inputName = options.inputName ?? session.inputNames[0];
  const outputName = options.outputName ?? session.outputNames[0];
  if (!session.inputNames.includes(inputName)) {
    throw new Error(`the ONNX graph has no input "${inputName}" (inputs: ${session.inputNames.join(', ')})`);
  }
  if (!session.outputNames.includes(outputName)) {
    throw new Error(`the ONNX graph has no output "${outputName}" (outputs: ${session.outputNames.join(', ')})`);
  }
  let queue: Promise<unknown> = Promise.resolve();
  let released = false;
  const runOnce = async (input: Float32Array, dims: readonly number[], extra?: ExtraInputs): Promise<RunOutput> => {
    if (released) throw new Error('the session has been released');
    const tensor = new ort.Tensor('float32', input, dims);
    const feeds: Record<string, InstanceType<Ort['Tensor']>> = { [inputName]: tensor };
    for (const [name, v] of Object.entries(extra ?? {})) feeds[name] = new ort.Tensor('float32', v.data, v.dims);
    try {
      // A failed run reaches the caller as an exception carrying the same text; onnxruntime's own log line
      // would be a second, raw copy on the console (stderr under Node): log fatal errors only.
      const result = await session.run(feeds, { logSeverityLevel: 4 });
      const y = result[outputName];
      let data: Float32Array;
      if (y.location === 'cpu' || y.location === 'cpu-pinned') data = y.data as Float32Array;
      else data = (await y.getData(true)) as Float32Array;
      for (const name of Object.keys(result)) if (name !== outputName) result[name].dispose();
      return { data, dims: [...y.dims] };
    } finally {
      for (const t of Object.values(feeds)) t.dispose();
    }
  };
  return {
    backend,
    fallbacks,
    inputName,
    inputNames: [...session.inputNames],
    outputName,
    run(input, dims, extra) {
      const p = queue.then(() => runOnce(input, dims, extra));
      queue = p.catch(() => undefined);
      return p;
    },
    async release() {
      if (released) return;
      released = true;
      await queue;
      await session.release();
    },
  };
}
