/**
 * `tdcn-retarget stream --target T [--model default|DIR] [--lookahead N] [--method tdcn|copy] [--clean-feet] [--units U] [--quiet]`:
 * a BVH on standard input, read as it arrives (the HIERARCHY and MOTION header, then one frame line at a time;
 * `Frames:` may be 0 for a live feed), the target's BVH on standard output as it goes: its header first (with the
 * input's `Frames:`, 0 when that was 0), then one frame line per input frame once the latency (`--lookahead`,
 * default the model's padRight: 40 frames) is filled, the rest at the end of the input
 * (docs/ARCHITECTURE.md, "Streaming").
 *
 * A bad frame line (a wrong number of values, a value that is not a finite number) is reported on stderr as one
 * line naming the frame number, and the stream goes on with the last good pose in its place (the output keeps one
 * frame per input frame); bad frames before the first good one take the first good pose (exit status 1 when
 * there is none).
 *
 * The network runs at the model's frame rate (30 fps): a source within 0.1% of it (a Frame Time of 0.033333) is
 * taken as 30 fps; any other rate is refused (retarget the whole file with `retarget`, which resamples).
 * `--method copy` streams the classical copy at any rate, with no latency. `--clean-feet`: the online foot
 * clean-up (src/retarget/cleanfeet-online.ts), within the same latency (for the copy: `--lookahead`, default 0).
 *
 * `--serve PORT` sends the output to WebSocket clients on 127.0.0.1:PORT instead of standard output
 * (src/cli/serve.ts: the header first to each client, then one frame line per message), paced at the source's
 * frame rate unless `--pace none`; `--wait-client` reads no input until a client has connected. At the end of
 * the input the last frames are sent, every client is closed with 1000 "end of input" and the command exits;
 * Ctrl-C closes the clients with 1001 and exits with 130.
 */
import type { Readable, Writable } from 'node:stream';
import { parseArgs } from 'node:util';
import type { BvhFile } from '../bvh/types.js';
import { isFeedHeaderEnd, openBvhFeed, type BvhFeed } from '../bvh-feed.js';
import { motionToBvh } from '../bvh/motion.js';
import { writeBvh } from '../bvh/write.js';
import { loadBundle } from '../model/bundle.js';
import { createCopyStream, createStreamRetargeter, type StreamFrame, type StreamOutputFrame, type StreamRetargeter } from '../model/stream.js';
import { canonicalToMotion } from '../skeleton/canonicalise.js';
import type { CanonicalRig, Units } from '../types.js';
import { modelDirOf, targetRig, UsageError } from './files.js';
import { startFeed, type Feed } from './serve.js';

const J = 22;

/** Where the command reads and writes (process stdin/stdout/stderr by default; tests pass their own). */
export interface StreamIo {
  input: Readable;
  output: Writable;
  error: Writable;
}

/** The target side: one canonical output frame -> one BVH frame line, rotations unwrapped across frames as batch export does. */
class BvhFrameWriter {
  private prev: Float64Array | null = null;
  private readonly rotChannels: number[] = [];
  readonly header: string;
  constructor(private readonly rig: CanonicalRig, private readonly fps: number, frames: number) {
    const one = this.file(new Float32Array(J * 4).fill(0).map((_, i) => (i % 4 === 0 ? 1 : 0)), new Float32Array(3));
    for (const j of one.joints) j.channels.forEach((c, k) => { if (/rotation$/i.test(c)) this.rotChannels.push(j.channelStart + k); });
    const text = writeBvh(one);
    const ft = text.indexOf('\nFrame Time:');
    this.header = text.slice(0, text.indexOf('\n', ft + 1)).replace(/\nFrames: 1\n/, `\nFrames: ${frames}\n`);
  }
  private file(rotations: Float32Array, root: Float32Array): BvhFile {
    const src = this.rig.source!;
    return motionToBvh(canonicalToMotion({ skeleton: this.rig.skeleton, fps: this.fps, frameCount: 1, rotations, rootPositions: root }, this.rig), src.bvh, src.scale);
  }
  line(frame: StreamOutputFrame): string {
    const f = this.file(frame.rotations, frame.root);
    const v = f.values;
    if (this.prev) {
      const p = this.prev;
      for (const i of this.rotChannels) v[i] = v[i] - 360 * Math.round((v[i] - p[i]) / 360); // motionToBvh's unwrap
    }
    this.prev = Float64Array.from(v);
    const text = writeBvh(f).replace(/\n+$/, '');
    return text.slice(text.lastIndexOf('\n') + 1);
  }
}

