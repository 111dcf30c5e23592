/**
 * The page's live mode (README, "Live mode"): frames go through the library's stream retargeter in the
 * inference worker one at a time, and the retargeted character follows `latencyFrames` behind.
 *
 * Two inputs:
 *  - the loaded source clip, played as a stream at its own frame rate (resampled to the model's 30 fps for the
 *    network, as the batch path does); at its end the last frames are flushed and it starts again;
 *  - a WebSocket feed (the URL field): the first message is a BVH header (`HIERARCHY ... MOTION`, `Frames:` may
 *    be 0, up to `Frame Time:`), every later message one frame line (several lines in one message are read in
 *    order). `tdcn-retarget stream --serve PORT` serves one.
 *
 * A bad frame line is named on the page (its frame number, 0-based since the header, and what is wrong) and the
 * last good pose is pushed in its place, as the CLI does; a feed with no frame for {@link stallMs} or a socket
 * that closes is named too, with the last frame it sent. The last good pose stays on screen in every case, and
 * nothing loaded (source, target, results) is touched: leaving live mode shows them again.
 *
 * Shown: the latency in frames and ms, and the per-frame time (the push in the worker: features, the step
 * graph, decoding; median and 99th percentile over the last {@link STATS_WINDOW} frames) with the round trip
 * from the page (send to answer).
 */
import { isFeedHeaderEnd, motionPositions, openBvhFeed, resampleMotion, type BvhFeed, type Motion, type Skeleton } from '../../src/index.js';
import type { PackedStreamFrame } from './protocol.js';
import type { RetargetClient, StreamHandle, WorkerInfo } from './retarget-client.js';

/** Frames the statistics are taken over. */
export const STATS_WINDOW = 1000;

export interface LiveElements {
  toggle: HTMLInputElement;
  lookahead: HTMLInputElement;
  lookaheadValue: HTMLOutputElement;
  url: HTMLInputElement;
  connect: HTMLButtonElement;
  info: HTMLElement;
  message: HTMLElement;
}

/** What the live mode draws with (main.ts's viewer), and what it reads from the page. */
export interface LiveHost {
  client: RetargetClient;
  /** The loaded model (null while it loads or when it failed). */
  model(): WorkerInfo | null;
  method(): 'tdcn' | 'copy';
  /** The online foot clean-up on the stream (the page's "Clean feet"). */
  cleanFeet(): boolean;
  /** The target's canonical skeleton (the proportions applied). */
  target(): Skeleton | null;
  /** The loaded source, canonical. */
  clip(): Motion | null;
  /** Live drawing starts: source and target skeletons (canonical). */
  begin(source: Skeleton, target: Skeleton): void;
  /** World positions `[J * 3]` (cm) of the newest source frame, and of the newest retargeted frame. */
  showSource(positions: Float32Array): void;
  showRetargeted(positions: Float32Array): void;
  /** Live drawing ends: the loaded clip and its results back on screen. */
  end(): void;
}

/** What the test hooks and the bench read (window.__tdcn.live()). */
export interface LiveReport {
  on: boolean;
  input: 'clip' | 'websocket' | null;
  method: 'tdcn' | 'copy';
  cleanFeet: boolean;
  lookahead: number;
  latencyFrames: number | null;
  latencyMs: number | null;
  engine: string | null;
  framesIn: number;
  framesOut: number;
  /** The input frame the retargeted pose on screen belongs to (-1: none yet). */
  shownIndex: number;
  /**
   * For the newest push answered with a frame: input frames pushed by then minus 1 minus the frame's index,
   * i.e. the latency the stream really had (null before). What is on screen may trail further on a slow page.
   */
  lagFrames: number | null;
  medianMs: number | null;
  p99Ms: number | null;
  roundTripMedianMs: number | null;
  samples: number;
  message: string;
  /** World positions of the retargeted pose on screen `[22 * 3]` (cm). */
  retargeted: number[];
}

