/**
 * Fuzzing the whole pipeline, not just the reader: seeded mutations of two real clips (the bundled CMU sample
 * and LAFAN1 test.bvh) through importBvh, copyRetarget onto a preset and exportBvh, then the written text read
 * back. Whatever the damage: no exception outside the documented types (BvhError, MappingError from importBvh;
 * NonFiniteError from exportBvh), no NaN or Infinity in any output, and a time bound per case.
 *
 * Size: TDCN_FUZZ_CASES (default 5,000 per clip, 10,000 in all, about 15 s here); e.g. TDCN_FUZZ_CASES=100000
 * for a long run.
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { BvhError, MappingError, NonFiniteError, copyRetarget, exportBvh, importBvh, parseBvh, presetRig, type Motion } from '../src/index.js';
import { readData } from './helpers/data.js';
import { excerpt, mutate } from './helpers/mutations.js';
import { rng } from './helpers/random.js';

const CASES = Number(process.env.TDCN_FUZZ_CASES ?? 5000);
const EXCERPT_FRAMES = 8;
/** A hang bound per case, not a benchmark: a case takes about 1 ms; a shared machine can stall one for tens. */
const MAX_CASE_MS = 2000;

const CLIPS: [string, () => string][] = [
  ['cmu_01_01_jumps.bvh', () => readFileSync(join(import.meta.dirname, '..', 'public/samples/cmu_01_01_jumps.bvh'), 'utf8')],
  ['test.bvh', () => readData('test.bvh')],
];

function finite(a: ArrayLike<number>, what: string): void {
  for (let i = 0; i < a.length; i++) if (!Number.isFinite(a[i])) throw new Error(`${what}[${i}] is ${a[i]}`);
}
function finiteMotion(m: Motion, what: string): void {
  finite(m.rotations, `${what}.rotations`);
  finite(m.rootPositions, `${what}.rootPositions`);
  finite(m.skeleton.offsets, `${what}.offsets`);
  if (!(m.fps > 0) || !Number.isFinite(m.fps)) throw new Error(`${what}.fps is ${m.fps}`);
}

describe('fuzz: import, copy and export of mutated real clips', () => {
  const target = presetRig('long-legs');
  CLIPS.forEach(([name, read], ci) => {
    it(`${name}: ${CASES} mutations`, () => {
      const base = excerpt(read(), EXCERPT_FRAMES);
      importBvh(base, { fileName: name }); // the excerpt itself is valid
      const r = rng(7000 + ci);
      const outcome = { written: 0, bvh: 0, mapping: 0, nonFinite: 0 };
      let slowest = 0;
      for (let n = 0; n < CASES; n++) {
        const { text, applied } = mutate(base, r);
        const where = `case ${n} (${applied.join(', ')})`;
        const t0 = performance.now();
        try {
          const imp = importBvh(text, { fileName: 'fuzz.bvh' });
          finiteMotion(imp.clip, `${where}: clip`);
          const copy = copyRetarget(imp.clip, target.skeleton);
          finiteMotion(copy, `${where}: copy`);
          const out = exportBvh(copy, target);
          const back = parseBvh(out, { fileName: 'written.bvh' });
          finite(back.values, `${where}: written values`);
          expect(back.frameCount, where).toBe(imp.clip.frameCount);
          outcome.written++;
        } catch (e) {
          if (e instanceof BvhError && e.fileName === 'fuzz.bvh') outcome.bvh++;
          else if (e instanceof MappingError && e.fileName === 'fuzz.bvh') outcome.mapping++;
          else if (e instanceof NonFiniteError) outcome.nonFinite++;
          else throw new Error(`${where}: ${e instanceof Error ? `${e.name}: ${e.message}` : String(e)}`);
          expect((e as Error).message.includes('\n'), where).toBe(false);
        }
        slowest = Math.max(slowest, performance.now() - t0);
      }
      console.log(`${name}: ${CASES} cases: ${JSON.stringify(outcome)}, slowest ${slowest.toFixed(0)} ms`);
      expect(slowest).toBeLessThan(MAX_CASE_MS);
      // The mutations must reach every stage: files that import and are written, and each kind of refusal.
      expect(outcome.written).toBeGreaterThan(CASES / 10);
      expect(outcome.bvh).toBeGreaterThan(CASES / 10);
      expect(outcome.mapping).toBeGreaterThan(0);
    });
  });
});
