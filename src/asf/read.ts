/**
 * An ASF skeleton + AMC motion pair -> {@link MotionRead} (format `'asf-amc'`): the motion on the file's own
 * joints in the library's conventions (cm, Y up, local rotations, the root's global).
 *
 * The ASF/AMC rules (world frame = the ASF's, Y up, right-handed, which is also the library's):
 *   rest pose: every bone b points along `direction_b` (world) with length `length_b`; its children start at
 *     its end; the root's children start at the root;
 *   C_b = Euler(axis_b): the three angles are about x, y, z, applied in the axis order (`XYZ`: x first, about
 *     the fixed axes, so C = Rz Ry Rx; CMU writes XYZ everywhere);
 *   M_b = the AMC values as rotations applied in the dof order (`rx ry rz`: M = Rz Ry Rx);
 *   world rotation W_b = W_parent * C_b * M_b * C_b^-1 (W_root = C_root M_root C_root^-1 with C_root from
 *     `orientation`), and end_b = start_b + W_b * direction_b * length_b.
 * Joints: one per bone, at the bone's START (where its rotation applies, i.e. the parent bone's end), named as
 *   the bone, plus `root`. So joint b's local rotation is L_b = C_b M_b C_b^-1 (the rest frames are the world
 *   frame, as in a BVH whose zero pose is the ASF's rest pose), its offset is the parent bone's vector
 *   `direction_p * length_p` (zero for the root's children) and a leaf bone's own vector is its End Site.
 *   This is the layout of CMU's own BVH conversion (LHipJoint at the root, LeftUpLeg at the hip, ...).
 * Root: world position = the AMC's tx ty tz (components the root's `order` lacks: the ASF `position`).
 * Units: `:units length L` means one file unit is 1/L inch (CMU: L = 0.45, the 'cmu' unit), so cm = value *
 *   2.54 / L, unless the caller gives the units. Angles: the AMC's `:DEGREES`/`:RADIANS`, else the ASF's.
 * Frame rate: the AMC stores none; `options.fps`, else 120 (the CMU capture rate).
 * Bones with translation or length dofs (`tx ty tz l` on a bone other than the root) are refused.
 */
import type { Motion, Units, UnitsChoice } from '../types.js';
import type { MotionRead, ReadOptions } from '../source/reader.js';
import { UNIT_SCALE } from '../bvh/units.js';
import { parseAsf, type AsfDof, type AsfSkeleton } from './asf.js';
import { parseAmc } from './amc.js';
import { AsfError } from './errors.js';
import { MAX_BVH_FRAMES } from '../bvh/parse.js';

/** AMC frame rate when the caller gives none: the CMU database's capture rate. */
export const AMC_DEFAULT_FPS = 120;

/** Options of {@link readAsfAmc}: `fileName` names the AMC (the motion), `asfName` the ASF (the skeleton). */
export interface AsfReadOptions extends ReadOptions {
  /** The ASF's name in errors (default `<asf>`). */
  asfName?: string;
}

type Q = [number, number, number, number];
const qmul = (a: Q, b: Q): Q => [
  a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
  a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
  a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
  a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
];
const conj = (q: Q): Q => [q[0], -q[1], -q[2], -q[3]];

/** Rotation by `angle` radians about axis 0/1/2 (x/y/z). */
function axisQ(axis: number, angle: number): Q {
  const s = Math.sin(angle / 2), q: Q = [Math.cos(angle / 2), 0, 0, 0];
  q[axis + 1] = s;
  return q;
}

/** Rotations applied in the order given (the first one first): R = R_last * ... * R_first. Radians. */
export function appliedInOrder(axes: ArrayLike<number>, angles: ArrayLike<number>): Q {
  let q: Q = [1, 0, 0, 0];
  for (let i = 0; i < axes.length; i++) q = qmul(axisQ(axes[i], angles[i]), q);
  return q;
}

const axisIndex = (letter: string) => letter.toUpperCase().charCodeAt(0) - 88; // X = 0

/** The text of a file given as bytes (UTF-8, a byte order mark dropped) or as text. */
function textOf(x: Uint8Array | string): string {
  const s = typeof x === 'string' ? x : new TextDecoder('utf-8').decode(x);
  return s.charCodeAt(0) === 0xfeff ? s.slice(1) : s;
}

/** The units the lengths are read in: the caller's, else what the ASF's `:units length` declares. */
function unitsOf(skel: AsfSkeleton, given: Units | undefined): UnitsChoice {
  const L = skel.units.length;
  if (given !== undefined) {
    const scale = UNIT_SCALE[given];
    if (scale === undefined) throw new TypeError(`unknown units '${String(given)}' (use ${Object.keys(UNIT_SCALE).join(', ')})`);
    return { units: given, scale, detected: false, reason: `given (the ASF declares :units length ${L}, one unit = 1/${L} inch)` };
  }
  const cmu = Math.abs(L - 0.45) < 1e-9;
  const units: Units = cmu ? 'cmu' : 'inch';
  const scale = cmu ? UNIT_SCALE.cmu : 2.54 / L;
  const what = cmu ? 'the CMU unit' : L === 1 ? 'inches' : `1/${L} inch = ${+scale.toPrecision(6)} cm, reported as inch x${+(1 / L).toPrecision(6)}`;
  return { units, scale, detected: false, reason: `the ASF declares :units length ${L}: one file unit is 1/${L} inch (${what})` };
}

