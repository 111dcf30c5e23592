/**
 * Throughput of the BVH pipeline on generated clips: parseBvh, bvhToMotion and forwardKinematics on 1k, 10k and
 * 100k frames of a 22-joint rig (69 channels), reported in frames per second, median of several runs.
 *
 *   npx tsx tools/bench/bench-fk.ts [runs]        (default 5 runs per size)
 */
import { bvhToMotion, forwardKinematics, parseBvh } from '../../src/index.js';
import { generateClip } from '../../tests/helpers/data.js';

const SIZES = [1_000, 10_000, 100_000];
const RUNS = Math.max(1, Number(process.argv[2] ?? 5) || 5);

function median(xs: number[]): number {
  const s = xs.slice().sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
}

function fmt(fps: number): string {
  return fps >= 1e6 ? `${(fps / 1e6).toFixed(2)} M` : fps >= 1e3 ? `${(fps / 1e3).toFixed(1)} k` : fps.toFixed(0);
}

console.log(`node ${process.version}, ${RUNS} runs per size, median; frames per second (22 joints, 69 channels)`);
console.log('frames'.padStart(8), 'MB text'.padStart(8), 'parseBvh'.padStart(12), 'bvhToMotion'.padStart(12), 'FK'.padStart(12));
for (const frames of SIZES) {
  const { text } = generateClip(frames);
  const t = { parse: [] as number[], motion: [] as number[], fk: [] as number[] };
  // One warm-up run so the JIT has compiled the hot loops before timing.
  for (let r = -1; r < RUNS; r++) {
    const t0 = performance.now();
    const file = parseBvh(text);
    const t1 = performance.now();
    const { motion } = bvhToMotion(file, { units: 'cm' });
    const t2 = performance.now();
    forwardKinematics(motion.skeleton.parents, motion.skeleton.offsets, motion.rotations, motion.rootPositions);
    const t3 = performance.now();
    if (r < 0) continue;
    t.parse.push(t1 - t0); t.motion.push(t2 - t1); t.fk.push(t3 - t2);
  }
  const fps = (ms: number[]) => fmt((frames * 1000) / median(ms));
  console.log(String(frames).padStart(8), (text.length / 1e6).toFixed(1).padStart(8),
    fps(t.parse).padStart(12), fps(t.motion).padStart(12), fps(t.fk).padStart(12));
}
