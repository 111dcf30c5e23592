/**
 * The stream's online foot clean-up (src/retarget/cleanfeet-online.ts, `cleanFeet` of createStreamRetargeter and
 * createCopyStream) against the offline clean-up (src/retarget/cleanfeet.ts) on the registry clips in
 * .cache/data: foot skate (src/metrics footSkate over the source's contacts of the whole clip) at most 1.3x the
 * offline clean-up's of the same method, and no foot joint more than 0.5 cm below the evaluation's target floor
 * (src/metrics targetFloor: the source's floor over the whole clip x the hip-height ratio), except at lookahead
 * 0 on the first frame (its floor estimate is that frame's own lowest foot joint; CMU's first frames have the
 * feet 1-3 cm below the clip's floor, which no clean-up without future can know). Then: the output
 * does not depend on how the pushes are awaited, reset gives it again, flush drains, bad frames are refused
 * without touching the clean-up's state, the latency bookkeeping, and the CLI's --clean-feet.
 */
import { spawnSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import {
  cleanFeet, copyRetarget, createCopyStream, createRetargeter, createStreamRetargeter, footContacts, footSkate, height, hipHeight, importBvh,
  loadBundle, motionPositions, presetRig, resampleMotion, sourceFootContacts, targetFloor, type Motion, type Skeleton, type StreamOutputFrame,
  type StreamRetargeter,
} from '../src/index.js';
import { dataFile } from './helpers/data.js';

const ROOT = join(import.meta.dirname, '..');
const DEFAULT = join(ROOT, 'public', 'models', 'default');
const J = 22, FEET = [8, 9, 12, 13];
/** The registry clips (python -m training fetch). */
const CLIPS = ['test.bvh', 'test2.bvh', 'test3.bvh', '01_01.bvh', '01_03.bvh', 'Boxing_Toes.bvh'];

/** The first `n` frames of a data clip at exactly 30 fps (resampled unless within 0.1 % of it). */
function clip30(name: string, n = 450): Motion {
  const c = importBvh(readFileSync(dataFile(name), 'utf8')).clip;
  const m = Math.abs(c.fps / 30 - 1) <= 1e-3 ? { ...c, fps: 30 } : resampleMotion(c, 30);
  const F = Math.min(n, m.frameCount);
  return { ...m, frameCount: F, rotations: m.rotations.slice(0, F * J * 4), rootPositions: m.rootPositions.slice(0, F * 3) };
}

const frameAt = (m: Motion, f: number) => ({ rotations: m.rotations.subarray(f * J * 4, (f + 1) * J * 4), root: m.rootPositions.subarray(f * 3, f * 3 + 3) });

/** Push every frame (awaiting each, or `chunk` pushes at a time without awaiting), flush; the frames in order. */
async function streamAll(s: StreamRetargeter, m: Motion, target: Skeleton, chunk = 1): Promise<{ motion: Motion; frames: StreamOutputFrame[] }> {
  const frames: StreamOutputFrame[] = [];
  for (let f = 0; f < m.frameCount; f += chunk) {
    const outs = await Promise.all(Array.from({ length: Math.min(chunk, m.frameCount - f) }, (_, i) => s.push(frameAt(m, f + i))));
    for (const o of outs) if (o) frames.push(o);
  }
  frames.push(...(await s.flush()));
  expect(frames.map((o) => o.index)).toEqual([...Array(m.frameCount).keys()]);
  const rotations = new Float32Array(m.frameCount * J * 4), rootPositions = new Float32Array(m.frameCount * 3);
  for (const o of frames) { rotations.set(o.rotations, o.index * J * 4); rootPositions.set(o.root, o.index * 3); }
  return { motion: { skeleton: target, fps: m.fps, frameCount: m.frameCount, rotations, rootPositions }, frames };
}

/** Foot skate (cm/s) of `out` over the source's contacts, and the deepest foot joint below the evaluation's floor (cm) with its frame. */
function feetMetrics(src: Motion, out: Motion): { skate: number; depth: number; frame: number } {
  const sp = motionPositions(src), op = motionPositions(out);
  const floorT = targetFloor(sp, hipHeight(out.skeleton) / hipHeight(src.skeleton));
  let depth = 0, frame = -1;
  for (let f = 0; f < out.frameCount; f++) for (const j of FEET) if (floorT - op[(f * J + j) * 3 + 1] > depth) { depth = floorT - op[(f * J + j) * 3 + 1]; frame = f; }
  return { skate: footSkate(op, footContacts(sp, height(src.skeleton), src.fps), src.fps).cmPerS, depth, frame };
}

describe('online clean-up against the offline one on the registry clips', () => {
  const targets = ['child', 'long-legs'];

  it.each(CLIPS)('copy stream, lookahead 0 and 40, %s: skate <= 1.3x offline; no foot joint > 0.5 cm below the floor (at lookahead 0: after frame 0)', async (name) => {
    const m = clip30(name);
    for (const t of targets) {
      const tg = presetRig(t).skeleton;
      const off = feetMetrics(m, cleanFeet(copyRetarget(m, tg), sourceFootContacts(m)));
      expect(off.depth).toBeLessThan(1e-3);
      for (const L of [0, 40]) {
        const s = createCopyStream({ source: m.skeleton, target: tg, fps: 30, lookahead: L, cleanFeet: true });
        expect(s.latencyFrames).toBe(L);
        const on = feetMetrics(m, (await streamAll(s, m, tg)).motion);
        console.log(`${name} -> ${t}, copy, lookahead ${L}: skate online ${on.skate.toFixed(2)} / offline ${off.skate.toFixed(2)} cm/s, depth ${on.depth.toFixed(3)} cm (frame ${on.frame})`);
        expect(on.skate).toBeLessThanOrEqual(1.3 * off.skate + 1e-9);
        // At lookahead 0 the first frame's floor is that frame's own lowest foot joint: nothing can say it is low.
        if (on.depth > 0.5) { expect(L).toBe(0); expect(on.frame).toBe(0); } else expect(on.depth).toBeLessThanOrEqual(0.5);
      }
    }
  }, 120_000);

  it.each([0, 40])('the default model\'s stream, lookahead %i, on LAFAN1 and CMU: the same bounds against the batch network + offline clean-up (at lookahead 0: after frame 0)', async (L) => {
    const bundle = await loadBundle(DEFAULT, { stream: true });
    const r = await createRetargeter(bundle, { executionProviders: ['wasm'] });
    for (const name of ['test2.bvh', '01_01.bvh']) {
      const m = clip30(name, 300);
      const tg = presetRig('long-legs').skeleton;
      const off = feetMetrics(m, cleanFeet((await r.retarget(m, tg)).motion, sourceFootContacts(m)));
      const s = await createStreamRetargeter({ bundle, source: m.skeleton, target: tg, lookahead: L, cleanFeet: true });
      expect([s.latencyFrames, s.networkFramesPerPush]).toEqual(L === 40 ? [40, 19] : [0, 41]); // 18 frames held: the network's lookahead is 22
      const on = feetMetrics(m, (await streamAll(s, m, tg)).motion);
      console.log(`${name} -> long-legs, tdcn, lookahead ${L}: skate online ${on.skate.toFixed(2)} / offline ${off.skate.toFixed(2)} cm/s, depth ${on.depth.toFixed(3)} cm (frame ${on.frame})`);
      expect(on.skate).toBeLessThanOrEqual(1.3 * off.skate);
      if (on.depth > 0.5) { expect(L).toBe(0); expect(on.frame).toBe(0); } else expect(on.depth).toBeLessThanOrEqual(0.5); // as for the copy
      await s.dispose();
    }
  }, 240_000);
});

describe('stream clean-up: state', () => {
  const tg = presetRig('child').skeleton;

  it('the output does not depend on how pushes are awaited; reset gives it again; flush drains (then nothing)', async () => {
    const m = clip30('test.bvh', 200);
    const s = createCopyStream({ source: m.skeleton, target: tg, lookahead: 25, cleanFeet: true });
    const a = await streamAll(s, m, tg);
    expect(await s.flush()).toEqual([]);
    await s.reset();
    const b = await streamAll(s, m, tg, 7); // 7 pushes in flight at a time
    expect(b.motion.rotations).toEqual(a.motion.rotations);
    expect(b.motion.rootPositions).toEqual(a.motion.rootPositions);
    // the clean-up changed the legs, not the upper body
    const raw = copyRetarget(m, tg);
    expect(Array.from(a.motion.rotations).some((v, i) => v !== raw.rotations[i])).toBe(true);
    for (let f = 0; f < m.frameCount; f++) for (const j of [1, 2, 3, 4, 5, 14, 17]) {
      const i = (f * J + j) * 4;
      expect(Array.from(a.motion.rotations.subarray(i, i + 4))).toEqual(Array.from(raw.rotations.subarray(i, i + 4)));
    }
  }, 60_000);

  it('a clip shorter than the latency comes out whole at flush; the network stream too', async () => {
    const m = clip30('test.bvh', 9);
    const s = createCopyStream({ source: m.skeleton, target: tg, lookahead: 40, cleanFeet: true });
    for (let f = 0; f < 9; f++) expect(await s.push(frameAt(m, f))).toBeNull();
    const out = await s.flush();
    expect(out.map((o) => o.index)).toEqual([...Array(9).keys()]);
    const bundle = await loadBundle(DEFAULT, { stream: true });
    const n = await createStreamRetargeter({ bundle, source: m.skeleton, target: tg, cleanFeet: true });
    expect((await streamAll(n, m, tg)).frames.length).toBe(9);
    await n.dispose();
  }, 60_000);

  it('a bad frame is refused (RangeError naming the frame) and leaves the clean-up as it was', async () => {
    const m = clip30('test.bvh', 120);
    const ref = await streamAll(createCopyStream({ source: m.skeleton, target: tg, lookahead: 10, cleanFeet: true }), m, tg);
    const s = createCopyStream({ source: m.skeleton, target: tg, lookahead: 10, cleanFeet: true });
    const frames: StreamOutputFrame[] = [];
    for (let f = 0; f < m.frameCount; f++) {
      if (f === 50) {
        const bad = Float32Array.from(frameAt(m, f).rotations); bad[5] = NaN;
        expect(() => s.push({ rotations: bad, root: frameAt(m, f).root })).toThrow(/frame 50: a rotation is not finite/);
        expect(() => s.push({ rotations: new Float32Array(3), root: frameAt(m, f).root })).toThrow(RangeError);
      }
      const o = await s.push(frameAt(m, f));
      if (o) frames.push(o);
    }
    frames.push(...(await s.flush()));
    expect(frames.map((o) => Array.from(o.rotations))).toEqual(ref.frames.map((o) => Array.from(o.rotations)));
  }, 60_000);

  it('options: holdFrames beyond the lookahead adds latency; bad options are named', async () => {
    const m = clip30('test.bvh', 60);
    const bundle = await loadBundle(DEFAULT, { stream: true });
    const s = await createStreamRetargeter({ bundle, source: m.skeleton, target: tg, lookahead: 5, cleanFeet: { holdFrames: 12 } });
    expect([s.latencyFrames, s.networkFramesPerPush]).toEqual([12, 41]);
    expect((await streamAll(s, m, tg)).frames.length).toBe(60);
    await s.dispose();
    expect(() => createCopyStream({ source: m.skeleton, target: tg, cleanFeet: { holdFrames: -1 } })).toThrow(/holdFrames must be an integer >= 0/);
    expect(() => createCopyStream({ source: m.skeleton, target: tg, cleanFeet: { blendSeconds: NaN } })).toThrow(/option blendSeconds must be a number >= 0/);
  }, 60_000);
});

describe('stream clean-up: fixed memory', () => {
  it('30,000 frames through the copy stream with the clean-up: the heap does not grow with the count', async () => {
    const { setFlagsFromString } = await import('node:v8');
    const { runInNewContext } = await import('node:vm');
    setFlagsFromString('--expose_gc');
    const gc = runInNewContext('gc') as () => void;
    const m = clip30('test.bvh', 3000);
    const tg = presetRig('child').skeleton;
    const s = createCopyStream({ source: m.skeleton, target: tg, lookahead: 40, cleanFeet: true });
    const heap: number[] = [];
    let out = 0;
    for (let k = 0; k < 30_000; k++) {
      if (await s.push(frameAt(m, k % 3000))) out++;
      if (k % 3000 === 2999) { gc(); heap.push(process.memoryUsage().heapUsed); }
    }
    expect(out).toBe(30_000 - 40);
    console.log(`heap after 6000..30000 frames: ${heap.slice(1).map((h) => (h / 2 ** 20).toFixed(1)).join(' ')} MiB`);
    expect(heap[heap.length - 1] - heap[1]).toBeLessThan(2 * 2 ** 20); // kept per frame, the outputs alone would be 11 MB
    expect((await s.flush()).length).toBe(40);
  }, 300_000);
});

describe('tdcn-retarget stream --clean-feet', () => {
  it('copy with --lookahead 20: every frame out, feet within 0.5 cm of the floor or above, legs changed from the plain copy, a bad line reported and held', () => {
    const t = readFileSync(dataFile('test.bvh'), 'utf8').split(/\r?\n/);
    const ft = t.findIndex((l) => l.startsWith('Frame Time'));
    const lines = t.slice(ft + 1).filter((l) => l.trim()).slice(0, 150);
    lines[30] = lines[30].split(' ').slice(0, 7).join(' ');
    const input = [...t.slice(0, ft).map((l) => (l.startsWith('Frames:') ? 'Frames: 150' : l)), 'Frame Time: 0.03333333333333333', ...lines].join('\n') + '\n';
    const r = spawnSync(process.execPath, ['--import', 'tsx', join(ROOT, 'src/cli/main.ts'), 'stream', '--target', 'child', '--method', 'copy', '--lookahead', '20', '--clean-feet'],
      { input, encoding: 'utf8', cwd: ROOT });
    expect(r.status, r.stderr).toBe(0);
    expect(r.stderr).toMatch(/latency 20 frames, feet cleaned online/);
    expect(r.stderr).toMatch(/frame 30: expected \d+ values, got 7; the last good pose is used/);
    const out = importBvh(r.stdout).clip;
    expect(out.frameCount).toBe(150);
    // the source as the stream saw it (the bad line held as the last good pose), and the output's feet against its floor
    const held = [...lines]; held[30] = held[29];
    const src = importBvh([...t.slice(0, ft).map((l) => (l.startsWith('Frames:') ? 'Frames: 150' : l)), 'Frame Time: 0.03333333333333333', ...held].join('\n') + '\n').clip;
    expect(feetMetrics(src, out).depth).toBeLessThanOrEqual(0.5);
    // and the clean-up ran: without it the frames are the plain copy's, 20 frames sooner
    const plain = spawnSync(process.execPath, ['--import', 'tsx', join(ROOT, 'src/cli/main.ts'), 'stream', '--target', 'child', '--method', 'copy', '-q'],
      { input, encoding: 'utf8', cwd: ROOT });
    expect(plain.status, plain.stderr).toBe(0);
    const raw = importBvh(plain.stdout).clip;
    expect(raw.frameCount).toBe(150);
    expect(Array.from(raw.rotations).some((v, i) => Math.abs(v - out.rotations[i]) > 1e-3)).toBe(true);
  }, 60_000);
});

describe('RunningQuantile (the running floor)', () => {
  it('is the sorted-rank quantile of the samples so far, rounded up to its step, at every count', async () => {
    const { RunningQuantile } = await import('../src/math/running-quantile.js');
    const q = new RunningQuantile(0.05, 0.05);
    let seed = 7;
    const rnd = () => ((seed = (seed * 1103515245 + 12345) % 2 ** 31) / 2 ** 31);
    const xs: number[] = [];
    for (let n = 1; n <= 3000; n++) {
      const v = n < 40 ? 10 - n * 0.1 : 5 + 20 * rnd() ** 3; // a falling start, then a skewed spread
      xs.push(v); q.add(v);
      if (n % 37 === 0 || n < 50) {
        const exact = [...xs].sort((a, b) => a - b)[Math.floor(0.05 * (n - 1))];
        expect(q.value()).toBeGreaterThanOrEqual(exact - 1e-9);
        expect(q.value() - exact).toBeLessThanOrEqual(0.05 + 1e-9);
      }
    }
    // skipLowest 1: one low glitch does not become the floor of a few samples
    const g = new RunningQuantile(0.05, 0.05, 16384, 1);
    g.add(3.4); expect(g.value()).toBeCloseTo(3.45, 6);
    g.add(6.43); expect(g.value()).toBeGreaterThanOrEqual(6.43);
    for (let i = 0; i < 10; i++) g.add(6.5 + i * 0.01);
    expect(g.value()).toBeGreaterThanOrEqual(6.43);
    expect(g.value()).toBeLessThanOrEqual(6.48 + 1e-9);
    q.reset();
    expect(q.value()).toBeNaN();
    expect(() => new RunningQuantile(2)).toThrow(/q must be in 0..1/);
  });
});
