/**
 * `npm run eval:online-feet`: the stream's online foot clean-up (src/retarget/cleanfeet-online.ts) against the
 * offline clean-up (src/retarget/cleanfeet.ts) on held-out clips (docs/PERFORMANCE.md, "Online foot clean-up").
 *
 *   .venv/bin/python -m training evalset --config training/configs/cpu.json --out /tmp/evalset --per-pattern 1
 *   npm run eval:online-feet -- --sources /tmp/evalset [--model default|DIR] [--lookaheads 0,40] [--max-frames 300]
 *                               [--targets child,tall,...] [--json out.json]
 *
 * Every BVH file of the folder (read by importMotion; the first --max-frames (300) frames at 30 fps: a clip within
 * 0.1 % of 30 fps is taken as 30, any other is resampled) onto every preset target (but its own skeleton, as
 * `npm run evaluate`),
 * by the copy (createCopyStream) and the network (createStreamRetargeter, step engine), each at every lookahead:
 * - offline: the batch result (copyRetarget / the network's `retarget`) through cleanFeet with the source's
 *   contacts (retargetMotion's `cleanFeet`);
 * - online: the stream with `cleanFeet: true` (the clean-up holds min(lookahead, 18) frames, the network the rest).
 * Printed per method and lookahead: the mean foot skate (src/metrics footSkate, cm/s, over the source's contacts
 * of the whole clip) online and offline, their ratio (of the means, and the worst pair's), and the deepest
 * frame of a foot joint below the evaluation's target floor (floor(source) x hip-height ratio over the clip,
 * src/metrics targetFloor), online and offline.
 */
