/**
 * Proportion changes of a rig (the page's sliders and the proportion presets): overall height and the
 * relative lengths of legs, arms and torso. The file rig's offsets are scaled the same way, so a BVH written
 * for the new rig carries the new bone lengths.
 */
import type { BvhFile } from '../bvh/types.js';
import type { CanonicalRig, Motion } from '../types.js';
import { CANONICAL_JOINTS, CANONICAL_PARENTS } from './canonical.js';
import { buildCanonicalRig } from './canonicalise.js';

/** Relative bone-length changes of a rig (each 1 = unchanged), for {@link scaleRig}. */
export interface Proportions {
  /** Overall scale (1 = unchanged). */
  height?: number;
  /** Thigh, shin and foot lengths. */
  leg?: number;
  /** Upper arm, forearm and hand lengths. */
  arm?: number;
  /** Spine, neck, head, clavicles and pelvis width. */
  torso?: number;
}

const LEG = new Set(['LeftLeg', 'LeftFoot', 'LeftToeBase', 'RightLeg', 'RightFoot', 'RightToeBase']);
const ARM = new Set(['LeftForeArm', 'LeftHand', 'RightForeArm', 'RightHand']);

/** The group of the bone ending at canonical joint c. */
function groupOf(c: number): keyof Proportions {
  const n = CANONICAL_JOINTS[c];
  return LEG.has(n) ? 'leg' : ARM.has(n) ? 'arm' : 'torso';
}

/** A new rig with scaled proportions (and a matching BVH template). */
export function scaleRig(rig: CanonicalRig, p: Proportions, name?: string): CanonicalRig {
  const fs = rig.fileSkeleton;
  const nJ = fs.names.length;
  const factor = (g: keyof Proportions) => (p.height ?? 1) * (g === 'height' ? 1 : (p[g] ?? 1));
  // Group of every file joint's offset: mapped -> its canonical bone; in-between -> the mapped joint it folds
  // into; below a mapped joint (fingers) -> that joint's group when it is a hand or foot, else torso.
  const group: (keyof Proportions)[] = new Array(nJ).fill('torso');
  const canonOf = new Int32Array(nJ).fill(-1);
  rig.fileJoint.forEach((fj, c) => { if (fj >= 0) canonOf[fj] = c; });
  for (let j = 1; j < nJ; j++) {
    let k = j;
    while (k > 0 && canonOf[k] < 0) k = fs.parents[k];
    if (k !== j && canonOf[k] >= 0) {
      // j is below mapped joint k: an extremity (fingers, toe tips) scales with k's limb.
      const n = CANONICAL_JOINTS[canonOf[k]];
      group[j] = /Hand|ForeArm/.test(n) ? 'arm' : /Foot|Toe|Leg/.test(n) ? 'leg' : 'torso';
    } else if (canonOf[j] >= 0) group[j] = groupOf(canonOf[j]);
  }
  // In-between joints take the group of the mapped joint below them.
  rig.fileJoint.forEach((fj, c) => {
    if (fj < 0 || c === 0) return;
    let pc = CANONICAL_PARENTS[c];
    while (pc >= 0 && rig.fileJoint[pc] < 0) pc = CANONICAL_PARENTS[pc];
    for (let k = fs.parents[fj]; k >= 0 && k !== rig.fileJoint[pc]; k = fs.parents[k]) group[k] = groupOf(c);
  });
  const offsets = Float32Array.from(fs.offsets);
  const endSites = fs.endSites?.map((e) => (e ? Float32Array.from(e) : null));
  const jointFactor = group.map(factor);
  for (let j = 0; j < nJ; j++) {
    const s = jointFactor[j];
    for (let k = 0; k < 3; k++) offsets[j * 3 + k] *= s;
    const e = endSites?.[j];
    if (e) for (let k = 0; k < 3; k++) e[k] *= s;
  }
  const skeleton = { names: fs.names, parents: fs.parents, offsets, endSites };
  const rest: Motion = {
    skeleton, fps: 30, frameCount: 1,
    rotations: new Float32Array(nJ * 4).map((_, i) => (i % 4 === 0 ? 1 : 0)),
    rootPositions: offsets.slice(0, 3),
  };
  // The rig's own mapping as it stands (the name search may not find it again, e.g. a VRM bone map).
  const humanoid = Object.fromEntries(Object.entries(rig.report.mapping).filter((e): e is [string, string] => e[1] !== null));
  const next = buildCanonicalRig(rest, { name: name ?? rig.name, humanoid });
  next.report = { ...next.report, lossy: rig.report.lossy };
  if (rig.source) next.source = { ...rig.source, bvh: scaledTemplate(rig.source.bvh, jointFactor) };
  return next;
}

/** The BVH hierarchy with every joint's offset and End Sites multiplied by its factor. */
function scaledTemplate(bvh: BvhFile, jointFactor: number[]): BvhFile {
  const mul = (v: [number, number, number], f: number): [number, number, number] => [v[0] * f, v[1] * f, v[2] * f];
  return {
    ...bvh,
    joints: bvh.joints.map((jt, j) => ({
      ...jt,
      offset: mul(jt.offset, jointFactor[j]),
      endSites: jt.endSites.map((e) => mul(e, jointFactor[j])),
    })),
  };
}
