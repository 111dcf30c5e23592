/**
 * An animated ASCII FBX 7.4 file written from a motion in the library's conventions (tests of the FBX reader
 * against the motion it was made from). Written from scratch, like tests/helpers/fbx.ts.
 *
 * Each joint is a LimbNode whose Lcl Translation is its offset (file units = cm / unitScaleFactor). A joint
 * may carry a PreRotation, a PostRotation and a RotationOrder (FBX enum 0..5 = XYZ, XZY, YZX, YXZ, ZXY, ZYX,
 * the order the rotations are applied in); its node rotation is then Pre * R(euler) * Post^-1, so the writer
 * keys euler = R^-1(Pre^-1 * q * Post) and sets the static Lcl Rotation to the same of q = identity: at rest
 * every node is world-aligned, the library's rest. The root gets T and R curves; a non-root joint gets a T
 * curve when the motion's translations move it. Keys: one per frame at f / fps seconds (FBX ticks).
 */
import type { Motion } from '../../src/types.js';
import { qconj, qfromEulerDeg, qmul, qrot, qtoEulerDeg, type Quat } from '../../src/math/quat.js';

/** FBX ticks per second. */
export const FBX_KTIME = 46186158000;
const FBX_ORDERS = ['XYZ', 'XZY', 'YZX', 'YXZ', 'ZXY', 'ZYX'];

/** Options of {@link makeAnimatedFbx}. */
export interface AnimatedFbxOptions {
  /** Per joint name: PreRotation (degrees, FBX XYZ order). */
  preRotation?: Record<string, [number, number, number]>;
  /** Per joint name: PostRotation (degrees, FBX XYZ order). */
  postRotation?: Record<string, [number, number, number]>;
  /** Per joint name: FBX RotationOrder enum (0 = XYZ, the default). */
  rotationOrder?: Record<string, number>;
  /** cm per file unit (GlobalSettings UnitScaleFactor; default 1). */
  unitScaleFactor?: number;
  /** Names of the animation stacks; each holds the same motion (default ['Take 001']). */
  stacks?: string[];
  /** Keep only the first N frames (1 makes a zero-length clip). */
  frames?: number;
  /** Replace one rotation key value by `nan`. */
  nanKey?: boolean;
  /** Name prefix of every joint (e.g. 'mixamorig:'). */
  prefix?: string;
  /**
   * 'Z': write the file Z-up (UpAxis 2, FrontAxis 1 sign -1, as 3ds Max does): the root's keys and rest
   * carry R = +90 degrees about X, so the file's world is R times the motion's (default 'Y').
   */
  upAxis?: 'Y' | 'Z';
  /**
   * Per joint name: the node pose's rotation (FBX XYZ degrees, the static Lcl Rotation) when it is not the
   * rest; the keys are unchanged, so only a joint's pose without animation (and the rest read from it) moves.
   */
  nodePose?: Record<string, [number, number, number]>;
  /** Write a BindPose Pose node holding the rest (world-aligned joints at the offsets' chain from frame 0's root). */
  bindPose?: boolean;
}

const fmt = (v: number) => (Number.isNaN(v) ? 'nan' : String(+v.toFixed(6)));
const arr = (name: string, values: number[], ind: string) => `${ind}${name}: *${values.length} {\n${ind}\ta: ${values.map(fmt).join(',')}\n${ind}}`;
const deg3 = (e: [number, number, number]): Quat => qfromEulerDeg('ZYX', [e[2], e[1], e[0]]); // FBX XYZ = Rz Ry Rx

/** Rotation of FBX euler angles (x, y, z degrees) in FBX order `order`. */
export function fbxEulerToQuat(order: number, xyz: [number, number, number]): Quat {
  const lib = FBX_ORDERS[order].split('').reverse().join(''); // applied first = rightmost factor
  return qfromEulerDeg(lib, lib.split('').map((a) => xyz['XYZ'.indexOf(a)]));
}

/** FBX euler angles (x, y, z degrees) of a rotation in FBX order `order`. */
export function quatToFbxEuler(order: number, q: Quat): [number, number, number] {
  const lib = FBX_ORDERS[order].split('').reverse().join('');
  const a = qtoEulerDeg(lib, q);
  const out: [number, number, number] = [0, 0, 0];
  lib.split('').forEach((axis, i) => { out['XYZ'.indexOf(axis)] = a[i]; });
  return out;
}