/** Joint order: the root, then the bones depth first in the order `:hierarchy` lists the children. */
function jointOrder(skel: AsfSkeleton): { names: string[]; parents: Int32Array } {
  const names: string[] = [], parents: number[] = [];
  const visit = (name: string, parent: number) => {
    const j = names.length;
    names.push(name); parents.push(parent);
    for (const c of skel.children.get(name) ?? []) visit(c, j);
  };
  visit('root', -1);
  return { names, parents: Int32Array.from(parents) };
}

/**
 * Read an ASF skeleton and one AMC motion of it.
 * @param asf the .asf file (bytes or text)
 * @param amc the .amc file (bytes or text)
 * @param options `fileName`: the AMC's name; `asfName`: the ASF's; `units` (else as the ASF declares);
 *   `fps` (else 120); `maxFrames` (else the BVH reader's limit)
 * @returns the motion on the ASF's joints: `[F, J, 4]` local rotations, `[F, 3]` root positions in cm, offsets
 *   `[J, 3]` cm, at `fps`; warnings; the clip list (the AMC's name)
 * @throws {AsfError} naming the file (ASF or AMC) and line for a malformed or mismatched pair (see parseAsf,
 *   parseAmc); an AMC given where the ASF belongs and the other way round
 */
export function readAsfAmc(asf: Uint8Array | string, amc: Uint8Array | string, options: AsfReadOptions): MotionRead {
  const amcName = options.fileName, asfName = options.asfName ?? '<asf>';
  const fps = options.fps ?? AMC_DEFAULT_FPS;
  if (!(Number.isFinite(fps) && fps > 0)) throw new RangeError(`fps must be a positive number, got ${fps}`);
  const skel = parseAsf(textOf(asf), asfName);
  checkDofs(skel);
  const unitsChoice = unitsOf(skel, options.units);
  const amcData = parseAmc(textOf(amc), skel, amcName, options.maxFrames ?? MAX_BVH_FRAMES);
  const motion = buildMotion(skel, amcData, unitsChoice.scale, fps);
  return {
    format: 'asf-amc', motion, unitsChoice, warnings: [...skel.warnings, ...amcData.warnings], clips: [amcName], clipIndex: 0,
  };
}

function checkDofs(skel: AsfSkeleton): void {
  for (const b of skel.bones) {
    const bad = b.dof.filter((d) => !d.startsWith('r'));
    if (bad.length) {
      throw new AsfError(skel.fileName, b.line, `bone '${b.name}' has dof ${bad.join(' ')}: bones that translate or stretch are not supported (only the root translates)`);
    }
  }
  if (skel.root.order.includes('l')) throw new AsfError(skel.fileName, 0, "the root's order has 'l' (a length dof), which a root cannot have");
}

function buildMotion(skel: AsfSkeleton, amc: ReturnType<typeof parseAmc>, scale: number, fps: number): Motion {
  const { names, parents } = jointOrder(skel);
  const J = names.length, F = amc.frameCount;
  const bone = new Map(skel.bones.map((b) => [b.name, b]));
  const offsets = new Float32Array(J * 3);
  const endSites: (Float32Array | null)[] = names.map(() => null);
  for (let k = 0; k < 3; k++) offsets[k] = skel.root.position[k] * scale;
  const vec = (name: string) => { const b = bone.get(name)!; return b.direction.map((x) => x * b.length * scale); };
  for (let j = 1; j < J; j++) {
    const p = parents[j];
    if (p > 0) offsets.set(vec(names[p]), j * 3);
    if (!skel.children.get(names[j])?.length) endSites[j] = Float32Array.from(vec(names[j]));
  }
  // Per joint: C, C^-1 and its value columns (axes, column start).
  const k = amc.angle === 'deg' ? Math.PI / 180 : 1;
  const col = new Map(amc.columns.map((c) => [c.name, c.start]));
  const frames = names.map((name) => {
    const b = name === 'root' ? null : bone.get(name)!;
    const order = b ? b.axisOrder : skel.root.axisOrder;
    // The three angles are about x, y and z; the order says which is applied first.
    const angles3 = b ? b.axis : skel.root.orientation, seq = Array.from(order, axisIndex);
    const C = appliedInOrder(seq, seq.map((a) => angles3[a]));
    const dofs: AsfDof[] = b ? b.dof : skel.root.order;
    const rot = dofs.map((d, i) => ({ axis: axisIndex(d[1]), i })).filter((_, i) => dofs[i].startsWith('r'));
    return { C, Ci: conj(C), rot, start: col.get(name) ?? -1 };
  });
  const rootT = skel.root.order.map((d, i) => ({ d, i })).filter(({ d }) => d.startsWith('t'));
  const rotations = new Float32Array(F * J * 4);
  const rootPositions = new Float32Array(F * 3);
  const { values, width } = amc;
  const axes: number[] = [], angles: number[] = [];
  for (let f = 0; f < F; f++) {
    const row = f * width;
    const root = frames[0].start;
    const pos = [skel.root.position[0], skel.root.position[1], skel.root.position[2]];
    for (const { d, i } of rootT) pos[axisIndex(d[1])] = values[row + root + i];
    for (let c = 0; c < 3; c++) rootPositions[f * 3 + c] = pos[c] * scale;
    for (let j = 0; j < J; j++) {
      const fr = frames[j];
      axes.length = angles.length = 0;
      for (const { axis, i } of fr.rot) { axes.push(axis); angles.push(values[row + fr.start + i] * k); }
      const q = axes.length ? qmul(qmul(fr.C, appliedInOrder(axes, angles)), fr.Ci) : [1, 0, 0, 0];
      rotations.set(q, (f * J + j) * 4);
    }
  }
  return { skeleton: { names, parents, offsets, endSites }, fps, frameCount: F, rotations, rootPositions };
}