import { readFileSync, readdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { parseArgs } from 'node:util';
import {
  TARGET_PRESETS, createCopyStream, createRetargeter, createStreamRetargeter, footContacts, footSkate, height, hipHeight, importMotion, loadBundle,
  motionPositions, presetRig, resampleMotion, retargetMotion, targetFloor, type Motion, type Skeleton, type StreamRetargeter,
} from '../../src/index.js';
import { modelDirOf, sameSkeleton } from './evaluate.js';

const { values } = parseArgs({
  options: {
    sources: { type: 'string' }, model: { type: 'string' }, lookaheads: { type: 'string', default: '0,40' },
    'max-frames': { type: 'string', default: '300' }, targets: { type: 'string' }, json: { type: 'string' },
  },
});
if (!values.sources) throw new Error('eval:online-feet needs --sources DIR (python -m training evalset ... --out DIR)');
const LOOKAHEADS = values.lookaheads!.split(',').map(Number);
const MAX = Number(values['max-frames']);
const J = 22, FEET = [8, 9, 12, 13];

/** The clip at exactly 30 fps, at most MAX frames. */
function clip30(m: Motion): Motion {
  const c = Math.abs(m.fps / 30 - 1) <= 1e-3 ? { ...m, fps: 30 } : resampleMotion(m, 30);
  const F = Math.min(MAX, c.frameCount);
  return { ...c, frameCount: F, rotations: c.rotations.slice(0, F * J * 4), rootPositions: c.rootPositions.slice(0, F * 3) };
}

async function streamAll(s: StreamRetargeter, m: Motion, target: Skeleton): Promise<Motion> {
  const rot = new Float32Array(m.frameCount * J * 4), root = new Float32Array(m.frameCount * 3);
  const put = (o: { rotations: Float32Array; root: Float32Array; index: number } | null) => { if (o) { rot.set(o.rotations, o.index * J * 4); root.set(o.root, o.index * 3); } };
  for (let f = 0; f < m.frameCount; f++) put(await s.push({ rotations: m.rotations.subarray(f * J * 4, (f + 1) * J * 4), root: m.rootPositions.subarray(f * 3, f * 3 + 3) }));
  for (const o of await s.flush()) put(o);
  await s.dispose();
  return { skeleton: target, fps: m.fps, frameCount: m.frameCount, rotations: rot, rootPositions: root };
}

/** Deepest (cm, >= 0) any foot joint goes below floorT over frames `from`.., and the frame. */
function depth(p: Float32Array, floorT: number, from = 0): { d: number; f: number } {
  let d = 0, at = -1;
  for (let f = from; f < p.length / (J * 3); f++) for (const j of FEET) if (floorT - p[(f * J + j) * 3 + 1] > d) { d = floorT - p[(f * J + j) * 3 + 1]; at = f; }
  return { d, f: at };
}

const bundle = await loadBundle(modelDirOf(values.model), { stream: true });
const retargeter = await createRetargeter(bundle, { executionProviders: ['wasm'] });
const targets = values.targets ? values.targets.split(',') : TARGET_PRESETS.map((p) => p.name);
interface Row { clip: string; target: string; method: string; lookahead: number; latency: number; online: number; offline: number; depthOnline: number; depthFrame: number; depthAfter0: number; depthOffline: number }
const rows: Row[] = [];
const files = readdirSync(values.sources).filter((f) => /\.bvh$/i.test(f)).sort();
for (const file of files) {
  const src = await importMotion(new Uint8Array(readFileSync(join(values.sources, file))), { fileName: file });
  const c = clip30(src.clip);
  const sp = motionPositions(c);
  const contacts = footContacts(sp, height(c.skeleton), c.fps);
  for (const tname of targets) {
    const rig = presetRig(tname);
    if (sameSkeleton(rig.skeleton, c.skeleton)) continue; // as npm run evaluate
    const tg = rig.skeleton;
    const floorT = targetFloor(sp, hipHeight(tg) / hipHeight(c.skeleton));
    for (const method of ['copy', 'tdcn'] as const) {
      const off = (await retargetMotion(c, tg, { method, retargeter, cleanFeet: true })).motion;
      const po = motionPositions(off);
      for (const L of LOOKAHEADS) {
        const s = method === 'copy'
          ? createCopyStream({ source: c.skeleton, target: tg, fps: 30, lookahead: L, cleanFeet: true })
          : await createStreamRetargeter({ bundle, source: c.skeleton, target: tg, lookahead: L, cleanFeet: true });
        const latency = s.latencyFrames;
        const pn = motionPositions(await streamAll(s, c, tg));
        rows.push({
          clip: file, target: tname, method, lookahead: L, latency,
          online: footSkate(pn, contacts, 30).cmPerS, offline: footSkate(po, contacts, 30).cmPerS, depthOnline: depth(pn, floorT).d, depthFrame: depth(pn, floorT).f, depthAfter0: depth(pn, floorT, 1).d, depthOffline: depth(po, floorT).d,
        });
      }
    }
  }
  process.stderr.write(`${file}: ${c.frameCount} frames\n`);
}

const f2 = (x: number) => x.toFixed(2), f3 = (x: number) => x.toFixed(3);
console.log(`${files.length} clips x ${targets.length} presets (a clip's own skeleton left out: ${rows.length / 2 / LOOKAHEADS.length} pairs), first ${MAX} frames at 30 fps, model ${modelDirOf(values.model)}\n`);
console.log('| method | lookahead | latency (frames) | pairs | foot skate online / offline (cm/s) | ratio of means | worst pair ratio | worst depth below floor online / offline (cm) | online from frame 1 on (cm) |');
console.log('|---|---|---|---|---|---|---|---|---|');
for (const method of ['copy', 'tdcn']) {
  for (const L of LOOKAHEADS) {
    const r = rows.filter((x) => x.method === method && x.lookahead === L);
    const on = r.reduce((a, x) => a + x.online, 0) / r.length, off = r.reduce((a, x) => a + x.offline, 0) / r.length;
    const worst = r.reduce((w, x) => (x.offline > 0 && x.online / x.offline > w.v ? { v: x.online / x.offline, x } : w), { v: 0, x: r[0] });
    const dOn = Math.max(...r.map((x) => x.depthOnline)), dOff = Math.max(...r.map((x) => x.depthOffline));
    const deep = r.find((x) => x.depthOnline === dOn)!, d1 = Math.max(...r.map((x) => x.depthAfter0));
    console.log(`| ${method} | ${L} | ${r[0].latency} | ${r.length} | ${f2(on)} / ${f2(off)} | ${f3(on / off)} | ${f3(worst.v)} (${worst.x.clip}, ${worst.x.target}) | ${f3(dOn)} (${deep.clip}, ${deep.target}, frame ${deep.depthFrame}) / ${f3(dOff)} | ${f3(d1)} |`);
  }
}
if (values.json) writeFileSync(values.json, JSON.stringify({ lookaheads: LOOKAHEADS, maxFrames: MAX, rows }, null, 1) + '\n');
