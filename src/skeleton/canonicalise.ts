/**
 * A rig's motion -> the canonical 22-joint skeleton in the canonical T-pose, and back.
 *
 * The steps and their guarantees are in docs/ARCHITECTURE.md ("Canonicalisation"): collapse in-between
 * joints, re-orient each joint's frame by a constant rotation A_c so the rest pose becomes the canonical
 * T-pose (world positions unchanged), build virtual joints for canonical joints the rig lacks.
 * Math is done in float64 and stored as float32.
 */
import type { CanonicalRig, Motion, Skeleton } from '../types.js';
import type { Quat, Vec3 } from '../math/quat.js';
import { qconj, qfromUnitVectors, qrot } from '../math/quat.js';
import { qmulF64, storeLocalUnitF32, storeUnitF32 } from '../math/quat-kernels.js';
import { bestFitRotation } from '../math/align.js';
import { forwardKinematics, restPositions } from '../math/fk.js';
import {
  BONE_DIRECTIONS, CANONICAL_CHILDREN, CANONICAL_JOINTS, CANONICAL_PARENTS, JOINT_COUNT, LEAF_DIRECTIONS,
} from './canonical.js';
import { mapJoints, type MappingOverride } from './mapping.js';

const J = JOINT_COUNT;

/** Virtual leaf lengths as a fraction of the hip height, used when the rig has no End Site to place them. */
export const VIRTUAL_LEAF_LENGTH: Readonly<Record<string, number>> = {
  Head: 0.12, LeftToeBase: 0.15, RightToeBase: 0.15, LeftHand: 0.1, RightHand: 0.1,
};

export interface CanonicaliseOptions {
  /** Name of the rig (file name), used in errors and reports. */
  name?: string;
  mappingOverride?: MappingOverride;
  /** A mapping the file declares (canonical -> file joint name, e.g. VRM's humanoid bones), used instead of the name search. */
  humanoid?: Record<string, string>;
}

const sub = (a: ArrayLike<number>, i: number, b: ArrayLike<number>, k: number): Vec3 =>
  [a[i * 3] - b[k * 3], a[i * 3 + 1] - b[k * 3 + 1], a[i * 3 + 2] - b[k * 3 + 2]];
const len = (v: Vec3) => Math.hypot(v[0], v[1], v[2]);
const unit = (v: Vec3): Vec3 => {
  const n = len(v);
  return [v[0] / n, v[1] / n, v[2] / n];
};

/** Rest offsets of the file rig: the mean per-frame translation where position channels exist. */
function fileRestOffsets(motion: Motion): Float32Array {
  const { skeleton, translations, frameCount: F } = motion;
  const nJ = skeleton.names.length;
  const out = Float32Array.from(skeleton.offsets);
  if (!translations || F === 0) return out;
  for (let j = 1; j < nJ; j++) {
    for (let k = 0; k < 3; k++) {
      let s = 0;
      for (let f = 0; f < F; f++) s += translations[(f * nJ + j) * 3 + k];
      out[j * 3 + k] = s / F;
    }
  }
  return out;
}

/** Largest distance (cm) of each joint's per-frame translation from its mean (0 without position channels). */
function maxTranslationShift(motion: Motion, mean: Float32Array): Float32Array {
  const nJ = motion.skeleton.names.length;
  const out = new Float32Array(nJ);
  const t = motion.translations;
  if (!t) return out;
  for (let f = 0; f < motion.frameCount; f++) {
    for (let j = 1; j < nJ; j++) {
      const o = (f * nJ + j) * 3;
      const d = Math.hypot(t[o] - mean[j * 3], t[o + 1] - mean[j * 3 + 1], t[o + 2] - mean[j * 3 + 2]);
      if (d > out[j]) out[j] = d;
    }
  }
  return out;
}