function quantile(sorted: number[], q: number): number {
  const i = Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1));
  return sorted[i];
}

const fmt = (ms: number): string => (ms < 10 ? ms.toFixed(2) : ms.toFixed(0));

export class LiveMode {
  private on = false;
  private input: 'clip' | 'websocket' | null = null;
  private stream: StreamHandle | null = null;
  private latency: number | null = null;
  private cleanFeetOn = false;
  private engine: string | null = null;
  private fps = 30;
  private sourceSkel: Skeleton | null = null;
  private targetSkel: Skeleton | null = null;
  private framesIn = 0;
  private framesOut = 0;
  private shownIndex = -1;
  private answered = 0;
  private lag: number | null = null;
  private shown: Float32Array = new Float32Array(0);
  private pushMs: number[] = [];
  private roundTrip: number[] = [];
  private sentAt: number[] = [];
  private lines: string[] = [];
  private renderTimer: ReturnType<typeof setTimeout> | null = null;
  // clip input
  private clipMotion: Motion | null = null;
  private clipFrame = 0;
  private tick: ReturnType<typeof setTimeout> | null = null;
  private clipStart = 0;
  private clipTicks = 0;
  private flushed: PackedStreamFrame[] = [];
  private flushArrived = false;
  private draining = false;
  // websocket input
  private socket: WebSocket | null = null;
  private feed: BvhFeed | null = null;
  private lastGood: { rotations: Float32Array; root: Float32Array } | null = null;
  private lastFrameAt = 0;
  /** Frame lines read since the header (what the messages number, 0-based, as the CLI does). */
  private feedLines = 0;
  private watchdog: ReturnType<typeof setInterval> | null = null;
  private stalled = false;
  /** No frame for this long: the feed is named as stopped (1 s, or 10 frame times for a slow feed). */
  stallMs = 1000;

  constructor(private readonly el: LiveElements, private readonly host: LiveHost) {
    el.toggle.addEventListener('change', () => { if (el.toggle.checked) this.startClip(); else this.stop(); });
    el.lookahead.addEventListener('input', () => this.renderLookahead());
    el.lookahead.addEventListener('change', () => this.restart());
    el.connect.addEventListener('click', () => { if (this.socket) this.disconnect('disconnected'); else this.connect(el.url.value.trim()); });
    el.url.addEventListener('keydown', (e) => { if (e.key === 'Enter' && !this.socket) this.connect(el.url.value.trim()); });
    this.modelChanged();
  }

  get active(): boolean { return this.on; }

  /** The model or method changed: the lookahead's range (0..padRight; 0 for the copy and a causal model). */
  modelChanged(): void {
    const info = this.host.model();
    const max = this.host.method() === 'copy' ? 0 : info?.padRight ?? 0;
    const el = this.el.lookahead;
    const wasMax = Number(el.value) >= Number(el.max);
    el.max = String(max);
    if (wasMax || Number(el.value) > max) el.value = String(max);
    el.disabled = max === 0;
    el.title = this.host.method() === 'copy' ? 'The copy has no latency'
      : info?.causal ? 'A causal model sees no future: lookahead 0'
        : `Frames of future the network waits for (0 to the model's ${max}); less is sooner but approximate`;
    this.renderLookahead();
    this.render();
  }

  /** Stop live mode (another source, target or model): the page's own view comes back. */
  stop(): void {
    if (!this.on) return;
    this.on = false;
    this.el.toggle.checked = false;
    this.stopClip();
    if (this.socket) this.closeSocket();
    this.stream?.stop();
    this.stream = null;
    this.input = null;
    this.lines = [];
    this.host.end();
    this.render();
  }

