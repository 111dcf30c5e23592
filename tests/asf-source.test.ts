/**
 * The ASF/AMC reader (src/asf/): small pairs written here with known answers (a two-bone chain turned 90
 * degrees, axis frames, the dof order, units, radians, the root), every malformed kind (one AsfError naming the
 * file and line each), the CLI on a written pair, and the real CMU files where they are present
 * (`../shared/data/cmu-asfamc`, never copied into the repository): 01_01.amc against CMU's own BVH conversion
 * 01_01.bvh (.cache/data).
 */
import { describe, expect, it } from 'vitest';
import { existsSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { readAsfAmc, AMC_DEFAULT_FPS } from '../src/asf/read.js';
import { AsfError } from '../src/asf/errors.js';
import { importAsfAmc } from '../src/source/asf.js';
import { importMotion } from '../src/source/import.js';
import { forwardKinematics, motionPositions } from '../src/math/fk.js';
import { parseBvh } from '../src/bvh/parse.js';
import { bvhToMotion } from '../src/bvh/motion.js';
import { UNIT_SCALE } from '../src/bvh/units.js';
import type { Motion } from '../src/types.js';
import { cliMain, ROOT } from './helpers/cli.js';
import { DATA_DIR } from './helpers/data.js';

interface BoneSpec { name: string; dir: string; len: number; axis?: string; dof?: string; limits?: string[] }

/** An ASF text (CRLF line ends, as CMU's) of `bones` hung by `hierarchy` lines. */
function asfText(bones: BoneSpec[], hierarchy: string[], o: { length?: number; angle?: string; root?: string[] } = {}): string {
  const lines = ['# written by tests/asf-source.test.ts', ':version 1.10', ':name test', ':units', '  mass 1.0', `  length ${o.length ?? 1}`,
    `  angle ${o.angle ?? 'deg'}`, ':documentation', '  a test skeleton', ':root',
    ...(o.root ?? ['   order TX TY TZ RX RY RZ', '   axis XYZ', '   position 0 0 0', '   orientation 0 0 0']), ':bonedata'];
  bones.forEach((b, i) => {
    lines.push('  begin', `     id ${i + 1}`, `     name ${b.name}`, `     direction ${b.dir}`, `     length ${b.len}`, `     axis ${b.axis ?? '0 0 0 XYZ'}`);
    if (b.dof) lines.push(`    dof ${b.dof}`);
    if (b.limits) lines.push(`    limits ${b.limits[0]}`, ...b.limits.slice(1).map((l) => `           ${l}`));
    lines.push('  end');
  });
  lines.push(':hierarchy', '  begin', ...hierarchy.map((h) => `    ${h}`), '  end');
  return lines.join('\r\n') + '\r\n';
}

/** An AMC text: frames of `bone values...` lines. */
function amcText(frames: string[][], header = [':FULLY-SPECIFIED', ':DEGREES']): string {
  const lines = ['#!OML:ASF test.asf', ...header];
  frames.forEach((f, i) => lines.push(String(i + 1), ...f));
  return lines.join('\r\n') + '\r\n';
}

/** A chain root -> a (dir, dof) -> b (along +x, no dof); one frame. */
function chain(a: Partial<BoneSpec>, values: string, o: Parameters<typeof asfText>[2] = {}) {
  const asf = asfText([{ name: 'a', dir: '0 1 0', len: 10, dof: 'rz', ...a }, { name: 'b', dir: '1 0 0', len: 5 }], ['root a', 'a b'], o);
  const amc = amcText([['root 0 0 0 0 0 0', `a ${values}`]]);
  return readAsfAmc(asf, amc, { fileName: 'chain.amc', asfName: 'chain.asf' });
}

/** World positions `[J][3]` of frame f and the world End Site of each leaf. */
function world(m: Motion, f = 0): { joints: number[][]; ends: (number[] | null)[] } {
  const J = m.skeleton.names.length;
  const { positions, globals } = forwardKinematics(m.skeleton.parents, m.skeleton.offsets, m.rotations, m.rootPositions);
  const joints = Array.from({ length: J }, (_, j) => Array.from(positions.subarray((f * J + j) * 3, (f * J + j) * 3 + 3)));
  const ends = m.skeleton.endSites!.map((e, j) => {
    if (!e) return null;
    const q = globals.subarray((f * J + j) * 4, (f * J + j) * 4 + 4);
    const [w, x, y, z] = q, [vx, vy, vz] = e;
    // v + 2w(u x v) + 2u x (u x v)
    const tx = 2 * (y * vz - z * vy), ty = 2 * (z * vx - x * vz), tz = 2 * (x * vy - y * vx);
    return [joints[j][0] + vx + w * tx + (y * tz - z * ty), joints[j][1] + vy + w * ty + (z * tx - x * tz), joints[j][2] + vz + w * tz + (x * ty - y * tx)];
  });
  return { joints, ends };
}

const close = (a: number[] | null, b: number[], tol = 1e-4) => {
  expect(a).not.toBeNull();
  for (let k = 0; k < 3; k++) expect(Math.abs(a![k] - b[k]), `${a} vs ${b}`).toBeLessThan(tol);
};
const IN = 2.54;

describe('ASF/AMC: known answers', () => {
  it('a two-bone chain turned 90 degrees about z: joints at the bones\' starts, the leaf\'s end as End Site', () => {
    const r = chain({}, '90');
    expect(r.format).toBe('asf-amc');
    expect(r.motion.skeleton.names).toEqual(['root', 'a', 'b']);
    expect(Array.from(r.motion.skeleton.parents)).toEqual([-1, 0, 1]);
    // joint a sits at the root (the root's children start there), b at a's end; offsets are the parent bone's vector
    expect(Array.from(r.motion.skeleton.offsets)).toEqual([0, 0, 0, 0, 0, 0, 0, 10 * IN, 0].map((x) => Math.fround(x)));
    const { joints, ends } = world(r.motion);
    close(joints[1], [0, 0, 0]);
    close(joints[2], [-10 * IN, 0, 0]); // Rz(90) (0, 10, 0) = (-10, 0, 0) inch
    close(ends[2], [-10 * IN, 5 * IN, 0]); // b (no dof) turns with a: Rz(90) (5, 0, 0) = (0, 5, 0)
    expect(r.motion.fps).toBe(AMC_DEFAULT_FPS);
    expect(r.unitsChoice).toMatchObject({ units: 'inch', scale: IN, detected: false });
    expect(r.warnings).toEqual([]);
  });

  it('the axis frame C: a dof rx in a frame turned 90 degrees about z rotates about world y (L = C M C^-1)', () => {
    const r = chain({ dir: '1 0 0', axis: '0 0 90 XYZ', dof: 'rx' }, '90');
    close(world(r.motion).joints[2], [0, 0, -10 * IN]); // Ry(90) (10, 0, 0) = (0, 0, -10)
    // without the frame the same value turns about world x and leaves a bone along x where it is
    close(world(chain({ dir: '1 0 0', dof: 'rx' }, '90').motion).joints[2], [10 * IN, 0, 0]);
  });

  it('the dof order is the order of application: dof rx rz = Rz * Rx (x first), dof rz rx = Rx * Rz', () => {
    close(world(chain({ dof: 'rx rz' }, '90 90').motion).joints[2], [0, 0, 10 * IN]); // Rz Rx (0,1,0) = Rz (0,0,1)
    close(world(chain({ dof: 'rz rx' }, '90 90').motion).joints[2], [-10 * IN, 0, 0]); // Rx Rz (0,1,0) = Rx (-1,0,0)
  });

  it('the axis angles are about x, y, z and the order says which comes first: 90 90 0 XYZ is Ry(90) Rx(90), ZYX Rx(90) Ry(90)', () => {
    // C = Ry Rx (XYZ: x first); L = C Rz(90) C^-1 turns about C z = Ry Rx z = Ry (0,-1,0) = (0,-1,0): a bone along x goes to (0,0,1)
    close(world(chain({ dir: '1 0 0', axis: '90 90 0 XYZ', dof: 'rz' }, '90').motion).joints[2], [0, 0, 10 * IN]);
    // C = Rx Ry (ZYX: y before x): C z = Rx Ry (0,0,1) = Rx (1,0,0) = (1,0,0): turning about x leaves the bone
    close(world(chain({ dir: '1 0 0', axis: '90 90 0 ZYX', dof: 'rz' }, '90').motion).joints[2], [10 * IN, 0, 0]);
    // the first angle is about x whatever the order: C = Rx(90), C z = (0,-1,0), so again (0,0,1) (not about z: (0,1,0))
    close(world(chain({ dir: '1 0 0', axis: '90 0 0 ZYX', dof: 'rz' }, '90').motion).joints[2], [0, 0, 10 * IN]);
  });

  it('units: length 0.45 is the CMU unit, length 1 inches, given units replace them', () => {
    const cmu = chain({}, '0', { length: 0.45 });
    expect(cmu.unitsChoice).toMatchObject({ units: 'cmu', scale: UNIT_SCALE.cmu });
    expect(cmu.motion.skeleton.offsets[7]).toBeCloseTo(10 * UNIT_SCALE.cmu, 4);
    const asf = asfText([{ name: 'a', dir: '0 1 0', len: 10 }], ['root a']);
    const given = readAsfAmc(asf, amcText([['root 1 2 3 0 0 0']]), { fileName: 'x.amc', units: 'cm' });
    expect(given.unitsChoice).toMatchObject({ units: 'cm', scale: 1, detected: false });
    expect(Array.from(given.motion.rootPositions)).toEqual([1, 2, 3]);
    expect(given.motion.skeleton.endSites![1]).toEqual(Float32Array.of(0, 10, 0));
    const other = chain({}, '0', { length: 2 });
    expect(other.unitsChoice.scale).toBeCloseTo(IN / 2, 12);
    expect(other.unitsChoice.reason).toMatch(/1\/2 inch/);
  });

  it('radians in the ASF (axis) and the AMC (:RADIANS), and the fps option', () => {
    const asf = asfText([{ name: 'a', dir: '1 0 0', len: 10, axis: `0 0 ${Math.PI / 2} XYZ`, dof: 'rx' }, { name: 'b', dir: '1 0 0', len: 5 }], ['root a', 'a b'], { angle: 'rad' });
    const r = readAsfAmc(asf, amcText([['root 0 0 0 0 0 0', `a ${Math.PI / 2}`]], [':FULLY-SPECIFIED', ':RADIANS']), { fileName: 'r.amc', fps: 30 });
    close(world(r.motion).joints[2], [0, 0, -10 * IN]);
    expect(r.motion.fps).toBe(30);
    // no :DEGREES/:RADIANS: the ASF's angle unit
    const r2 = readAsfAmc(asf, amcText([['root 0 0 0 0 0 0', `a ${Math.PI / 2}`]], [':FULLY-SPECIFIED']), { fileName: 'r.amc' });
    close(world(r2.motion).joints[2], [0, 0, -10 * IN]);
  });

  it('the root: translation from its order, rotation C M C^-1, any order', () => {
    const asf = asfText([{ name: 'a', dir: '0 1 0', len: 10 }], ['root a'], { root: ['order RZ TY TX TZ', 'axis XYZ', 'position 7 8 9', 'orientation 0 0 0'] });
    const r = readAsfAmc(asf, amcText([['root 90 2 1 3'], ['root 0 5 4 6']]), { fileName: 'root.amc' });
    expect(Array.from(r.motion.rootPositions)).toEqual([1, 2, 3, 4, 5, 6].map((x) => Math.fround(x * IN)));
    close(world(r.motion, 0).ends[1], [(1 - 10) * IN, 2 * IN, 3 * IN]);
    const tOnly = asfText([{ name: 'a', dir: '0 1 0', len: 10 }], ['root a'], { root: ['order TX TZ', 'axis XYZ', 'position 7 8 9', 'orientation 0 0 0'] });
    expect(Array.from(readAsfAmc(tOnly, amcText([['root 1 3']]), { fileName: 'x.amc', units: 'cm' }).motion.rootPositions)).toEqual([1, 8, 3]);
  });

  it('limits spanning lines, bones in any hierarchy order, several children of one bone', () => {
    const asf = asfText([
      { name: 'hub', dir: '0 1 0', len: 2, dof: 'rx ry rz', limits: ['(-10 10)', '(-inf inf)', '(-30.0 30.0)'] },
      { name: 'left', dir: '1 0 0', len: 3, dof: 'rz', limits: ['(-90 90)'] }, { name: 'right', dir: '-1 0 0', len: 3 },
    ], ['hub left right', 'root hub']);
    const r = readAsfAmc(asf, amcText([['root 0 0 0 0 0 0', 'hub 0 0 0', 'left 0']]), { fileName: 'x.amc', units: 'cm' });
    expect(r.motion.skeleton.names).toEqual(['root', 'hub', 'left', 'right']);
    const { joints, ends } = world(r.motion);
    close(joints[2], [0, 2, 0]);
    close(joints[3], [0, 2, 0]);
    close(ends[2], [3, 2, 0]);
    close(ends[3], [-3, 2, 0]);
    expect(r.warnings).toEqual([]);
  });
});

describe('ASF/AMC: malformed pairs (one AsfError naming the file and line)', () => {
  const good = asfText([{ name: 'a', dir: '0 1 0', len: 10, dof: 'rx rz' }, { name: 'b', dir: '1 0 0', len: 5, dof: 'ry' }], ['root a', 'a b']);
  const frame = ['root 0 0 0 0 0 0', 'a 1 2', 'b 3'];
  const read = (amc: string, asf = good) => () => readAsfAmc(asf, amc, { fileName: 'bad.amc', asfName: 'skel.asf' });
  const fails = (fn: () => unknown, re: RegExp) => {
    let err: unknown;
    try { fn(); } catch (e) { err = e; }
    expect(err).toBeInstanceOf(AsfError);
    expect((err as Error).message).toMatch(re);
  };
  it('a bone missing from a frame', () => fails(read(amcText([['root 0 0 0 0 0 0', 'a 1 2'], frame])), /^bad\.amc:4: frame 1 \(line 4\) lacks b$/));
  it('an unknown bone', () => fails(read(amcText([[...frame, 'tail 1']])), /^bad\.amc:8: unknown bone 'tail' \(not in skel\.asf\)/));
  it('too few and too many values', () => {
    fails(read(amcText([['root 0 0 0 0 0 0', 'a 1', 'b 3']])), /^bad\.amc:6: bone 'a' has 2 dofs \(rx rz\) in skel\.asf, the line gives 1 value$/);
    fails(read(amcText([['root 0 0 0 0 0 0 0', 'a 1 2', 'b 3']])), /^bad\.amc:5: bone 'root' has 6 dofs \(tx ty tz rx ry rz\) in skel\.asf, the line gives 7 values/);
  });
  it('NaN and words where numbers belong', () => {
    fails(read(amcText([['root 0 0 0 0 0 0', 'a 1 NaN', 'b 3']])), /^bad\.amc:6: bone 'a' value 2: 'NaN' is not a finite number/);
    fails(read(amcText([['root 0 0 0 0 0 0', 'a 1 2', 'b 1e999']])), /^bad\.amc:7: bone 'b' value 1: '1e999'/);
    fails(() => readAsfAmc(good.replace('length 10', 'length ten'), amcText([frame]), { fileName: 'x.amc', asfName: 'skel.asf' }), /^skel\.asf:\d+: bone length: 'ten' is not a finite number/);
  });
  it('a truncated AMC (the last frame cut short) and a truncated ASF', () => {
    const amc = amcText([frame, frame]);
    fails(read(amc.slice(0, amc.lastIndexOf('a 1 2'))), /^bad\.amc:9: frame 2 \(line 8\) lacks a, b \(the file ends there: is it truncated\?\)/);
    fails(read(amc.slice(0, amc.lastIndexOf('b 3') + 1)), /^bad\.amc:11: bone 'b' has 1 dof \(ry\) in skel\.asf, the line gives 0 values/);
    fails(read(amcText([])), /^bad\.amc: the AMC has no frames/);
    fails(read(amcText([frame]), good.slice(0, good.indexOf('length 5'))), /^skel\.asf:\d+: the file ends inside the bone block begun here/);
    fails(read(amcText([frame]), good.slice(0, good.indexOf(':hierarchy'))), /^skel\.asf: the ASF has no :hierarchy section \(is it truncated\?\)/);
  });
  it('an AMC given without its ASF (as the ASF), and the pair the wrong way round', () => {
    const amc = amcText([frame]);
    fails(() => readAsfAmc(amc, amc, { fileName: 'bad.amc', asfName: 'clip.amc' }), /^clip\.amc:2: this is an AMC motion, not an ASF skeleton/);
    fails(() => readAsfAmc(good, good, { fileName: 'skel2.asf', asfName: 'skel.asf' }), /^skel2\.asf:\d+: this is an ASF skeleton, not an AMC motion/);
  });
  it('importMotion given one half names importAsfAmc', async () => {
    await expect(importMotion(new TextEncoder().encode(amcText([frame])), { fileName: 'lone.amc' })).rejects.toThrow(/lone\.amc: is an ASF\/AMC file: read the pair with importAsfAmc\(asf, amc\)/);
    await expect(importMotion(new TextEncoder().encode(good), { fileName: 'lone.asf' })).rejects.toThrow(/importAsfAmc/);
  });
  it('ASF errors: unknown names in the hierarchy, a bone hung twice, a bone off the tree, bad dofs, bone translations', () => {
    const amc = amcText([frame]);
    fails(read(amc, good.replace('a b\r\n', 'a c\r\n')), /^skel\.asf:\d+: hierarchy: unknown bone 'c' \(not in :bonedata\)/);
    fails(read(amc, good.replace('a b\r\n', 'a b\r\n    root b\r\n')), /hierarchy: bone 'b' already hangs from 'a'/);
    fails(read(amc, good.replace('    a b\r\n', '')), /^skel\.asf:\d+: bone 'b' is not connected to the root in :hierarchy/);
    fails(read(amc, good.replace('dof ry', 'dof ry rw')), /^skel\.asf:\d+: bone 'b' dof: unknown degree of freedom 'rw'/);
    fails(read(amc, good.replace('dof ry', 'dof tx')), /^skel\.asf:\d+: bone 'b' has dof tx: bones that translate or stretch are not supported/);
    fails(read(amc, good.replace('axis 0 0 0 XYZ', 'axis 0 0 0 XXY')), /bone axis: expected an axis order like XYZ, got 'XXY'/);
    fails(read(amc, good.replace('  angle deg', '  angle grad')), /units angle must be deg or rad/);
  });
  it('a bone line before the first frame number, a repeated bone', () => {
    fails(read(amcText([frame]).replace('\r\n1\r\n', '\r\n')), /^bad\.amc:4: expected a frame number before the bone values, got 'root'/);
    fails(read(amcText([[...frame, 'b 4']])), /^bad\.amc:8: bone 'b' appears twice in frame 1/);
  });
  it('non-consecutive frame numbers are read in file order with a warning', () => {
    const r = readAsfAmc(good, amcText([frame, frame]).replace('\r\n2\r\n', '\r\n5\r\n'), { fileName: 'gap.amc' });
    expect(r.motion.frameCount).toBe(2);
    expect(r.warnings).toEqual(['gap.amc:8: frame 5 follows frame 1 (frames are read in file order)']);
  });
});

/** A CMU-named humanoid ASF (0.45 length units) and an AMC of three frames. */
function humanoidPair(): { asf: string; amc: string } {
  const bones: BoneSpec[] = [];
  const hier: string[] = [];
  const leg = (s: string, x: number) => {
    bones.push({ name: `${s}hipjoint`, dir: `${x} -1 0`, len: 1.5 }, { name: `${s}femur`, dir: '0 -1 0', len: 7, dof: 'rx ry rz' },
      { name: `${s}tibia`, dir: '0 -1 0', len: 7, dof: 'rx' }, { name: `${s}foot`, dir: '0 -0.3 1', len: 2, dof: 'rx rz' }, { name: `${s}toes`, dir: '0 0 1', len: 1 });
    hier.push(`${s}hipjoint ${s}femur`, `${s}femur ${s}tibia`, `${s}tibia ${s}foot`, `${s}foot ${s}toes`);
  };
  const arm = (s: string, x: number) => {
    bones.push({ name: `${s}clavicle`, dir: `${x} 0.3 0`, len: 3, dof: 'ry rz' }, { name: `${s}humerus`, dir: `${x} 0 0`, len: 5, dof: 'rx ry rz' },
      { name: `${s}radius`, dir: `${x} 0 0`, len: 3.5, dof: 'rx' }, { name: `${s}wrist`, dir: `${x} 0 0`, len: 1.5, dof: 'ry' }, { name: `${s}hand`, dir: `${x} 0 0`, len: 0.7, dof: 'rx rz' });
    hier.push(`${s}clavicle ${s}humerus`, `${s}humerus ${s}radius`, `${s}radius ${s}wrist`, `${s}wrist ${s}hand`);
  };
  leg('l', 0.5); leg('r', -0.5);
  bones.push({ name: 'lowerback', dir: '0 1 0', len: 2, dof: 'rx ry rz' }, { name: 'upperback', dir: '0 1 0', len: 2, dof: 'rx ry rz' },
    { name: 'thorax', dir: '0 1 0', len: 2, dof: 'rx ry rz' }, { name: 'lowerneck', dir: '0 1 0', len: 1.7, dof: 'rx ry rz' },
    { name: 'upperneck', dir: '0 1 0', len: 1.7, dof: 'rx ry rz' }, { name: 'head', dir: '0 1 0', len: 1.7, dof: 'rx ry rz' });
  arm('l', 1); arm('r', -1);
  hier.unshift('root lhipjoint rhipjoint lowerback');
  hier.push('lowerback upperback', 'upperback thorax', 'thorax lowerneck lclavicle rclavicle', 'lowerneck upperneck', 'upperneck head');
  const asf = asfText(bones, hier, { length: 0.45 });
  const line = (b: BoneSpec, f: number) => `${b.name} ${b.dof!.split(' ').map((_, k) => ((f * 7 + k * 3) % 11) - 5).join(' ')}`;
  const frames = [0, 1, 2].map((f) => [`root 0 17 ${f} 0 ${f * 10} 0`, ...bones.filter((b) => b.dof).map((b) => line(b, f))]);
  return { asf, amc: amcText(frames) };
}

describe('ASF/AMC: cut and damaged files fail with an AsfError, nothing else', () => {
  it('every cut of the ASF and of the AMC, and 2000 damaged characters', () => {
    const { asf, amc } = humanoidPair();
    const other: string[] = [];
    const attempt = (a: string, m: string, what: string) => {
      try { readAsfAmc(a, m, { fileName: 'c.amc', asfName: 's.asf' }); } catch (e) { if (!(e instanceof AsfError)) other.push(`${what}: ${(e as Error).message}`); }
    };
    for (let cut = 0; cut < asf.length; cut += 3) attempt(asf.slice(0, cut), amc, `asf cut ${cut}`);
    for (let cut = 0; cut < amc.length; cut += 3) attempt(asf, amc.slice(0, cut), `amc cut ${cut}`);
    let seed = 7;
    const rnd = () => (seed = (seed * 1103515245 + 12345) % 2 ** 31) / 2 ** 31;
    for (let k = 0; k < 2000; k++) {
      const inAsf = rnd() < 0.5, s = inAsf ? asf : amc, i = Math.floor(rnd() * s.length);
      const t = s.slice(0, i) + ' #:()x-1e999\n,'[Math.floor(rnd() * 14)] + s.slice(i + 1);
      attempt(inAsf ? t : asf, inAsf ? amc : t, `damage at ${i} of the ${inAsf ? 'ASF' : 'AMC'}`);
    }
    expect(other).toEqual([]);
  });
});

describe('ASF/AMC through the CLI (a written pair)', () => {
  const dir = mkdtempSync(join(tmpdir(), 'tdcn-asf-'));
  it('inspect CLIP.amc --asf SKEL.asf and SKEL.asf --amc CLIP.amc read the same; errors name the half that is missing', async () => {
    const { asf, amc: clip } = humanoidPair();
    writeFileSync(join(dir, 'subject.asf'), asf);
    writeFileSync(join(dir, 'clip.amc'), clip);
    const a = await cliMain('inspect', join(dir, 'clip.amc'), '--asf', join(dir, 'subject.asf'), '--json');
    expect(a.stderr).toBe('');
    expect(a.code).toBe(0);
    const b = await cliMain('inspect', join(dir, 'subject.asf'), '--amc', join(dir, 'clip.amc'), '--json');
    expect(b.stdout).toBe(a.stdout);
    const info = JSON.parse(a.stdout);
    expect(info).toMatchObject({ format: 'asf-amc', frames: 3, fps: 120, units: 'cmu', virtual: [], file: join(dir, 'clip.amc') });
    expect(info.mapping).toMatchObject({ Hips: 'root', LeftLeg: 'ltibia', LeftForeArm: 'lradius', LeftHand: 'lwrist', Spine2: 'thorax', Head: 'head' });
    // an AMC alone takes the one .asf in its folder, and says so
    const c = await cliMain('inspect', join(dir, 'clip.amc'), '--json');
    expect(c.stdout).toBe(a.stdout);
    expect(c.stderr).toMatch(/clip\.amc: skeleton .*subject\.asf \(the one \.asf in its folder; --asf to choose another\)/);
    const d = await cliMain('inspect', join(dir, 'subject.asf'));
    expect(d.code).toBe(1);
    expect(d.stderr).toMatch(/subject\.asf: is an ASF skeleton, which holds no motion; give its clip with --amc CLIP\.amc/);
    const out = join(dir, 'clip.json');
    const e = await cliMain('canonical', join(dir, 'clip.amc'), '--asf', join(dir, 'subject.asf'), '--out', out);
    expect(e.code, e.stderr).toBe(0);
    expect(JSON.parse(readFileSync(out, 'utf8'))).toMatchObject({ frames: 3, fps: 120, units: 'cmu' });
    writeFileSync(join(dir, 'broken.amc'), clip.replace('ltibia', 'lknee'));
    const f = await cliMain('inspect', join(dir, 'broken.amc'), '--asf', join(dir, 'subject.asf'));
    expect(f.code).toBe(1);
    expect(f.stderr).toMatch(/^tdcn-retarget: .*broken\.amc:\d+: unknown bone 'lknee' \(not in .*subject\.asf\)\n$/);
  });
});

/** `../shared/data/cmu-asfamc` seen from the repository (a checkout in /work/main or a worktree below /work/wt). */
const CMU_DIR = [resolve(ROOT, '..', 'shared', 'data', 'cmu-asfamc'), resolve(ROOT, '..', '..', 'shared', 'data', 'cmu-asfamc')].find((d) => existsSync(d));
const BVH_01_01 = join(DATA_DIR, '01_01.bvh');

describe('ASF/AMC: the CMU files (../shared/data/cmu-asfamc) against CMU\'s BVH conversion', () => {
  it('finds the CMU ASF/AMC files', () => {
    if (!CMU_DIR) console.warn('../shared/data/cmu-asfamc is absent: the CMU ASF/AMC tests below do not run');
    if (CMU_DIR && !existsSync(BVH_01_01)) console.warn(`${BVH_01_01} is missing (python -m training fetch): 01_01.amc is not compared with the BVH`);
    expect(true).toBe(true);
  });
  it.runIf(CMU_DIR && existsSync(BVH_01_01))('01_01.amc: the BVH\'s frames 2.. and world positions (BVH: no thorax and wrist length)', async () => {
    const dir = join(CMU_DIR!, '01');
    const t0 = performance.now();
    const src = await importAsfAmc(readFileSync(join(dir, '01.asf')), readFileSync(join(dir, '01_01.amc')), { fileName: '01_01.amc', asfName: '01.asf' });
    const ms = performance.now() - t0;
    console.log(`01_01.amc: ${src.fileMotion.frameCount} frames read and canonicalised in ${ms.toFixed(0)} ms`);
    expect(src.warnings).toEqual([]);
    expect(src.rig.report.virtual).toEqual([]);
    expect(src.rig.report.collapsed).toEqual(['lhipjoint', 'rhipjoint', 'upperneck']);
    const bm = bvhToMotion(parseBvh(readFileSync(BVH_01_01, 'utf8'), { fileName: '01_01.bvh' }), { units: 'cmu' }).motion;
    const am = src.fileMotion;
    // The BVH conversion puts a pose of its own in front of the AMC's frames (hips and shoulders at +-17 and +-5
    // degrees, the rest zero): one frame more, and BVH frame f + 1 is AMC frame f.
    expect(bm.frameCount).toBe(am.frameCount + 1);
    const J = am.skeleton.names.length;
    expect(bm.skeleton.names.length).toBe(J); // the same joints in the same order (LHipJoint = lhipjoint, ...)
    const worst = (m: Motion) => {
      const pa = motionPositions(m), pb = motionPositions(bm), w = new Float64Array(J);
      for (let f = 0; f < am.frameCount; f++) for (let j = 0; j < J; j++) {
        const a = (f * J + j) * 3, b = ((f + 1) * J + j) * 3;
        w[j] = Math.max(w[j], Math.hypot(pa[a] - pb[b], pa[a + 1] - pb[b + 1], pa[a + 2] - pb[b + 2]));
      }
      return w;
    };
    const names = am.skeleton.names;
    const above = (j: number, bone: string) => { for (let p = am.skeleton.parents[j]; p >= 0; p = am.skeleton.parents[p]) if (names[p] === bone) return true; return false; };
    const asIs = worst(am);
    names.forEach((n, j) => {
      const hangs = above(j, 'thorax');
      if (!hangs) expect(asIs[j], n).toBeLessThan(0.1); // legs, hips, spine: the same to 0.1 cm
      else expect(asIs[j], n).toBeGreaterThan(11); // the neck and arms: the BVH drops the thorax's 2.065 units = 11.66 cm
    });
    // With the thorax and wrist bones made zero-length as the BVH conversion writes them, every joint agrees.
    const flat = { ...am, skeleton: { ...am.skeleton, offsets: am.skeleton.offsets.slice() } };
    names.forEach((_, j) => { if (['thorax', 'lwrist', 'rwrist'].includes(names[am.skeleton.parents[j]] ?? '')) flat.skeleton.offsets.fill(0, j * 3, j * 3 + 3); });
    const w = worst(flat);
    console.log(`01_01.amc vs 01_01.bvh: worst joint ${Math.max(...w).toFixed(4)} cm (thorax/wrist lengths zeroed), legs/spine ${Math.max(...names.map((_, j) => (above(j, 'thorax') ? 0 : asIs[j]))).toFixed(4)} cm as read`);
    for (let j = 0; j < J; j++) expect(w[j], names[j]).toBeLessThan(0.1);
  });
  it.runIf(CMU_DIR)('every CMU clip reads with the 22 joints mapped', async () => {
    for (const subject of ['01', '02', '03']) {
      const asf = readFileSync(join(CMU_DIR!, subject, `${subject}.asf`));
      const amc = readFileSync(join(CMU_DIR!, subject, `${subject}_01.amc`));
      const src = await importAsfAmc(asf, amc, { fileName: `${subject}_01.amc`, asfName: `${subject}.asf` });
      expect(src.rig.report.virtual, subject).toEqual([]);
      expect(src.unitsChoice.units).toBe('cmu');
    }
  });
});