/** Largest rotation angle (degrees) of each file joint's local rotation over the clip. */
function maxLocalAngles(motion: Motion): Float32Array {
  const nJ = motion.skeleton.names.length;
  const out = new Float32Array(nJ);
  const r = motion.rotations;
  for (let f = 0; f < motion.frameCount; f++) {
    for (let j = 0; j < nJ; j++) {
      const w = Math.min(1, Math.abs(r[(f * nJ + j) * 4]));
      const a = (2 * Math.acos(w) * 180) / Math.PI;
      if (a > out[j]) out[j] = a;
    }
  }
  return out;
}

/**
 * Bones shorter than this fraction of the rest pose's extent (the diagonal of its bounding box, about 240 cm
 * for a 170 cm figure in T-pose, so about 2.4 cm) give no direction to fit: they are folded. CMU's
 * LHipJoint, LowerBack and LeftShoulder are exactly 0 long; a rig where they are a few millimetres long (noise
 * in a capture or an export) must get the same frames, not frames turned by the direction of a 3 mm bone.
 * The real bones the fit uses are 7 cm or longer on every rig the tests know (LAFAN1's Spine: 7.4 cm).
 */
export const SHORT_BONE_FRACTION = 0.01;

/** Diagonal (cm) of the bounding box of the rest pose's joints `[J, 3]`. */
function restExtent(rest: ArrayLike<number>): number {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < rest.length; i += 3) {
    for (let k = 0; k < 3; k++) {
      lo[k] = Math.min(lo[k], rest[i + k]);
      hi[k] = Math.max(hi[k], rest[i + k]);
    }
  }
  return Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

/**
 * A leaf joint's own segment in the rest pose (cm): down its first file children, through any bones shorter
 * than `eps` (CMU's LeftFingerBase), to the first point more than `eps` away, or its End Site; null when there
 * is none.
 */
function leafSegment(f: number, skeleton: Skeleton, children: number[][], eps: number): Vec3 | null {
  const v: Vec3 = [0, 0, 0];
  for (let j = f; ;) {
    const kid = children[j][0];
    const step = kid !== undefined ? skeleton.offsets.subarray(kid * 3, kid * 3 + 3) : skeleton.endSites?.[j];
    if (!step) return null;
    v[0] += step[0]; v[1] += step[1]; v[2] += step[2];
    if (len(v) > eps) return v;
    if (kid === undefined) return null;
    j = kid;
  }
}

/** Nearest mapped canonical ancestor of c (c itself excluded). */
function mappedAncestor(fileJoint: Int32Array, c: number): number {
  let p = CANONICAL_PARENTS[c];
  while (p >= 0 && fileJoint[p] < 0) p = CANONICAL_PARENTS[p];
  return p;
}

/** For a virtual in-chain joint: its first mapped canonical descendant along the first-child chain, or -1. */
function chainTarget(fileJoint: Int32Array, c: number): number {
  for (let k = c; ;) {
    const next = CANONICAL_CHILDREN[k][0];
    if (next === undefined) return -1;
    if (fileJoint[next] >= 0) return next;
    k = next;
  }
}

/**
 * Build the canonical rig of a file rig: mapping, rest alignment A_c, canonical offsets, virtual joints.
 * Only the rest pose (and, for the lossy report, the motion's rotations) is used.
 */