  report(): LiveReport {
    const s = this.stats();
    return {
      on: this.on, input: this.input, method: this.host.method(), cleanFeet: this.cleanFeetOn, lookahead: Number(this.el.lookahead.value),
      latencyFrames: this.latency, latencyMs: this.latency === null ? null : (this.latency / this.fps) * 1000, engine: this.engine,
      framesIn: this.framesIn, framesOut: this.framesOut, shownIndex: this.shownIndex, lagFrames: this.lag,
      medianMs: s?.median ?? null, p99Ms: s?.p99 ?? null, roundTripMedianMs: s?.rt ?? null, samples: this.pushMs.length,
      message: this.el.message.hidden ? '' : this.el.message.textContent ?? '', retargeted: Array.from(this.shown),
    };
  }

  // ------------------------------------------------------------------------------------ streaming

  /** A new stream in the worker for `source` at `fps`; frames pushed before it is ready wait there. */
  private begin(input: 'clip' | 'websocket', source: Skeleton, fps: number): boolean {
    const target = this.host.target();
    if (!target) { this.say('Live: no target yet'); return false; }
    const method = this.host.method();
    if (method === 'tdcn' && !this.host.model()) { this.say('Live: the model is not loaded yet; try again in a moment, or use the copy'); return false; }
    this.stream?.stop();
    this.cleanFeetOn = this.host.cleanFeet();
    this.on = true;
    this.el.toggle.checked = true;
    this.input = input;
    this.fps = fps;
    this.sourceSkel = source;
    this.targetSkel = target;
    this.framesIn = this.framesOut = this.answered = 0;
    this.shownIndex = -1;
    this.lag = null;
    this.pushMs = [];
    this.roundTrip = [];
    this.sentAt = [];
    this.latency = this.engine = null;
    this.host.begin(source, target);
    const lookahead = method === 'copy' ? 0 : Math.min(Number(this.el.lookahead.value), this.host.model()?.padRight ?? 0);
    const stream = this.host.client.startStream({ method, source, target, lookahead, fps, cleanFeet: this.host.cleanFeet() }, {
      onFrames: (frames, ms) => this.onFrames(frames, ms),
      onFlushed: (frames) => { this.flushed.push(...frames); this.flushArrived = true; },
      onError: (m) => this.say(`Live: the stream failed: ${m}`),
    });
    this.stream = stream;
    stream.ready.then((r) => {
      if (this.stream !== stream) return;
      this.latency = r.latencyFrames;
      this.engine = r.engine;
      this.render();
    }, (e: unknown) => {
      if (this.stream !== stream) return;
      this.say(`Live: could not start the stream: ${e instanceof Error ? e.message : String(e)}`);
      this.stopClip();
    });
    this.render();
    return true;
  }

  private push(frame: { rotations: Float32Array; root: Float32Array }): void {
    this.sentAt.push(performance.now());
    this.stream!.push(frame.rotations, frame.root);
    this.framesIn++;
    this.host.showSource(this.positions(this.sourceSkel!, frame.rotations, frame.root));
  }

  /** Answers from the worker: the statistics take each one; the newest output frame is drawn. */
  private onFrames(frames: (PackedStreamFrame | null)[], ms: number[]): void {
    const now = performance.now();
    let newest: PackedStreamFrame | null = null;
    for (let i = 0; i < frames.length; i++) {
      const t0 = this.sentAt.shift();
      if (t0 !== undefined) keep(this.roundTrip, now - t0);
      keep(this.pushMs, ms[i]);
      this.answered++;
      const f = frames[i];
      if (f) { this.lag = this.answered - 1 - f.index; this.framesOut++; newest = f; }
    }
    if (newest) { this.framesOut--; this.showOut(newest); }
    this.renderSoon();
  }

  private showOut(f: PackedStreamFrame): void {
    this.framesOut++;
    this.shownIndex = f.index;
    this.shown = this.positions(this.targetSkel!, f.rotations, f.root);
    this.host.showRetargeted(this.shown);
  }

  private positions(skeleton: Skeleton, rotations: Float32Array, root: Float32Array): Float32Array {
    return motionPositions({ skeleton, fps: this.fps, frameCount: 1, rotations, rootPositions: root });
  }

