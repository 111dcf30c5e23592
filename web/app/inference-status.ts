/**
 * Shows the inference backend (WebGPU or WASM), the last inference time and a progress bar for the
 * model's download and the running request (saying so while the copy stands in for the network's result), and mirrors the backend into `document.body.dataset.backend`.
 *
 * ```ts
 * const status = new InferenceStatus({ backend: el('#backend'), time: el('#infer-time'), progress: el('#progress') });
 * status.loadingModel('loading model…'); status.loadProgress(5e6, 15e6); status.showingCopy(true);
 * status.running(); status.progress(3, 10); status.done('wasm', 42.5, 600);
 * ```
 */
export type Backend = 'webgpu' | 'wasm';

export interface InferenceStatusElements {
  /** Badge showing the backend. */
  backend: HTMLElement;
  /** Text with the inference time or the current activity. */
  time: HTMLElement;
  /** A `<progress>` element, hidden when idle. */
  progress: HTMLProgressElement;
}

const LABEL: Record<Backend, string> = { webgpu: 'WebGPU', wasm: 'WASM' };

/** What the status line is saying while no result is there: loading the model, or running a request. */
type Activity =
  | { kind: 'loading'; label: string; loaded?: number; total?: number }
  | { kind: 'running'; done?: number; total?: number };

export class InferenceStatus {
  private activity: Activity | null = null;
  /** The copy is on screen in place of the network's result (see {@link showingCopy}). */
  private standIn = false;

  constructor(private readonly el: InferenceStatusElements) {
    el.progress.hidden = true;
  }

  /** The model is being loaded or the session created. */
  loadingModel(label: string): void {
    this.el.backend.textContent = '…';
    this.activity = { kind: 'loading', label };
    this.render();
  }

  /** How much of the runtime has arrived while the model loads (`total` 0: unknown). */
  loadProgress(loaded: number, total: number): void {
    if (this.activity?.kind !== 'loading') return;
    this.activity = { ...this.activity, loaded, total };
    this.render();
  }

  /**
   * Whether the copy is on screen while the network's result is being made (the status line says so:
   * "Showing the copy while the network loads (n %)", "... runs (done/total)").
   */
  showingCopy(on: boolean): void {
    if (this.standIn === on) return;
    this.standIn = on;
    this.render();
  }

  setBackend(backend: Backend): void {
    this.el.backend.textContent = LABEL[backend];
    this.el.backend.dataset.backend = backend;
    this.el.backend.title = backend === 'webgpu'
      ? 'onnxruntime-web, WebGPU execution provider'
      : 'onnxruntime-web, WASM execution provider';
    document.body.dataset.backend = backend;
  }

  /** A request started; the bar shows indeterminate progress until the first `progress` call. */
  running(): void {
    this.activity = { kind: 'running' };
    this.render();
  }

  progress(done: number, total: number): void {
    this.activity = { kind: 'running', done, total };
    this.render();
  }

  done(backend: Backend, ms: number, frames: number): void {
    this.setBackend(backend);
    this.activity = null;
    this.el.progress.hidden = true;
    this.el.time.textContent = `${formatMs(ms)} · ${frames} frames`;
    this.el.time.title = `Inference time of the last run (${backend}), worker side`;
  }

  /** No model: only the copy method runs. */
  noModel(): void {
    this.el.backend.textContent = 'no model';
    delete this.el.backend.dataset.backend;
    this.el.backend.title = 'The model bundle could not be loaded';
    this.idle('copy only');
  }

  /** Idle with a note (model missing, copy method...). */
  idle(note: string): void {
    this.activity = null;
    this.el.progress.hidden = true;
    this.el.time.textContent = note;
  }

  private render(): void {
    const a = this.activity;
    if (!a) return;
    const { progress, time } = this.el;
    if (a.kind === 'loading') {
      const pct = a.loaded !== undefined && a.total ? Math.min(99, Math.floor((100 * a.loaded) / a.total)) : undefined;
      const amount = pct !== undefined ? ` (${pct} %)` : a.loaded !== undefined ? ` (${(a.loaded / 1e6).toFixed(1)} MB)` : '';
      time.textContent = this.standIn ? `Showing the copy while the network loads${amount}` : `${a.label}${amount}`;
      time.title = 'Downloading the onnxruntime WASM runtime and the model';
      progress.hidden = pct === undefined;
      if (pct !== undefined) { progress.max = 100; progress.value = pct; }
      return;
    }
    progress.hidden = false;
    if (a.done === undefined || a.total === undefined) {
      progress.removeAttribute('value');
      time.textContent = this.standIn ? 'Showing the copy while the network runs' : 'retargeting…';
    } else {
      progress.max = Math.max(a.total, 1);
      progress.value = a.done;
      time.textContent = this.standIn ? `Showing the copy while the network runs (${a.done}/${a.total})` : `retargeting… ${a.done}/${a.total}`;
    }
  }
}

function formatMs(ms: number): string {
  return ms >= 1000 ? `${(ms / 1000).toFixed(2)} s` : `${ms.toFixed(ms < 10 ? 1 : 0)} ms`;
}