export function buildCanonicalRig(motion: Motion, options: CanonicaliseOptions = {}): CanonicalRig {
  const fileSkeleton: Skeleton = { ...motion.skeleton, offsets: fileRestOffsets(motion) };
  const { fileJoint, report } = mapJoints(fileSkeleton, {
    override: options.mappingOverride,
    humanoid: options.humanoid,
    fileName: options.name,
    lossyAngles: maxLocalAngles(motion),
  });
  const shifts = maxTranslationShift(motion, fileSkeleton.offsets);
  const ignored = new Set(report.ignored);
  fileSkeleton.names.forEach((n, j) => {
    if (shifts[j] > 0.01 && !ignored.has(n)) report.lossy.push({ joint: n, maxShiftCm: Math.round(shifts[j] * 1000) / 1000 });
  });
  const rest = restPositions(fileSkeleton.parents, fileSkeleton.offsets); // [Jf, 3] file rest world
  const fileChildren: number[][] = fileSkeleton.names.map(() => []);
  for (let j = 1; j < fileSkeleton.names.length; j++) fileChildren[fileSkeleton.parents[j]].push(j);

  // Bones shorter than this carry no direction (CMU's LHipJoint, LowerBack, LeftShoulder are exactly 0): a
  // fraction of the rig's own size, so the same rig at any scale folds the same joints.
  const eps = SHORT_BONE_FRACTION * restExtent(rest);
  const endSite = (j: number): Vec3 | null => {
    const e = fileSkeleton.endSites?.[j];
    return e && len(Array.from(e) as Vec3) > eps ? (Array.from(e) as Vec3) : null;
  };

  // 1. Rest alignment of every canonical joint (virtual joints take their parent's).
  const A: Quat[] = new Array(J);
  for (let c = 0; c < J; c++) {
    const inherit: Quat = c === 0 ? [1, 0, 0, 0] : A[CANONICAL_PARENTS[c]];
    const f = fileJoint[c];
    if (f < 0) {
      A[c] = inherit;
      continue;
    }
    if (CANONICAL_CHILDREN[c].length === 0) {
      // A leaf: align its own segment (first file child or End Site) with the canonical leaf direction.
      const seg = leafSegment(f, fileSkeleton, fileChildren, eps);
      if (seg) {
        A[c] = qfromUnitVectors(LEAF_DIRECTIONS[CANONICAL_JOINTS[c]], unit(seg));
        continue;
      }
    }
    const from: Vec3[] = [], to: Vec3[] = [];
    // A child that sits on this joint (a bone shorter than eps) is folded: its own children are fitted
    // instead, from this joint, with their canonical directions.
    const fit = (ch: number) => {
      const target = fileJoint[ch] >= 0 ? ch : chainTarget(fileJoint, ch);
      if (target < 0) {
        // A virtual leaf child sits at this joint's End Site (step 4), so the End Site gives its direction.
        const end = CANONICAL_CHILDREN[ch].length === 0 ? endSite(f) : null;
        if (end) { from.push(BONE_DIRECTIONS[ch]!); to.push(unit(end)); }
        return;
      }
      const v = sub(rest, fileJoint[target], rest, f);
      if (len(v) > eps) { from.push(BONE_DIRECTIONS[ch]!); to.push(unit(v)); }
      else for (const g of CANONICAL_CHILDREN[target]) fit(g);
    };
    for (const ch of CANONICAL_CHILDREN[c]) fit(ch);
    A[c] = from.length ? bestFitRotation(from, to) : inherit;
  }

  // 2. Canonical rest positions (file rest world coordinates) of every canonical joint, virtual ones included.
  const R: Vec3[] = new Array(J);
  for (let c = 0; c < J; c++) {
    if (fileJoint[c] >= 0) R[c] = [rest[fileJoint[c] * 3], rest[fileJoint[c] * 3 + 1], rest[fileJoint[c] * 3 + 2]];
  }
  const mappedFeetY = ['LeftFoot', 'LeftToeBase', 'RightFoot', 'RightToeBase']
    .map((n) => CANONICAL_JOINTS.indexOf(n)).filter((c) => R[c]).map((c) => R[c][1]);
  const hipHeight = Math.max(1e-6, R[0][1] - Math.min(...mappedFeetY));
  for (let c = 1; c < J; c++) {
    if (R[c]) continue;
    const p = CANONICAL_PARENTS[c];
    const target = chainTarget(fileJoint, c);
    if (target >= 0) {
      // In-chain: evenly between the mapped ancestor and the mapped descendant.
      const anc = mappedAncestor(fileJoint, c);
      let k = 0, n = 0;
      for (let x = target; x !== anc; x = CANONICAL_PARENTS[x]) {
        if (fileJoint[x] < 0) n++;
        if (x === c) k = n;
      }
      // k counts virtual joints from the target up to c (inclusive); position is (n - k + 1) / (n + 1).
      const t = (n - k + 1) / (n + 1);
      const a = R[anc], b = R[target];
      R[c] = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])];
    } else {
      const fp = fileJoint[p];
      const end = fp >= 0 ? endSite(fp) : null;
      const v: Vec3 = end
        ? end
        : qrot(A[p], BONE_DIRECTIONS[c]!.map((d) => d * (VIRTUAL_LEAF_LENGTH[CANONICAL_JOINTS[c]] ?? 0.1) * hipHeight) as Vec3);
      R[c] = [R[p][0] + v[0], R[p][1] + v[1], R[p][2] + v[2]];
    }
  }

  // 3. Canonical offsets: the rest vector from the parent, in the parent's re-oriented frame.
  const offsets = new Float32Array(J * 3);
  for (let c = 1; c < J; c++) {
    const p = CANONICAL_PARENTS[c];
    const v = qrot(qconj(A[p]), [R[c][0] - R[p][0], R[c][1] - R[p][1], R[c][2] - R[p][2]]);
    offsets.set(v, c * 3);
  }
  const restAlign = new Float32Array(J * 4);
  A.forEach((q, c) => restAlign.set(q, c * 4));
  return {
    name: options.name ?? 'rig',
    skeleton: { names: [...CANONICAL_JOINTS], parents: Int32Array.from(CANONICAL_PARENTS), offsets },
    fileSkeleton,
    fileJoint,
    restAlign,
    report,
  };
}

