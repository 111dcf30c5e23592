/**
 * A BVH that arrives in pieces (a pipe, a WebSocket feed): the `HIERARCHY ... MOTION ... Frame Time:` header
 * first (its `Frames:` may be 0), then frame lines one at a time, each read into one canonical frame for
 * `createStreamRetargeter`'s `push`. The CLI's `stream` and the page's live input read through this.
 *
 * ```ts
 * const feed = openBvhFeed(headerText, { fileName: 'ws://127.0.0.1:8765' });
 * const s = await createStreamRetargeter({ bundle, source: feed.skeleton, target, lookahead });
 * const f = feed.frame(line);   // a StreamFrame, or a string saying what is wrong with the line
 * ```
 */
import { BvhError, parseBvh } from './bvh/index.js';
import type { BvhFile } from './bvh/types.js';
import { importParsedBvh, type ImportedClip } from './io.js';
import type { StreamFrame } from './model/stream.js';
import type { Skeleton, Units } from './types.js';

/** A feed whose header has been read. */
export interface BvhFeed {
  /** The header as parsed (one dummy zero frame in `values`). */
  bvh: BvhFile;
  /** The header read as a one-frame clip (all channels 0): its rig, mapping report, units. */
  imported: ImportedClip;
  /** The canonical skeleton the frames are posed on (the stream's `source`). */
  skeleton: Skeleton;
  /** 1 / Frame Time. */
  fps: number;
  /** The header's `Frames:` (0 for a live feed). */
  declaredFrames: number;
  /** Values per frame line. */
  channelCount: number;
  /** One frame line -> the canonical frame, or what is wrong with it (a wrong count, a value that is not a finite number). */
  frame(line: string): StreamFrame | string;
}

/** Whether a line ends the header (the frame lines start after it). */
export function isFeedHeaderEnd(line: string): boolean {
  return /^\s*Frame Time:/i.test(line);
}

/**
 * Read a feed's header (the text up to and including its `Frame Time:` line).
 * @throws BvhError naming the line for a header that is no BVH hierarchy; MappingError for a rig that cannot be mapped.
 */
export function openBvhFeed(header: string, options: { fileName?: string; units?: Units } = {}): BvhFeed {
  const fileName = options.fileName ?? '<feed>';
  const text = header.replace(/\s+$/, '');
  if (!isFeedHeaderEnd(text.slice(text.lastIndexOf('\n') + 1))) {
    throw new BvhError(fileName, text.split('\n').length, 'the header must end with its "Frame Time:" line (the MOTION section\'s second line)');
  }
  const declaredFrames = Number(/Frames:\s*(\d+)/i.exec(text)?.[1] ?? 0);
  const C = countChannels(text);
  // parseBvh needs a motion: the header with one frame of zeros gives the joints and channels.
  const bvh = parseBvh(text.replace(/Frames:\s*\d+/i, 'Frames: 1') + '\n' + new Array(C).fill('0').join(' ') + '\n', { fileName });
  const imported = importParsedBvh({ ...bvh }, { fileName, units: options.units });
  const units = imported.unitsChoice.units; // every frame in the header's units, detected once
  return {
    bvh, imported, skeleton: imported.clip.skeleton, fps: 1 / bvh.frameTime, declaredFrames, channelCount: bvh.channelCount,
    frame(line: string): StreamFrame | string {
      const v = parseFrameLine(line, bvh.channelCount);
      if (typeof v === 'string') return v;
      try {
        const clip = importParsedBvh({ ...bvh, frameCount: 1, values: v }, { fileName, units }).clip;
        return { rotations: clip.rotations, root: clip.rootPositions };
      } catch (e) {
        return (e as Error).message;
      }
    },
  };
}

/** Parse one frame line into `C` numbers, or say what is wrong with it. */
function parseFrameLine(line: string, C: number): Float64Array | string {
  const parts = line.trim().split(/\s+/);
  if (parts.length !== C) return `expected ${C} values, got ${parts[0] === '' ? 0 : parts.length}`;
  const v = new Float64Array(C);
  for (let i = 0; i < C; i++) {
    const x = Number(parts[i]);
    if (!Number.isFinite(x)) return `value ${i + 1} ('${parts[i].slice(0, 20)}') is not a finite number`;
    v[i] = x;
  }
  return v;
}

/** Channels declared by a HIERARCHY text (the sum of its CHANNELS counts). */
function countChannels(text: string): number {
  let n = 0;
  for (const m of text.matchAll(/CHANNELS\s+(\d+)/gi)) n += Number(m[1]);
  return n;
}