/**
 * Run the command.
 * @returns the exit status (0; 1 when the input ends before its header is complete or the header is not a BVH).
 * @throws UsageError for bad options.
 */
export async function cmdStream(argv: string[], io: StreamIo = { input: process.stdin, output: process.stdout, error: process.stderr }): Promise<number> {
  let parsed;
  try {
    parsed = parseArgs({
      args: argv, allowPositionals: false, strict: true,
      options: {
        target: { type: 'string', short: 't' }, model: { type: 'string' }, lookahead: { type: 'string' }, method: { type: 'string' },
        units: { type: 'string' }, quiet: { type: 'boolean', short: 'q' }, 'clean-feet': { type: 'boolean' },
        serve: { type: 'string' }, pace: { type: 'string' }, 'wait-client': { type: 'boolean' },
      },
    });
  } catch (e) {
    throw new UsageError((e as Error).message);
  }
  const { values } = parsed;
  if (!values.target) throw new UsageError('stream needs --target TGT.bvh or a preset name');
  if (!/\.bvh$/i.test(values.target) && /\.[a-z0-9]+$/i.test(values.target)) throw new UsageError('stream writes BVH: --target must be a .bvh file or a preset');
  const method = values.method ?? 'tdcn';
  if (method !== 'tdcn' && method !== 'copy') throw new UsageError(`--method must be tdcn or copy, got '${method}'`);
  const lookahead = values.lookahead === undefined ? undefined : Number(values.lookahead);
  if (lookahead !== undefined && !(Number.isInteger(lookahead) && lookahead >= 0)) throw new UsageError('--lookahead must be a non-negative integer');
  const units = values.units as Units | undefined;
  const say = (s: string): void => { io.error.write(`tdcn-retarget stream: ${s}\n`); };
  const port = values.serve === undefined ? undefined : Number(values.serve);
  if (port !== undefined && !(Number.isInteger(port) && port >= 0 && port <= 65535)) throw new UsageError(`--serve must be a port number (0 to 65535), got '${values.serve}'`);
  const pace = values.pace ?? 'source';
  if (pace !== 'source' && pace !== 'none') throw new UsageError(`--pace must be source or none, got '${values.pace}'`);
  if (port === undefined && (values.pace !== undefined || values['wait-client'])) throw new UsageError('--pace and --wait-client go with --serve PORT');

  const target = (await targetRig(values.target)).rig;
  const bundle = method === 'tdcn' ? await loadBundle(modelDirOf(values.model), { stream: true }) : null;
  if (bundle && lookahead !== undefined && lookahead > bundle.meta.padRight) {
    throw new UsageError(`--lookahead must be at most the model's padRight (${bundle.meta.padRight}), got ${lookahead}`);
  }

  const rl = readLines(io.input);
  const head: string[] = [];
  let header: BvhFeed | null = null;
  let stream: StreamRetargeter | null = null;
  let writer: BvhFrameWriter | null = null;
  let frame = 0; // frame lines read
  let last: StreamFrame | null = null;
  let pending = 0; // bad frames before the first good one
  let written = 0;
  let feed: Feed | null = null;
  const emit = async (o: StreamOutputFrame | null): Promise<void> => {
    if (!o) return;
    const text = writer!.line(o);
    if (feed) await feed.frame(text);
    else io.output.write(text + '\n');
    written++;
  };
  let interrupted = false, ended = false;
  const onSigint = (): void => {
    interrupted = true;
    say('interrupted');
    void (feed?.abort() ?? Promise.resolve()).then(() => process.exit(130));
  };
  if (port !== undefined) process.once('SIGINT', onSigint);
  try {
    for await (const line of rl) {
      if (!header) {
        head.push(line);
        if (!isFeedHeaderEnd(line)) continue;
        header = openBvhFeed(head.join('\n'), { fileName: '<stdin>', units });
        const { fps, declaredFrames: declared, bvh: dims } = header;
        if (bundle) {
          const mf = bundle.meta.fps;
          if (Math.abs(fps / mf - 1) > 1e-3) {
            say(`the input is at ${+fps.toPrecision(6)} fps; the network streams at the model's ${mf} fps only (retarget the whole file with \`tdcn-retarget retarget\`, which resamples)`);
            return 1;
          }
          if (fps !== mf && !values.quiet) say(`Frame Time ${dims.frameTime} (${+fps.toPrecision(6)} fps) taken as the model's ${mf} fps`);
          stream = await createStreamRetargeter({ bundle, source: header.skeleton, target: target.skeleton, lookahead, cleanFeet: !!values['clean-feet'] });
        } else {
          stream = createCopyStream({ source: header.skeleton, target: target.skeleton, fps, lookahead, cleanFeet: !!values['clean-feet'] });
        }
        writer = new BvhFrameWriter(target, fps, declared);
        if (!values.quiet) say(`${method}, latency ${stream.latencyFrames} frames${bundle ? `, ${stream.engine} engine` : ''}${values['clean-feet'] ? ', feet cleaned online' : ''}, target ${target.name}`);
        if (port !== undefined) {
          feed = await startFeed({ port, fps, pace, waitForClient: values['wait-client'], say: (s) => { if (!values.quiet) say(s); } });
          say(`serving ws://127.0.0.1:${feed.port}/ (${pace === 'source' ? `paced at ${+fps.toPrecision(6)} fps` : 'not paced'})`);
          await feed.header(writer.header);
        } else {
          io.output.write(writer.header + '\n');
        }
        continue;
      }
      if (line.trim() === '') continue;
      const n = frame++;
      const v = header.frame(line);
      let pose: StreamFrame | null = typeof v === 'string' ? null : v;
      const bad = typeof v === 'string' ? v : null;
      if (bad !== null) {
        say(`frame ${n}: ${bad}; ${last ? 'the last good pose is used' : 'the first good pose will be used'}`);
        if (!last) { pending++; continue; }
        pose = last;
      } else {
        last = pose;
        // bad frames before the first good one take its pose (the output keeps one frame per input frame)
        for (; pending > 0; pending--) await emit(await stream!.push(pose!));
      }
      await emit(await stream!.push(pose!));
      if (interrupted) break;
    }
    if (interrupted) return 130;
    if (!header) {
      say(head.length ? 'the input ended inside the BVH header (no "Frame Time:" line)' : 'no input');
      return 1;
    }
    if (pending > 0) {
      say(`no good frame in the input (${pending} bad)`);
      await stream!.dispose();
      return 1;
    }
    for (const o of await stream!.flush()) await emit(o);
    await stream!.dispose();
    if (!values.quiet) say(`${written} frames ${feed ? 'sent' : 'written'}`);
    if (feed) { ended = true; await feed.end(); }
    // a pipe's writes are asynchronous: let them finish before main exits the process
    await new Promise<void>((r) => io.output.write('', () => r()));
    return 0;
  } finally {
    process.off('SIGINT', onSigint);
    if (feed && !ended) await feed.abort(); // an error after the feed started: do not leave it listening
  }
}

