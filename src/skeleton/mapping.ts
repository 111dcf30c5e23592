/**
 * Automatic mapping of a humanoid rig's joints onto the 22 canonical joints.
 *
 * Names find the anchor joints (hips, knees, feet, toes, elbows, hands, head) after normalising case,
 * rig prefixes and side spellings; the rest follows from the hierarchy, which is what makes one rule work for
 * rigs that disagree on names (Biovision's `LeftShoulder` is an upper arm, Mixamo's a clavicle):
 *   UpLeg = parent of the knee, Arm = parent of the elbow, Shoulder = parent of the Arm unless that is the
 *   chest, chest (Spine2) = lowest common ancestor of the two arms, Spine/Spine1 = joints between hips and
 *   chest, Neck = first joint from chest towards the head.
 * Canonical joints the rig lacks are reported as virtual; canonicalise.ts builds them.
 */
import type { Skeleton, MappingReport } from '../types.js';
import { CANONICAL_JOINTS, CANONICAL_PARENTS } from './canonical.js';
import { restPositions } from '../math/fk.js';

/** Raised when a rig cannot be mapped (a humanoid part is missing, or an override is invalid). */
export class MappingError extends Error {
  constructor(message: string, readonly fileName?: string) {
    super(fileName ? `${fileName}: ${message}` : message);
    this.name = 'MappingError';
  }
}

/** canonical joint name -> file joint name (or null to force a virtual joint). */
export type MappingOverride = Record<string, string | null>;

/** The result of {@link mapJoints}: the file joint of each canonical joint and the report of the choices. */
export interface JointMapping {
  /** File joint index per canonical joint, -1 where virtual. */
  fileJoint: Int32Array;
  report: MappingReport;
}

/** Prefixes rigs put before joint names (matched after lower-casing, before separators are removed). */
const PREFIXES = [
  /^.*:/, // namespaces: mixamorig:, Character1:, rig:
  /^mixamorig\d*_?/,
  /^character\d*_/,
  /^bip0*1\s*/,
  /^(def|org|mch|jnt|sk|b|j|bn|bone)[-_]/,
];

/** Lower-case, strip rig prefixes, drop separators. */
export function normaliseJointName(name: string): string {
  let n = name.trim().toLowerCase();
  for (const p of PREFIXES) n = n.replace(p, '');
  return n.replace(/[\s_\-.:|]+/g, '');
}

type Side = 'L' | 'R';

/** Base names (side removed) of each anchor, by preference. */
const SIDE_ALIASES = {
  // 'tibia', 'radius': the Acclaim ASF names (CMU: lfemur ltibia lfoot ltoes, lhumerus lradius lwrist lhand).
  knee: ['leg', 'knee', 'shin', 'calf', 'lowerleg', 'lowleg', 'loleg', 'shinbend', 'tibia'],
  foot: ['foot', 'ankle'],
  toe: ['toebase', 'toe', 'toes', 'ball', 'toe0', 'toe1', 'toes0', 'foottoe'],
  elbow: ['forearm', 'elbow', 'lowerarm', 'lowarm', 'loarm', 'forearmbend', 'radius'],
  hand: ['hand', 'wrist'],
} as const;
/**
 * An Acclaim (ASF) arm, whose elbow is a `radius`, runs radius -> wrist -> hand with the `hand` joint at the
 * END of the wrist bone (the palm): there the wrist is the hand joint, as in CMU's own BVH conversion
 * (its LeftHand sits where lradius ends).
 */
const ACCLAIM_HAND_ALIASES = ['wrist', 'hand'] as const;
const HIPS_ALIASES = ['hips', 'pelvis', 'hip', 'hipsroot', 'root'];
const HEAD_ALIASES = ['head', 'face', 'skull', 'headtop'];

/** If `n` names `base` on a side, return the side. */
function sideMatch(n: string, base: string): Side | null {
  for (const [side, words] of [['L', ['left', 'l']], ['R', ['right', 'r']]] as const) {
    for (const w of words) {
      if (n === w + base || n === base + w) return side;
    }
  }
  return null;
}

interface Hierarchy {
  names: string[];
  norm: string[];
  parents: Int32Array;
  children: number[][];
}