  private stats(): { median: number; p99: number; rt: number | null } | null {
    if (!this.pushMs.length) return null;
    const a = [...this.pushMs].sort((x, y) => x - y);
    const r = [...this.roundTrip].sort((x, y) => x - y);
    return { median: quantile(a, 0.5), p99: quantile(a, 0.99), rt: r.length ? quantile(r, 0.5) : null };
  }

  // ------------------------------------------------------------------------------------ clip input

  private startClip(): void {
    this.closeSocket();
    const clip = this.host.clip();
    if (!clip) { this.el.toggle.checked = false; this.say('Live: no source loaded'); return; }
    const mf = this.host.model()?.fps ?? 30;
    const m = this.host.method() === 'tdcn' && Math.abs(clip.fps / mf - 1) > 1e-3 ? resampleMotion(clip, mf) : clip;
    this.lines = [];
    if (!this.begin('clip', m.skeleton, m.fps)) { this.el.toggle.checked = false; return; }
    this.clipMotion = m;
    this.clipFrame = 0;
    this.flushed = [];
    this.draining = this.flushArrived = false;
    this.clipStart = performance.now();
    this.clipTicks = 0;
    this.schedule();
  }

  /**
   * Frame k is due k frame times after the start. Each timer task pushes every frame due by then: the page's
   * thread may be slow to come back (a software renderer takes a few hundred ms a frame here), and the stream
   * keeps its rate anyway. More than a second behind (a hidden tab), the schedule starts again from now.
   */
  private schedule(): void {
    const dt = 1000 / this.fps;
    this.tick = setTimeout(() => this.clipTick(), Math.max(0, this.clipStart + this.clipTicks * dt - performance.now()));
  }

  private clipTick(): void {
    if (!this.clipMotion || !this.on || this.input !== 'clip') return;
    const dt = 1000 / this.fps;
    let due = Math.floor((performance.now() - this.clipStart) / dt) + 1;
    if (due - this.clipTicks > this.fps) { this.clipStart = performance.now() - this.clipTicks * dt; due = this.clipTicks + 1; }
    while (this.clipTicks < due) { this.clipTicks++; this.clipStep(this.clipMotion); }
    this.schedule();
  }

  /** One frame time of the clip input: push the next frame, or show a flushed one, or start again. */
  private clipStep(m: Motion): void {
    const J = m.skeleton.names.length;
    if (this.clipFrame < m.frameCount) {
      const f = this.clipFrame++;
      this.push({ rotations: m.rotations.subarray(f * J * 4, (f + 1) * J * 4), root: m.rootPositions.subarray(f * 3, f * 3 + 3) });
      if (this.clipFrame === m.frameCount) { this.stream!.flush(); this.draining = true; }
    } else if (this.flushed.length) {
      this.showOut(this.flushed.shift()!); // the clip's last frames, one per frame time
      this.renderSoon();
    } else if (this.draining && this.flushArrived && this.sentAt.length === 0) {
      // the end: again from the first frame, a new clip for the stream
      this.stream!.reset();
      this.clipFrame = 0;
      this.framesIn = this.framesOut = this.answered = 0;
      this.shownIndex = -1;
      this.draining = false;
      this.flushArrived = false;
    }
  }

  private stopClip(): void {
    if (this.tick) clearTimeout(this.tick);
    this.tick = null;
    this.clipMotion = null;
  }

  /** The lookahead or method changed while live: the same input again with a new stream. */
  restart(): void {
    if (!this.on) { this.renderLookahead(); return; }
    if (this.input === 'clip') this.startClip();
    else if (this.feed) this.begin('websocket', this.feed.skeleton, this.feed.fps);
  }

  // ------------------------------------------------------------------------------------ websocket input

