/**
 * `openBvhFeed`: a BVH read header first, then line by line (the CLI's `stream` and the page's live input):
 * each frame equals the same frame of the whole file read by `importBvh`; bad lines are described, not thrown;
 * a header that is not one is a BvhError naming the line.
 */
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { BvhError, importBvh, isFeedHeaderEnd, openBvhFeed } from '../src/index.js';
import { dataFile } from './helpers/data.js';

const text = readFileSync(dataFile('test.bvh'), 'utf8').split(/\r?\n/);
const ft = text.findIndex(isFeedHeaderEnd);
const header = text.slice(0, ft + 1).map((l) => (l.startsWith('Frames:') ? 'Frames: 0' : l)).join('\n');
const lines = text.slice(ft + 1).filter((l) => l.trim()).slice(100, 110);

describe('openBvhFeed', () => {
  it('frames read one line at a time equal the whole file read at once', () => {
    const feed = openBvhFeed(header, { fileName: 'feed' });
    expect(feed.declaredFrames).toBe(0);
    expect(feed.fps).toBeCloseTo(30, 3);
    const whole = importBvh([...text.slice(0, ft + 1).map((l) => (l.startsWith('Frames:') ? `Frames: ${lines.length}` : l)), ...lines].join('\n'));
    const J = whole.clip.skeleton.names.length;
    expect(feed.skeleton.offsets).toEqual(whole.clip.skeleton.offsets);
    lines.forEach((line, f) => {
      const fr = feed.frame(line);
      if (typeof fr === 'string') throw new Error(fr);
      expect(Array.from(fr.rotations)).toEqual(Array.from(whole.clip.rotations.subarray(f * J * 4, (f + 1) * J * 4)));
      expect(Array.from(fr.root)).toEqual(Array.from(whole.clip.rootPositions.subarray(f * 3, f * 3 + 3)));
    });
  });

  it('says what is wrong with a bad line', () => {
    const feed = openBvhFeed(header);
    const C = feed.channelCount;
    expect(feed.frame('1 2 3')).toBe(`expected ${C} values, got 3`);
    expect(feed.frame('')).toBe(`expected ${C} values, got 0`);
    expect(feed.frame(lines[0].replace(/^\S+/, 'NaN'))).toBe("value 1 ('NaN') is not a finite number");
  });

  it('a header without its Frame Time line, or no hierarchy, is a BvhError naming the line', () => {
    expect(() => openBvhFeed(text.slice(0, ft).join('\n'), { fileName: 'feed' })).toThrow(BvhError);
    expect(() => openBvhFeed(text.slice(0, ft).join('\n'), { fileName: 'feed' })).toThrow(/^feed:\d+: the header must end with its "Frame Time:" line/);
    expect(() => openBvhFeed('hello\nFrame Time: 0.0333', { fileName: 'feed' })).toThrow(/^feed:1: /);
  });
});