function hierarchyOf(skeleton: Skeleton): Hierarchy {
  const J = skeleton.names.length;
  const children: number[][] = Array.from({ length: J }, () => []);
  for (let j = 1; j < J; j++) children[skeleton.parents[j]].push(j);
  return {
    names: skeleton.names,
    norm: skeleton.names.map(normaliseJointName),
    parents: skeleton.parents,
    children,
  };
}

function isAncestor(h: Hierarchy, a: number, j: number): boolean {
  for (let p = h.parents[j]; p >= 0; p = h.parents[p]) if (p === a) return true;
  return false;
}

/** Path from `a` (exclusive) down to `b` (exclusive); `a` must be an ancestor of `b`. O(path length). */
function between(h: Hierarchy, a: number, b: number): number[] {
  const path: number[] = [];
  for (let p = h.parents[b]; p !== a && p >= 0; p = h.parents[p]) path.push(p);
  return path.reverse();
}

/** The joints below `j` in depth-first pre-order (file order for a parsed BVH). O(subtree size). */
function descendants(h: Hierarchy, j: number): number[] {
  const out: number[] = [];
  const stack: number[] = [];
  for (let c = h.children[j].length - 1; c >= 0; c--) stack.push(h.children[j][c]);
  while (stack.length) {
    const k = stack.pop()!;
    out.push(k);
    const ch = h.children[k];
    for (let c = ch.length - 1; c >= 0; c--) stack.push(ch[c]);
  }
  return out;
}

/** First joint (in the order given) whose normalised name matches one of `bases` on `side`, by alias preference. */
function findSided(h: Hierarchy, pool: number[], bases: readonly string[], side: Side): number {
  for (const base of bases) {
    for (const j of pool) if (sideMatch(h.norm[j], base) === side) return j;
  }
  return -1;
}

function findNamed(h: Hierarchy, pool: number[], bases: readonly string[]): number {
  for (const base of bases) for (const j of pool) if (h.norm[j] === base) return j;
  return -1;
}

function lowestCommonAncestor(h: Hierarchy, a: number, b: number): number {
  const seen = new Set<number>();
  for (let p = a; p >= 0; p = h.parents[p]) seen.add(p);
  for (let p = b; p >= 0; p = h.parents[p]) if (seen.has(p)) return p;
  return -1;
}

/**
 * Map a rig onto the canonical skeleton.
 * @param skeleton the file rig (names, parents)
 * @param options.override manual choices applied after the automatic mapping
 * @param options.fileName named in errors
 * @param options.lossyAngles max rotation (deg) seen per file joint, to report lossy in-between joints
 * @param options.humanoid a mapping the file itself declares (canonical name -> file joint name, e.g. a VRM
 *   humanoid bone map): used instead of the name search; canonical joints it leaves out are virtual
 */
