/**
 * Synthetic rigs for mapping tests: a tree of [name, offset, children] written as BVH text, in the naming
 * conventions of the rig families the library maps.
 */
import { CANONICAL_JOINTS } from '../../src/index.js';
import type { BvhFile } from '../../src/bvh/types.js';

export type RigNode = [string, [number, number, number], RigNode[]?];

/** A BVH text with `frames` frames (all zero rotations unless `values` fills them). */
export function rigBvh(root: RigNode, frames = 2, values?: (frame: number, channel: number) => number): string {
  const lines: string[] = ['HIERARCHY'];
  let channels = 0;
  const walk = (n: RigNode, depth: number, isRoot: boolean) => {
    const pad = '\t'.repeat(depth);
    lines.push(`${pad}${isRoot ? 'ROOT' : 'JOINT'} ${n[0]}`, `${pad}{`, `${pad}\tOFFSET ${n[1].join(' ')}`);
    lines.push(`${pad}\tCHANNELS ${isRoot ? '6 Xposition Yposition Zposition ' : '3 '}Zrotation Xrotation Yrotation`);
    channels += isRoot ? 6 : 3;
    const kids = n[2] ?? [];
    if (kids.length === 0) lines.push(`${pad}\tEnd Site`, `${pad}\t{`, `${pad}\t\tOFFSET 0 5 0`, `${pad}\t}`);
    for (const k of kids) walk(k, depth + 1, false);
    lines.push(`${pad}}`);
  };
  walk(root, 0, true);
  lines.push('MOTION', `Frames: ${frames}`, 'Frame Time: 0.033333');
  for (let f = 0; f < frames; f++) {
    const row: number[] = [];
    for (let c = 0; c < channels; c++) row.push(values ? values(f, c) : c === 1 ? 90 : 0);
    lines.push(row.join(' '));
  }
  return lines.join('\n') + '\n';
}

export type Names = {
  hips: string; spine: string[]; neck: string[]; head: string;
  upLeg: string; leg: string; foot: string; toe?: string;
  shoulder?: string; arm: string; foreArm: string; hand?: string; prefix?: string;
};

/** A humanoid in T-pose (cm) named by `n`; `L`/`R` in names are replaced by the side spellings given. */
export function humanoid(n: Names, side: { L: string; R: string }): RigNode {
  const s = (name: string, k: 'L' | 'R') => name.replace('{S}', side[k]);
  const leg = (k: 'L' | 'R', x: number): RigNode => [s(n.upLeg, k), [x, -5, 0], [[s(n.leg, k), [0, -42, 0], [[s(n.foot, k), [0, -40, 0],
    n.toe ? [[s(n.toe, k), [0, -8, 14]]] : []]]]]];
  const arm = (k: 'L' | 'R', x: number): RigNode => {
    const limb: RigNode = [s(n.arm, k), [x * 12, 0, 0], [[s(n.foreArm, k), [x * 28, 0, 0], n.hand ? [[s(n.hand, k), [x * 25, 0, 0]]] : []]]];
    return n.shoulder ? [s(n.shoulder, k), [x * 4, 15, 0], [limb]] : limb;
  };
  let top: RigNode = [n.head, [0, 10, 1]];
  for (const nk of [...n.neck].reverse()) top = [nk, [0, 8, 0], [top]];
  const chest: RigNode = [n.spine[n.spine.length - 1], [0, 12, 0], [top, arm('L', 1), arm('R', -1)]];
  let spine: RigNode = chest;
  for (const sp of n.spine.slice(0, -1).reverse()) spine = [sp, [0, 10, 0], [spine]];
  return [n.hips, [0, 95, 0], [spine, leg('L', 9), leg('R', -9)]];
}

/** A rig family the mapper knows, as a synthetic humanoid, with the mapping it must get (null: virtual). */
export interface RigFamily { name: string; rig: Names; side: { L: string; R: string }; expect: Record<string, string | null> }

const FULL = Object.fromEntries(CANONICAL_JOINTS.map((n) => [n, n]));