  private connect(url: string): void {
    let u: URL;
    try {
      u = new URL(url);
      if (u.protocol !== 'ws:' && u.protocol !== 'wss:') throw new Error('not ws:');
    } catch {
      this.say(`Live: '${url}' is not a WebSocket URL (ws://host:port/)`);
      return;
    }
    this.stopClip();
    this.closeSocket();
    this.lines = [];
    const socket = new WebSocket(u.href);
    this.socket = socket;
    this.feed = null;
    this.feedLines = 0;
    this.lastGood = null;
    this.stalled = false;
    let opened = false;
    this.el.connect.textContent = 'Disconnect';
    this.say(`Live: connecting to ${u.href}…`, true);
    socket.onopen = () => { opened = true; this.say(`Live: connected to ${u.href}; waiting for the BVH header`, true); };
    socket.onmessage = (e: MessageEvent) => {
      if (this.socket !== socket) return;
      if (typeof e.data !== 'string') { this.say('Live: the feed sent a binary message; it must send text (BVH lines)'); return; }
      this.onFeedText(e.data, u.href);
    };
    socket.onclose = (e: CloseEvent) => {
      if (this.socket !== socket) return;
      this.socket = null;
      this.el.connect.textContent = 'Connect';
      this.stopWatchdog();
      if (!opened) { this.say(`Live: could not connect to ${u.href} (is the feed running?)`); return; }
      const last = this.feedLines ? `after frame ${this.feedLines - 1}` : 'before any frame';
      this.say(`Live: the feed closed ${last} (code ${e.code}${e.reason ? `: ${e.reason}` : ''}); the last good pose is kept`);
      if (this.stream && this.feed) this.drainOnClose();
    };
  }

  /** The socket closed: the frames still inside the latency come out (flush), shown at the feed's rate. */
  private drainOnClose(): void {
    this.flushed = [];
    this.flushArrived = false;
    this.stream!.flush();
    const dt = 1000 / this.fps;
    const step = (): void => {
      if (!this.on || this.input !== 'websocket' || this.socket) return;
      if (this.flushed.length) { this.showOut(this.flushed.shift()!); this.renderSoon(); }
      if (!this.flushArrived || this.flushed.length) this.tick = setTimeout(step, dt);
    };
    this.tick = setTimeout(step, dt);
  }

  private onFeedText(text: string, url: string): void {
    let lines = text.split(/\r?\n/);
    if (!this.feed) {
      const end = lines.findIndex(isFeedHeaderEnd);
      if (end < 0) {
        this.say(`Live: the feed's first message is not a BVH header (no "Frame Time:" line): '${text.slice(0, 60)}'`);
        this.disconnect(null);
        return;
      }
      try {
        this.feed = openBvhFeed(lines.slice(0, end + 1).join('\n'), { fileName: url });
      } catch (e) {
        this.say(`Live: the feed's header is not a BVH hierarchy: ${e instanceof Error ? e.message : String(e)}`);
        this.disconnect(null);
        return;
      }
      const mf = this.host.model()?.fps ?? 30;
      if (this.host.method() === 'tdcn' && Math.abs(this.feed.fps / mf - 1) > 1e-3) {
        this.say(`Live: the feed is at ${+this.feed.fps.toPrecision(6)} fps; the network streams at the model's ${mf} fps only (use the copy, or resample the feed)`);
        this.disconnect(null);
        return;
      }
      if (!this.begin('websocket', this.feed.skeleton, this.feed.fps)) { this.disconnect(null); return; }
      this.say(`Live: reading ${url} (${this.feed.channelCount} values a frame, ${+this.feed.fps.toPrecision(6)} fps)`, true);
      this.stallMs = Math.max(1000, 10_000 / this.feed.fps);
      this.lastFrameAt = performance.now();
      this.startWatchdog();
      lines = lines.slice(end + 1);
    }
    for (const line of lines) {
      if (line.trim() === '') continue;
      const n = this.feedLines++;
      const v = this.feed.frame(line);
      this.lastFrameAt = performance.now();
      if (this.stalled) { this.stalled = false; this.say(`Live: the feed resumed at frame ${n}`); }
      if (typeof v === 'string') {
        this.say(`Live: frame ${n} is bad: ${v}; ${this.lastGood ? 'the last good pose is kept' : 'skipped (no good frame yet)'}`);
        if (!this.lastGood) continue;
        this.push(this.lastGood);
      } else {
        this.lastGood = { rotations: Float32Array.from(v.rotations), root: Float32Array.from(v.root) };
        this.push(v);
      }
    }
  }