export function mapJoints(
  skeleton: Skeleton,
  options: { override?: MappingOverride; fileName?: string; lossyAngles?: Float32Array; humanoid?: Record<string, string> } = {},
): JointMapping {
  const h = hierarchyOf(skeleton);
  const J = h.names.length;
  const fail = (msg: string): never => {
    throw new MappingError(msg, options.fileName);
  };
  const all = Array.from({ length: J }, (_, j) => j);
  const m = new Map<string, number>();
  if (options.humanoid) {
    for (const [canon, name] of Object.entries(options.humanoid)) {
      const j = h.names.indexOf(name);
      if (!CANONICAL_JOINTS.includes(canon)) fail(`humanoid map: '${canon}' is not a canonical joint`);
      if (j < 0) fail(`humanoid map: joint '${name}' for ${canon} is not in the skeleton`);
      m.set(canon, j);
    }
    applyOverride(h, m, options.override, fail);
    checkAncestry(h, m, fail);
    return buildReport(h, m, m.get('Hips') ?? 0, options.lossyAngles);
  }

  let hips = findNamed(h, all, HIPS_ALIASES);
  if (hips < 0) hips = 0;
  m.set('Hips', hips);
  const below = descendants(h, hips);

  for (const [side, prefix] of [['L', 'Left'], ['R', 'Right']] as const) {
    const knee = findSided(h, below, SIDE_ALIASES.knee, side);
    if (knee < 0) fail(`no ${prefix.toLowerCase()} knee found (a joint named like ${prefix}Leg, ${side}Knee, shin.${side}); is this a humanoid rig?`);
    const upLeg = h.parents[knee];
    if (upLeg === hips) fail(`the ${prefix.toLowerCase()} knee '${h.names[knee]}' hangs directly from the hips: no thigh joint`);
    const underKnee = descendants(h, knee);
    let foot = findSided(h, underKnee, SIDE_ALIASES.foot, side);
    if (foot < 0) foot = h.children[knee][0] ?? -1;
    if (foot < 0) fail(`no ${prefix.toLowerCase()} foot below '${h.names[knee]}'`);
    let toe = findSided(h, descendants(h, foot), SIDE_ALIASES.toe, side);
    if (toe < 0) toe = h.children[foot][0] ?? -1;
    m.set(`${prefix}UpLeg`, upLeg);
    m.set(`${prefix}Leg`, knee);
    m.set(`${prefix}Foot`, foot);
    if (toe >= 0) m.set(`${prefix}ToeBase`, toe);

    const elbow = findSided(h, below, SIDE_ALIASES.elbow, side);
    if (elbow < 0) fail(`no ${prefix.toLowerCase()} elbow found (a joint named like ${prefix}ForeArm, ${side}Elbow, forearm.${side})`);
    const arm = h.parents[elbow];
    const acclaim = sideMatch(h.norm[elbow], 'radius') === side;
    let hand = findSided(h, descendants(h, elbow), acclaim ? ACCLAIM_HAND_ALIASES : SIDE_ALIASES.hand, side);
    if (hand < 0) hand = h.children[elbow][0] ?? -1;
    m.set(`${prefix}Arm`, arm);
    m.set(`${prefix}ForeArm`, elbow);
    if (hand >= 0) m.set(`${prefix}Hand`, hand);
  }

  const chest = lowestCommonAncestor(h, m.get('LeftArm')!, m.get('RightArm')!);
  if (chest < 0 || chest === hips || !isAncestor(h, hips, chest)) {
    fail('the arms do not meet on a spine above the hips: no chest joint');
  }
  m.set('Spine2', chest);
  for (const prefix of ['Left', 'Right']) {
    const armParent = h.parents[m.get(`${prefix}Arm`)!];
    if (armParent !== chest) m.set(`${prefix}Shoulder`, armParent);
  }
  const spine = between(h, hips, chest);
  if (spine.length >= 1) m.set('Spine', spine[0]);
  if (spine.length >= 2) m.set('Spine1', spine[Math.max(1, Math.floor(spine.length / 2))]);

  // Head: by name among the chest's descendants that are not in an arm; else the end of the first such chain.
  const armRoots = ['Left', 'Right'].map((p) => m.get(`${p}Shoulder`) ?? m.get(`${p}Arm`)!);
  const inArm = new Set<number>(armRoots); // the arm chains, whole (one pass each: linear in the joints)
  for (const a of armRoots) for (const d of descendants(h, a)) inArm.add(d);
  const headPool = descendants(h, chest).filter((j) => !inArm.has(j));
  let head = findNamed(h, headPool, HEAD_ALIASES);
  let neckOnly = false;
  if (head < 0 && headPool.length) {
    // No joint is named like a head: take the highest joint above the chest in the rest pose.
    const rest = restPositions(skeleton.parents, skeleton.offsets);
    head = headPool.reduce((best, j) => (rest[j * 3 + 1] > rest[best * 3 + 1] ? j : best), headPool[0]);
    neckOnly = h.parents[head] === chest; // a single joint above the chest is a neck; the head becomes virtual
  }
  if (head >= 0) {
    const neckPath = between(h, chest, head);
    if (neckOnly) m.set('Neck', head);
    else {
      m.set('Head', head);
      if (neckPath.length) m.set('Neck', neckPath[0]);
    }
  }

  applyOverride(h, m, options.override, fail);
  checkAncestry(h, m, fail);
  return buildReport(h, m, hips, options.lossyAngles);
}

