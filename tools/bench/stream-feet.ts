/**
 * The online foot clean-up's cost per push (docs/PERFORMANCE.md, "Online foot clean-up"): streams with and
 * without `cleanFeet`, side by side in one process, in alternating rounds (the CPU is shared: quote medians and
 * ratios).
 *
 *   npx tsx tools/bench/stream-feet.ts [--frames 600] [--rounds 3]
 *
 * LAFAN1 test.bvh (.cache/data) at 30 fps onto the `child` preset; each push timed alone (median and 99th
 * percentile over the rounds): the copy stream at lookahead 0 and 40, the default model's step engine at
 * lookahead 0 and 40 (WASM, one thread; with the clean-up at 40 the network runs at lookahead 22: 19 network
 * frames per push instead of 1).
 */
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { parseArgs } from 'node:util';
import { createCopyStream, createStreamRetargeter, importBvh, loadBundle, presetRig, type StreamRetargeter } from '../../src/index.js';

const { values } = parseArgs({ options: { frames: { type: 'string', default: '600' }, rounds: { type: 'string', default: '3' } } });
const FRAMES = Number(values.frames), ROUNDS = Number(values.rounds), J = 22;
const ROOT = join(import.meta.dirname, '..', '..');
const c = { ...importBvh(readFileSync(join(ROOT, '.cache', 'data', 'test.bvh'), 'utf8')).clip, fps: 30 };
const target = presetRig('child').skeleton;
const bundle = await loadBundle(join(ROOT, 'public', 'models', 'default'), { stream: true });

async function timed(s: StreamRetargeter): Promise<number[]> {
  const t: number[] = [];
  for (let f = 0; f < FRAMES; f++) {
    const g = (f + 500) % c.frameCount;
    const t0 = performance.now();
    await s.push({ rotations: c.rotations.subarray(g * J * 4, (g + 1) * J * 4), root: c.rootPositions.subarray(g * 3, g * 3 + 3) });
    t.push(performance.now() - t0);
  }
  await s.flush();
  await s.dispose();
  return t.slice(50); // after the latency has filled and V8 has warmed up
}

const cases: [string, (cf: boolean) => Promise<StreamRetargeter>][] = [
  ['copy, lookahead 0', async (cf) => createCopyStream({ source: c.skeleton, target, lookahead: 0, cleanFeet: cf })],
  ['copy, lookahead 40', async (cf) => createCopyStream({ source: c.skeleton, target, lookahead: 40, cleanFeet: cf })],
  ['default model, lookahead 0', (cf) => createStreamRetargeter({ bundle, source: c.skeleton, target, lookahead: 0, numThreads: 1, cleanFeet: cf })],
  ['default model, lookahead 40', (cf) => createStreamRetargeter({ bundle, source: c.skeleton, target, lookahead: 40, numThreads: 1, cleanFeet: cf })],
];
const res = new Map<string, number[]>();
for (let r = 0; r < ROUNDS; r++) {
  for (const [name, make] of cases) {
    for (const cf of r % 2 ? [true, false] : [false, true]) {
      const key = `${name}|${cf}`;
      res.set(key, [...(res.get(key) ?? []), ...(await timed(await make(cf)))]);
    }
  }
}
const q = (xs: number[], p: number) => { const s = [...xs].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(p * s.length))]; };
console.log(`${FRAMES} pushes x ${ROUNDS} rounds, LAFAN1 onto child, ms per push\n`);
console.log('| stream | without clean-up: median / p99 | with clean-up: median / p99 | median ratio |');
console.log('|---|---|---|---|');
for (const [name] of cases) {
  const a = res.get(`${name}|false`)!, b = res.get(`${name}|true`)!;
  console.log(`| ${name} | ${q(a, 0.5).toFixed(3)} / ${q(a, 0.99).toFixed(2)} | ${q(b, 0.5).toFixed(3)} / ${q(b, 0.99).toFixed(2)} | ${(q(b, 0.5) / q(a, 0.5)).toFixed(2)} |`);
}