  private startWatchdog(): void {
    this.stopWatchdog();
    this.watchdog = setInterval(() => {
      const idle = performance.now() - this.lastFrameAt;
      if (!this.stalled && idle > this.stallMs) {
        this.stalled = true;
        const last = this.feedLines ? `after frame ${this.feedLines - 1}` : 'before any frame';
        this.say(`Live: the feed stopped: no frame for ${(idle / 1000).toFixed(1)} s ${last}; the last good pose is kept`);
      }
    }, 200);
  }

  private stopWatchdog(): void {
    if (this.watchdog) clearInterval(this.watchdog);
    this.watchdog = null;
  }

  /** Close the socket on purpose; `why` is said (null: the caller already said why). The pose stays. */
  private disconnect(why: string | null): void {
    this.closeSocket();
    if (why) this.say(`Live: ${why}; the last good pose is kept`);
  }

  private closeSocket(): void {
    const s = this.socket;
    this.socket = null;
    this.stopWatchdog();
    this.el.connect.textContent = 'Connect';
    if (s) { s.onclose = s.onmessage = s.onopen = null; s.close(1000, 'the page disconnected'); }
  }

  // ------------------------------------------------------------------------------------ display

  /** A line in the live message box (the last three stay); `note`: news, not a problem. */
  private say(line: string, note = false): void {
    if (note) this.lines = this.lines.filter((l) => !l.startsWith('Live: connect'));
    this.lines.push(line);
    this.lines = this.lines.slice(-3);
    this.el.message.hidden = false;
    this.el.message.textContent = this.lines.join('\n');
    this.el.message.dataset.kind = note && this.lines.length === 1 ? 'note' : 'problem';
  }

  private renderLookahead(): void {
    const L = Number(this.el.lookahead.value);
    this.el.lookaheadValue.textContent = `${L} (${Math.round((L / 30) * 1000)} ms)`;
  }

  private renderSoon(): void {
    if (this.renderTimer) return;
    this.renderTimer = setTimeout(() => { this.renderTimer = null; this.render(); }, 250);
  }

  private render(): void {
    if (!this.on) {
      this.el.info.textContent = 'Off: plays the loaded clip, or a WebSocket feed, frame by frame';
      if (!this.lines.length) this.el.message.hidden = true;
      return;
    }
    const parts: string[] = [this.input === 'websocket' ? 'WebSocket feed' : 'the loaded clip'];
    if (this.latency !== null) parts.push(`latency ${this.latency} frames (${Math.round((this.latency / this.fps) * 1000)} ms)${this.engine ? `, ${this.engine}` : ''}${this.cleanFeetOn ? ', feet cleaned online' : ''}`);
    else parts.push('starting…');
    const s = this.stats();
    if (s) {
      parts.push(`per frame ${fmt(s.median)} ms median, ${fmt(s.p99)} ms p99 (last ${this.pushMs.length})`);
      if (s.rt !== null) parts.push(`round trip ${fmt(s.rt)} ms`);
    }
    parts.push(`frame ${this.framesIn} in, ${this.shownIndex >= 0 ? `showing ${this.shownIndex}` : 'none out yet'}`);
    this.el.info.textContent = parts.join(' · ');
  }
}

function keep(a: number[], v: number): void {
  a.push(v);
  if (a.length > STATS_WINDOW) a.shift();
}