function applyOverride(
  h: Hierarchy,
  m: Map<string, number>,
  override: MappingOverride | undefined,
  fail: (msg: string) => never,
): void {
  if (!override) return;
  for (const [canon, fileName] of Object.entries(override)) {
    if (!CANONICAL_JOINTS.includes(canon)) fail(`mapping override: '${canon}' is not a canonical joint (${CANONICAL_JOINTS.join(', ')})`);
    if (fileName === null) {
      m.delete(canon);
      continue;
    }
    const j = h.names.indexOf(fileName);
    if (j < 0) fail(`mapping override: file joint '${fileName}' for ${canon} not found in the rig`);
    for (const [other, k] of m) if (k === j && other !== canon) m.delete(other);
    m.set(canon, j);
  }
}

const REQUIRED = ['Hips', 'LeftUpLeg', 'LeftLeg', 'LeftFoot', 'RightUpLeg', 'RightLeg', 'RightFoot', 'LeftArm', 'LeftForeArm', 'RightArm', 'RightForeArm'];

function checkAncestry(h: Hierarchy, m: Map<string, number>, fail: (msg: string) => never): void {
  for (const r of REQUIRED) if (!m.has(r)) fail(`the rig has no joint for ${r}, which a humanoid needs`);
  if (!m.has('Spine') && !m.has('Spine1') && !m.has('Spine2')) fail('the rig has no spine joint');
  for (let c = 1; c < CANONICAL_JOINTS.length; c++) {
    const name = CANONICAL_JOINTS[c];
    const j = m.get(name);
    if (j === undefined) continue;
    let p = CANONICAL_PARENTS[c];
    while (p >= 0 && !m.has(CANONICAL_JOINTS[p])) p = CANONICAL_PARENTS[p];
    const pj = m.get(CANONICAL_JOINTS[p])!;
    if (!isAncestor(h, pj, j)) {
      fail(`${name} is mapped to '${h.names[j]}', which is not below '${h.names[pj]}' (${CANONICAL_JOINTS[p]}); fix the mapping override`);
    }
  }
}

function buildReport(h: Hierarchy, m: Map<string, number>, hips: number, lossyAngles?: Float32Array): JointMapping {
  const fileJoint = new Int32Array(CANONICAL_JOINTS.length).fill(-1);
  const mapping: Record<string, string | null> = {};
  const virtual: string[] = [];
  CANONICAL_JOINTS.forEach((name, c) => {
    const j = m.get(name);
    if (j === undefined) {
      mapping[name] = null;
      virtual.push(name);
    } else {
      fileJoint[c] = j;
      mapping[name] = h.names[j];
    }
  });
  const mapped = new Set(m.values());
  const collapsedSet = new Set<number>();
  for (let c = 1; c < CANONICAL_JOINTS.length; c++) {
    if (fileJoint[c] < 0) continue;
    let p = CANONICAL_PARENTS[c];
    while (p >= 0 && fileJoint[p] < 0) p = CANONICAL_PARENTS[p];
    for (const k of between(h, fileJoint[p], fileJoint[c])) collapsedSet.add(k);
  }
  const collapsed = [...collapsedSet].sort((a, b) => a - b);
  const ignored = h.names.map((_, j) => j).filter((j) => !mapped.has(j) && !collapsedSet.has(j));
  const lossy = lossyAngles
    ? collapsed
        .filter((j) => lossyAngles[j] > 0.5)
        .map((j) => ({ joint: h.names[j], maxAngleDeg: Math.round(lossyAngles[j] * 10) / 10 }))
    : [];
  // Joints above the hips are carried into the root; they are listed as collapsed too.
  for (let p = h.parents[hips]; p >= 0; p = h.parents[p]) {
    const i = ignored.indexOf(p);
    if (i >= 0) ignored.splice(i, 1);
    collapsed.unshift(p);
  }
  return {
    fileJoint,
    report: {
      mapping,
      virtual,
      collapsed: collapsed.map((j) => h.names[j]),
      ignored: ignored.map((j) => h.names[j]),
      lossy,
    },
  };
}