/** File motion -> canonical motion on `rig.skeleton` (22 joints, canonical local rotations, root world cm). */
export function motionToCanonical(motion: Motion, rig: CanonicalRig): Motion {
  const F = motion.frameCount;
  const nJ = motion.skeleton.names.length;
  const fk = forwardKinematics(motion.skeleton.parents, motion.skeleton.offsets, motion.rotations,
    motion.rootPositions, motion.translations);
  const rotations = new Float32Array(F * J * 4);
  const rootPositions = new Float32Array(F * 3);
  const G = new Float64Array(J * 4); // canonical globals of one frame
  const hips = rig.fileJoint[0];
  const fileJoint = rig.fileJoint, restAlign = rig.restAlign, globals = fk.globals, positions = fk.positions;
  // No objects per frame (no subarrays), and each local rotation is normalised as it is stored (float32
  // products drift off unit norm by ~1e-6 per joint level): the same numbers as storing, then qnormalizeAll.
  for (let f = 0; f < F; f++) {
    for (let c = 0; c < J; c++) {
      const fj = fileJoint[c], g = c * 4;
      if (fj >= 0) qmulF64(G, g, globals, (f * nJ + fj) * 4, restAlign, g);
      else {
        const pg = CANONICAL_PARENTS[c] * 4;
        G[g] = G[pg]; G[g + 1] = G[pg + 1]; G[g + 2] = G[pg + 2]; G[g + 3] = G[pg + 3];
      }
      const o = (f * J + c) * 4;
      if (c === 0) storeUnitF32(rotations, o, G[0], G[1], G[2], G[3]);
      else storeLocalUnitF32(rotations, o, G, CANONICAL_PARENTS[c] * 4, g);
    }
    const h = (f * nJ + hips) * 3;
    rootPositions[f * 3] = positions[h]; rootPositions[f * 3 + 1] = positions[h + 1]; rootPositions[f * 3 + 2] = positions[h + 2];
  }
  return { skeleton: rig.skeleton, fps: motion.fps, frameCount: F, rotations, rootPositions };
}

/** Build the canonical rig of a file motion and express the motion on it. */
export function canonicalise(motion: Motion, options: CanonicaliseOptions = {}): { rig: CanonicalRig; clip: Motion } {
  const rig = buildCanonicalRig(motion, options);
  return { rig, clip: motionToCanonical(motion, rig) };
}