/** One synthetic humanoid per naming convention the mapper knows. */
export const RIG_FAMILIES: RigFamily[] = [
    {
      name: 'Mixamo (mixamorig:)',
      rig: { hips: 'mixamorig:Hips', spine: ['mixamorig:Spine', 'mixamorig:Spine1', 'mixamorig:Spine2'], neck: ['mixamorig:Neck'], head: 'mixamorig:Head', upLeg: 'mixamorig:{S}UpLeg', leg: 'mixamorig:{S}Leg', foot: 'mixamorig:{S}Foot', toe: 'mixamorig:{S}ToeBase', shoulder: 'mixamorig:{S}Shoulder', arm: 'mixamorig:{S}Arm', foreArm: 'mixamorig:{S}ForeArm', hand: 'mixamorig:{S}Hand' },
      side: { L: 'Left', R: 'Right' },
      expect: Object.fromEntries(CANONICAL_JOINTS.map((n) => [n, `mixamorig:${n}`])),
    },
    {
      name: 'Mixamo without prefix',
      rig: { hips: 'Hips', spine: ['Spine', 'Spine1', 'Spine2'], neck: ['Neck'], head: 'Head', upLeg: '{S}UpLeg', leg: '{S}Leg', foot: '{S}Foot', toe: '{S}ToeBase', shoulder: '{S}Shoulder', arm: '{S}Arm', foreArm: '{S}ForeArm', hand: '{S}Hand' },
      side: { L: 'Left', R: 'Right' },
      expect: FULL,
    },
    {
      name: '3ds Max Biped',
      rig: { hips: 'Bip01 Pelvis', spine: ['Bip01 Spine', 'Bip01 Spine1', 'Bip01 Spine2'], neck: ['Bip01 Neck'], head: 'Bip01 Head', upLeg: 'Bip01 {S} Thigh', leg: 'Bip01 {S} Calf', foot: 'Bip01 {S} Foot', toe: 'Bip01 {S} Toe0', shoulder: 'Bip01 {S} Clavicle', arm: 'Bip01 {S} UpperArm', foreArm: 'Bip01 {S} Forearm', hand: 'Bip01 {S} Hand' },
      side: { L: 'L', R: 'R' },
      expect: { Hips: 'Bip01 Pelvis', Spine1: 'Bip01 Spine1', LeftUpLeg: 'Bip01 L Thigh', LeftLeg: 'Bip01 L Calf', RightToeBase: 'Bip01 R Toe0', LeftShoulder: 'Bip01 L Clavicle', LeftArm: 'Bip01 L UpperArm', RightHand: 'Bip01 R Hand' },
    },
    {
      name: 'DAZ/Poser',
      rig: { hips: 'hip', spine: ['abdomen', 'chest'], neck: ['neck'], head: 'head', upLeg: '{S}Thigh', leg: '{S}Shin', foot: '{S}Foot', toe: '{S}Toe', shoulder: '{S}Collar', arm: '{S}Shldr', foreArm: '{S}ForeArm', hand: '{S}Hand' },
      side: { L: 'l', R: 'r' },
      expect: { Hips: 'hip', Spine: 'abdomen', Spine1: null, Spine2: 'chest', LeftShoulder: 'lCollar', LeftArm: 'lShldr', LeftForeArm: 'lForeArm', RightLeg: 'rShin', LeftToeBase: 'lToe' },
    },
    {
      name: 'Biovision',
      rig: { hips: 'Hips', spine: ['Chest'], neck: ['Neck'], head: 'Head', upLeg: '{S}UpLeg', leg: '{S}LowLeg', foot: '{S}Foot', shoulder: '{S}Collar', arm: '{S}UpArm', foreArm: '{S}LowArm', hand: '{S}Hand' },
      side: { L: 'Left', R: 'Right' },
      expect: { Spine: null, Spine1: null, Spine2: 'Chest', LeftLeg: 'LeftLowLeg', LeftToeBase: null, LeftArm: 'LeftUpArm', LeftForeArm: 'LeftLowArm', RightShoulder: 'RightCollar' },
    },
    {
      name: 'Blender Rigify (DEF-)',
      rig: { hips: 'DEF-spine', spine: ['DEF-spine.001', 'DEF-spine.002', 'DEF-spine.003'], neck: ['DEF-spine.004', 'DEF-spine.005'], head: 'DEF-spine.006', upLeg: 'DEF-thigh.{S}', leg: 'DEF-shin.{S}', foot: 'DEF-foot.{S}', toe: 'DEF-toe.{S}', shoulder: 'DEF-shoulder.{S}', arm: 'DEF-upper_arm.{S}', foreArm: 'DEF-forearm.{S}', hand: 'DEF-hand.{S}' },
      side: { L: 'L', R: 'R' },
      expect: { Hips: 'DEF-spine', Spine: 'DEF-spine.001', Spine1: 'DEF-spine.002', Spine2: 'DEF-spine.003', Neck: 'DEF-spine.004', Head: 'DEF-spine.006', LeftFoot: 'DEF-foot.L', RightHand: 'DEF-hand.R' },
    },
    {
      name: 'lower-case with underscores, side suffix',
      rig: { hips: 'pelvis', spine: ['spine_01', 'spine_02', 'spine_03'], neck: ['neck_01'], head: 'head', upLeg: 'thigh_{S}', leg: 'calf_{S}', foot: 'foot_{S}', toe: 'ball_{S}', shoulder: 'clavicle_{S}', arm: 'upperarm_{S}', foreArm: 'lowerarm_{S}', hand: 'hand_{S}' },
      side: { L: 'l', R: 'r' },
      expect: { Hips: 'pelvis', Spine: 'spine_01', Spine1: 'spine_02', Spine2: 'spine_03', LeftToeBase: 'ball_l', RightForeArm: 'lowerarm_r', LeftShoulder: 'clavicle_l' },
    },
  ];

/** A copy of a parsed BVH scaled by `s`: OFFSETs, End Sites and position channels (rotations unchanged). */
export function scaledBvh(file: BvhFile, s: number): BvhFile {
  const values = Float64Array.from(file.values);
  for (const j of file.joints) {
    j.channels.forEach((ch, k) => {
      if (!ch.endsWith('position')) return;
      for (let f = 0; f < file.frameCount; f++) values[f * file.channelCount + j.channelStart + k] *= s;
    });
  }
  const mul = (v: [number, number, number]): [number, number, number] => [v[0] * s, v[1] * s, v[2] * s];
  return { ...file, values, joints: file.joints.map((j) => ({ ...j, offset: mul(j.offset), endSites: j.endSites.map(mul) })) };
}

/** The first `frames` frames of a parsed BVH (all of it when shorter). */
export function firstFrames(file: BvhFile, frames: number): BvhFile {
  const F = Math.min(frames, file.frameCount);
  return { ...file, frameCount: F, values: file.values.slice(0, F * file.channelCount) };
}