/** The ASCII FBX text of `motion` (its rotations, root path and, where they move, translations). */
export function makeAnimatedFbx(motion: Motion, options: AnimatedFbxOptions = {}): string {
  const { names, parents, offsets } = motion.skeleton;
  const J = names.length, F = Math.min(motion.frameCount, options.frames ?? motion.frameCount);
  const u = options.unitScaleFactor ?? 1, prefix = options.prefix ?? '';
  const stacks = options.stacks ?? ['Take 001'];
  const zUp = options.upAxis === 'Z';
  const up: Quat = zUp ? [Math.SQRT1_2, Math.SQRT1_2, 0, 0] : [1, 0, 0, 0]; // Y-up world -> the file's
  const timeMode = motion.fps === 30 ? 6 : motion.fps === 24 ? 11 : 14;
  const L: string[] = [
    '; FBX 7.4.0 project file', '; written by tdcn-retarget tests (tests/helpers/fbx-anim.ts)',
    'FBXHeaderExtension:  {', '\tFBXHeaderVersion: 1003', '\tFBXVersion: 7400', '\tCreator: "tdcn-retarget tests"', '}',
    'GlobalSettings:  {', '\tVersion: 1000', '\tProperties70:  {',
    `\t\tP: "UpAxis", "int", "Integer", "",${zUp ? 2 : 1}`, '\t\tP: "UpAxisSign", "int", "Integer", "",1',
    `\t\tP: "FrontAxis", "int", "Integer", "",${zUp ? 1 : 2}`, `\t\tP: "FrontAxisSign", "int", "Integer", "",${zUp ? -1 : 1}`,
    '\t\tP: "CoordAxis", "int", "Integer", "",0', '\t\tP: "CoordAxisSign", "int", "Integer", "",1',
    `\t\tP: "UnitScaleFactor", "double", "Number", "",${u}`,
    `\t\tP: "TimeMode", "enum", "", "",${timeMode}`, `\t\tP: "CustomFrameRate", "double", "Number", "",${timeMode === 14 ? motion.fps : -1}`,
    '\t}', '}', 'Objects:  {',
  ];
  const C: string[] = [];
  // Step 1: the joints' rotation set-up and rest.
  const order = names.map((n) => options.rotationOrder?.[n] ?? 0);
  const pre = names.map((n) => (options.preRotation?.[n] ? deg3(options.preRotation[n]) : [1, 0, 0, 0] as Quat));
  const post = names.map((n) => (options.postRotation?.[n] ? deg3(options.postRotation[n]) : [1, 0, 0, 0] as Quat));
  const keyEuler = (j: number, q: Quat) => quatToFbxEuler(order[j], qmul(qmul(qconj(pre[j]), j === 0 ? qmul(up, q) : q), post[j]));
  const translation = (f: number, j: number): number[] => {
    if (j === 0) return qrot(up, [0, 1, 2].map((k) => motion.rootPositions[f * 3 + k]) as [number, number, number]).map((v) => v / u);
    const src = motion.translations ?? offsets, base = motion.translations ? (f * J + j) * 3 : j * 3;
    return [0, 1, 2].map((k) => src[base + k] / u);
  };
  names.forEach((n, j) => {
    const p70 = [`\t\t\tP: "Lcl Translation", "Lcl Translation", "", "A",${translation(0, j).map(fmt).join(',')}`,
      `\t\t\tP: "Lcl Rotation", "Lcl Rotation", "", "A",${keyEuler(j, options.nodePose?.[n] ? deg3(options.nodePose[n]) : [1, 0, 0, 0]).map(fmt).join(',')}`];
    if (options.preRotation?.[n]) p70.push(`\t\t\tP: "PreRotation", "Vector3D", "Vector", "",${options.preRotation[n].join(',')}`);
    if (options.postRotation?.[n]) p70.push(`\t\t\tP: "PostRotation", "Vector3D", "Vector", "",${options.postRotation[n].join(',')}`);
    if (order[j]) p70.push(`\t\t\tP: "RotationOrder", "enum", "", "",${order[j]}`);
    if (options.preRotation?.[n] || options.postRotation?.[n]) p70.push('\t\t\tP: "RotationActive", "bool", "", "",1');
    L.push(`\tModel: ${1000 + j}, "Model::${prefix}${n}", "LimbNode" {`, '\t\tVersion: 232', '\t\tProperties70:  {', ...p70, '\t\t}', '\t\tShading: Y', '\t\tCulling: "CullingOff"', '\t}');
    C.push(`\tC: "OO",${1000 + j},${parents[j] >= 0 ? 1000 + parents[j] : 0}`);
  });
  // Step 2: the bind pose (world matrices, column-major, file units).
  if (options.bindPose) {
    const world: number[][] = [];
    names.forEach((_, j) => {
      const t = j === 0 ? translation(0, 0) : [0, 1, 2].map((k) => world[parents[j]][k] + offsets[j * 3 + k] / u);
      world.push(t);
    });
    L.push('\tPose: 900, "Pose::BIND_POSES", "BindPose" {', '\t\tType: "BindPose"', '\t\tVersion: 100', `\t\tNbPoseNodes: ${J}`);
    world.forEach((t, j) => L.push('\t\tPoseNode:  {', `\t\t\tNode: ${1000 + j}`, arr('Matrix', [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, t[0], t[1], t[2], 1], '\t\t\t'), '\t\t}'));
    L.push('\t}');
  }
  // Step 3: the curves (one key per frame), the same for every stack.
  const times = Array.from({ length: F }, (_, f) => Math.round((f * FBX_KTIME) / motion.fps));
  const moves = (j: number) => j === 0 || (!!motion.translations && Array.from({ length: F }, (_, f) => translation(f, j))
    .some((t) => t.some((v, k) => Math.abs(v - offsets[j * 3 + k] / u) > 1e-9)));
  let id = 100000;
  let nanDone = !options.nanKey;
  stacks.forEach((stackName, s) => {
    const stack = id++, layer = id++;
    L.push(`\tAnimationStack: ${stack}, "AnimStack::${stackName}", "" {`, '\t\tProperties70:  {',
      '\t\t\tP: "LocalStart", "KTime", "Time", "",0', `\t\t\tP: "LocalStop", "KTime", "Time", "",${times[F - 1]}`, '\t\t}', '\t}',
      `\tAnimationLayer: ${layer}, "AnimLayer::BaseLayer", "" {`, '\t}');
    C.push(`\tC: "OO",${layer},${stack}`);
    const curveNode = (j: number, kind: 'T' | 'R', values: number[][]) => {
      const node = id++;
      L.push(`\tAnimationCurveNode: ${node}, "AnimCurveNode::${kind}", "" {`, '\t\tProperties70:  {',
        ...['X', 'Y', 'Z'].map((a, k) => `\t\t\tP: "d|${a}", "Number", "", "A",${fmt(values[0][k])}`), '\t\t}', '\t}');
      C.push(`\tC: "OO",${node},${layer}`, `\tC: "OP",${node},${1000 + j}, "${kind === 'T' ? 'Lcl Translation' : 'Lcl Rotation'}"`);
      ['X', 'Y', 'Z'].forEach((a, k) => {
        const curve = id++;
        const v = values.map((row) => row[k]);
        if (!nanDone && kind === 'R' && s === 0) { v[Math.floor(F / 2)] = NaN; nanDone = true; }
        L.push(`\tAnimationCurve: ${curve}, "AnimCurve::", "" {`, `\t\tDefault: ${fmt(v[0])}`, '\t\tKeyVer: 4008',
          arr('KeyTime', times, '\t\t'), arr('KeyValueFloat', v, '\t\t'),
          arr('KeyAttrFlags', [24836], '\t\t'), arr('KeyAttrDataFloat', [0, 0, 255790911, 0], '\t\t'), arr('KeyAttrRefCount', [F], '\t\t'), '\t}');
        C.push(`\tC: "OP",${curve},${node}, "d|${a}"`);
      });
    };
    for (let j = 0; j < J; j++) {
      curveNode(j, 'R', Array.from({ length: F }, (_, f) => {
        const o = (f * J + j) * 4, r = motion.rotations;
        return keyEuler(j, [r[o], r[o + 1], r[o + 2], r[o + 3]]);
      }));
      if (moves(j)) curveNode(j, 'T', Array.from({ length: F }, (_, f) => translation(f, j)));
    }
  });
  L.push('}', 'Connections:  {', ...C, '}', '');
  return L.join('\n');
}