/**
 * Canonical motion on `rig.skeleton` -> motion of the rig's own file joints (names, rest offsets). Mapped
 * joints get `A_parent * L' * inv(A)`, in-between and unmapped joints the identity.
 */
export function canonicalToMotion(clip: Motion, rig: CanonicalRig): Motion {
  return canonicalToFileMotion(clip, rig);
}

/**
 * {@link canonicalToMotion}, computing the local rotations of the joints in `needed` only (1 = needed; all
 * when omitted); the others are left zero. For the glTF writer, which animates the ~22 mapped joints of a
 * character with a hundred or more (fingers, face): normalising the rest was most of its time. The joints
 * computed get the very same numbers.
 */
export function canonicalToFileMotion(clip: Motion, rig: CanonicalRig, needed?: Uint8Array): Motion {
  const F = clip.frameCount;
  const fs = rig.fileSkeleton;
  const nJ = fs.names.length;
  const fk = forwardKinematics(clip.skeleton.parents, clip.skeleton.offsets, clip.rotations, clip.rootPositions);
  const canonOf = new Int32Array(nJ).fill(-1);
  rig.fileJoint.forEach((fj, c) => { if (fj >= 0) canonOf[fj] = c; });
  const rotations = new Float32Array(F * nJ * 4);
  const Gf = new Float64Array(nJ * 4); // file globals of one frame
  // inv(A_c), exact in float32 (negated float32 values).
  const invA = new Float32Array(J * 4);
  for (let c = 0; c < J; c++) {
    invA[c * 4] = rig.restAlign[c * 4];
    for (let k = 1; k < 4; k++) invA[c * 4 + k] = -rig.restAlign[c * 4 + k];
  }
  const hips = rig.fileJoint[0];
  // Root translation so that the hips land where the canonical root is (joints above the hips keep identity).
  const rest = restPositions(fs.parents, fs.offsets);
  const hipsFromRoot: Vec3 = sub(rest, hips, rest, 0);
  const rootPositions = new Float32Array(F * 3);
  const parents = fs.parents, globals = fk.globals, clipRoot = clip.rootPositions;
  const h0 = hips === 0 ? 0 : hipsFromRoot[0], h1 = hips === 0 ? 0 : hipsFromRoot[1], h2 = hips === 0 ? 0 : hipsFromRoot[2];
  // No objects per frame, and each rotation normalised as it is stored (as in motionToCanonical).
  for (let f = 0; f < F; f++) {
    for (let j = 0; j < nJ; j++) {
      const c = canonOf[j], g = j * 4;
      if (c >= 0) qmulF64(Gf, g, globals, (f * J + c) * 4, invA, c * 4);
      else if (j === 0) { Gf[0] = 1; Gf[1] = 0; Gf[2] = 0; Gf[3] = 0; }
      else {
        const pg = parents[j] * 4;
        Gf[g] = Gf[pg]; Gf[g + 1] = Gf[pg + 1]; Gf[g + 2] = Gf[pg + 2]; Gf[g + 3] = Gf[pg + 3];
      }
      const o = (f * nJ + j) * 4;
      if (needed && !needed[j]) continue;
      if (j === 0) storeUnitF32(rotations, o, Gf[0], Gf[1], Gf[2], Gf[3]);
      else storeLocalUnitF32(rotations, o, Gf, parents[j] * 4, g);
    }
    const r = f * 3;
    rootPositions[r] = clipRoot[r] - h0; rootPositions[r + 1] = clipRoot[r + 1] - h1; rootPositions[r + 2] = clipRoot[r + 2] - h2;
  }
  // Non-root joints keep their rest offsets (the clip mean of any position channels), so no translations.
  return { skeleton: fs, fps: clip.fps, frameCount: F, rotations, rootPositions };
}