/**
 * The lines of a stream as they arrive (LF or CRLF ends). The input is paused while 256 lines wait, so memory
 * stays bounded when it comes faster than it is processed.
 */
export async function* readLines(input: Readable): AsyncGenerator<string> {
  let queue: string[] = [];
  let head = 0;
  let rest = '';
  let ended = false;
  let failed: Error | null = null;
  let wake: (() => void) | null = null;
  const poke = (): void => { const w = wake; wake = null; w?.(); };
  input.setEncoding('utf8');
  input.on('data', (d: string) => {
    rest += d;
    let i: number;
    while ((i = rest.indexOf('\n')) >= 0) {
      queue.push(rest.charCodeAt(i - 1) === 13 ? rest.slice(0, i - 1) : rest.slice(0, i));
      rest = rest.slice(i + 1);
    }
    if (queue.length - head > 256) input.pause();
    poke();
  });
  input.on('end', () => { if (rest) queue.push(rest.replace(/\r$/, '')); rest = ''; ended = true; poke(); });
  input.on('error', (e: Error) => { failed = e; poke(); });
  for (;;) {
    if (head < queue.length) {
      const line = queue[head++];
      if (head > 1024) { queue = queue.slice(head); head = 0; }
      if (queue.length - head < 64 && input.isPaused() && !ended) input.resume();
      yield line;
      continue;
    }
    if (failed) throw failed;
    if (ended) return;
    if (input.isPaused()) input.resume();
    await new Promise<void>((r) => { wake = r; });
  }
}
