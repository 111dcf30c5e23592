/**
 * The shipped network on rigs unlike the training rigs (issue 9, section 3): its input normalisation floors
 * every channel's std per block and clamps the p and s blocks (model.json `normalisation`), so a rig whose
 * small offsets differ by millimetres from the training rigs' gets the same motion. Before the floor a Spine
 * offset x of -0.1 cm was -54,000 stds and the character folded into a ball (this test: up to 680% of the height).
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import {
  createRetargeter, forwardKinematics, height, importParsedBvh, loadBundle, parseBvh, type Motion, type Skeleton,
} from '../src/index.js';
import type { BvhFile } from '../src/bvh/types.js';
import { normaliseFeatures } from '../src/model/features.js';
import { dataFile } from './helpers/data.js';
import { rng } from './helpers/random.js';
import { rigCorpus } from './helpers/rig-corpus.js';
import { firstFrames } from './helpers/rigs.js';

const DIR = join(import.meta.dirname, '..', 'public', 'models', 'default');

/** The BVH with every non-root OFFSET component smaller than 1 cm moved by up to +-0.5 cm (seeded). */
function perturbSmallOffsets(file: BvhFile, cmPerUnit: number, seed: number): BvhFile {
  const r = rng(seed);
  const move = (v: number) => (Math.abs(v * cmPerUnit) < 1 ? v + (r() - 0.5) / cmPerUnit : v);
  return {
    ...file,
    joints: file.joints.map((j, i) => ({ ...j, offset: i === 0 ? j.offset : (j.offset.map(move) as [number, number, number]) })),
  };
}

const positions = (m: Motion, s: Skeleton) => forwardKinematics(s.parents, s.offsets, m.rotations, m.rootPositions).positions;

/** RMS distance over frames and joints (cm). */
function rms(a: Float32Array, b: Float32Array): number {
  let s = 0;
  for (let i = 0; i < a.length; i++) s += (a[i] - b[i]) ** 2;
  return Math.sqrt(s / (a.length / 3));
}

describe('the shipped model on rigs whose small offsets are perturbed by up to 0.5 cm', () => {
  it('gives motion within 1% of the height (RMS) of the unperturbed rig\'s, as target and as source', async () => {
    const retargeter = await createRetargeter(await loadBundle(DIR), { executionProviders: ['wasm'], numThreads: 1 });
    const clip = importParsedBvh(firstFrames(parseBvh(readFileSync(dataFile('test2.bvh'), 'utf8')), 120), {}).clip;
    const fixedTarget = importParsedBvh(parseBvh(readFileSync(dataFile('01_01.bvh'), 'utf8')), {}).rig.skeleton;
    const report: string[] = [];
    let worst = 0;
    for (const { name, bvh } of rigCorpus(1)) {
      const plain = importParsedBvh(bvh, { fileName: name });
      for (const seed of [1, 2]) {
        const moved = importParsedBvh(perturbSmallOffsets(bvh, plain.scale, seed), { fileName: name, units: plain.units });
        const a = plain.rig.skeleton, b = moved.rig.skeleton;
        // As the target: the same source clip onto both rigs.
        const ta = (await retargeter.retarget(clip, a)).motion, tb = (await retargeter.retarget(clip, b)).motion;
        const asTarget = rms(positions(ta, a), positions(tb, b)) / height(a);
        // As the source: the clip's rotations on both rigs, onto one fixed target.
        const sa = (await retargeter.retarget({ ...clip, skeleton: a }, fixedTarget)).motion;
        const sb = (await retargeter.retarget({ ...clip, skeleton: b }, fixedTarget)).motion;
        const asSource = rms(positions(sa, fixedTarget), positions(sb, fixedTarget)) / height(fixedTarget);
        worst = Math.max(worst, asTarget, asSource);
        report.push(`${name} (seed ${seed}): target ${(100 * asTarget).toFixed(3)}%, source ${(100 * asSource).toFixed(3)}%`);
      }
    }
    await retargeter.dispose();
    expect(worst, report.join('\n')).toBeLessThan(0.01);
  });
});

describe('the shipped bundle\'s normalisation', () => {
  it('has no std far below its block\'s and clamps p and s', async () => {
    const bundle = await loadBundle(DIR);
    const norm = bundle.meta.normalisation;
    expect(norm.clip).toEqual({ limit: 10, blocks: ['p', 's'] });
    expect(norm.stdFloor?.fraction).toBe(0.01);
    let start = 0;
    for (const b of bundle.meta.inputBlocks) {
      const std = Array.from(bundle.std.subarray(start, start + b.size));
      const sorted = [...std].sort((x, y) => x - y);
      const median = sorted[Math.floor(sorted.length / 2)];
      // The floor is 1% of the block's typical std; no channel is below 0.1% of the block's median.
      expect(Math.min(...std), b.name).toBeGreaterThan(1e-3 * median);
      for (let c = start; c < start + b.size; c++) expect(bundle.clip[c]).toBe(['p', 's'].includes(b.name) ? 10 : Infinity);
      start += b.size;
    }
  });

  it('normaliseFeatures clamps where the bundle says and nowhere else', () => {
    const x = new Float32Array([100, -100, 0.5, 100]);
    const out = normaliseFeatures(x, [0, 0, 0, 0], [1, 1, 1, 1], [10, 10, Infinity, Infinity]);
    expect(Array.from(out)).toEqual([10, -10, 0.5, 100]);
  });
});
