/**
 * The capsule model of the self-contact metrics (contract/protocol.json `evaluation.selfContact`): capsules on the
 * canonical bones, which pairs of them are tested for penetration, and their segments per frame.
 */
import { CANONICAL_JOINTS, CANONICAL_PARENTS, CAPSULES, CAPSULE_NEIGHBOUR_HOPS, HAND_CAPSULES, type CapsuleSpec } from '../contract.js';

const J = CANONICAL_JOINTS.length;
const index = (name: string) => {
  const j = CANONICAL_JOINTS.indexOf(name);
  if (j < 0) throw new Error(`capsules: '${name}' is not a canonical joint`);
  return j;
};
const FROM = CAPSULES.map((c) => index(c.from));
const TO = CAPSULES.map((c) => index(c.to));

/** Bones between two canonical joints in the skeleton tree. */
function hops(a: number, b: number): number {
  const up = (j: number) => { const path: number[] = []; for (let k = j; k >= 0; k = CANONICAL_PARENTS[k]) path.push(k); return path; };
  const pa = up(a), pb = up(b);
  const common = pa.find((k) => pb.includes(k))!;
  return pa.indexOf(common) + pb.indexOf(common);
}

/** Fewest bones between a joint of capsule `i` and a joint of capsule `k`. */
function capsuleHops(i: number, k: number): number {
  let m = Infinity;
  for (const a of [FROM[i], TO[i]]) for (const b of [FROM[k], TO[k]]) m = Math.min(m, hops(a, b));
  return m;
}

/**
 * The capsule pairs `[i, k]` (indices into {@link CAPSULES}, i < k) tested for penetration: a limb capsule against
 * every body capsule and every capsule of the other side's limbs, unless their joints are within
 * {@link CAPSULE_NEIGHBOUR_HOPS} bones of each other (neighbours, e.g. a thigh and the pelvis).
 */
export const PENETRATION_PAIRS: readonly (readonly [number, number])[] = (() => {
  const out: [number, number][] = [];
  CAPSULES.forEach((ci, i) => CAPSULES.forEach((ck, k) => {
    if (k <= i || (ci.group === 'body' && ck.group === 'body') || ci.group === ck.group) return;
    if (capsuleHops(i, k) > CAPSULE_NEIGHBOUR_HOPS) out.push([i, k]);
  }));
  return out;
})();

/** The indices of the two hand capsules (left, right). */
export const HAND_INDEX: readonly number[] = HAND_CAPSULES.map((n) => {
  const i = CAPSULES.findIndex((c) => c.name === n);
  if (i < 0) throw new Error(`capsules: hand capsule '${n}' is not a capsule`);
  return i;
});

/**
 * The capsule pairs of the hand-contact metric: the two hands, then each hand against each body capsule
 * (indices into {@link CAPSULES}, as `[hand, other]`).
 */
export const HAND_CONTACT_PAIRS: readonly (readonly [number, number])[] = [
  [HAND_INDEX[0], HAND_INDEX[1]],
  ...HAND_INDEX.flatMap((h) => CAPSULES.flatMap((c, k) => (c.group === 'body' ? [[h, k] as const] : []))),
];

/** Capsule radii in cm for a character of height `H` cm: `[C]`. */
export function capsuleRadii(H: number, capsules: readonly CapsuleSpec[] = CAPSULES): Float64Array {
  return Float64Array.from(capsules, (c) => c.radius * H);
}

/**
 * The capsules' segments per frame: `[F, C, 6]` (start xyz, end xyz; cm), from world positions `[F, 22, 3]` cm of
 * a character of height `H` cm. The start is the `from` joint; the end is the `to` joint moved on by
 * `extend * H` along the unit direction from `to`'s parent to `to` (not moved where that bone has no length).
 */
export function capsuleSegments(positions: Float32Array, H: number): Float64Array {
  const F = positions.length / (J * 3), C = CAPSULES.length;
  const out = new Float64Array(F * C * 6);
  for (let f = 0; f < F; f++) {
    const base = f * J * 3;
    for (let c = 0; c < C; c++) {
      const a = base + FROM[c] * 3, b = base + TO[c] * 3, o = (f * C + c) * 6;
      let ex = 0, ey = 0, ez = 0;
      const ext = CAPSULES[c].extend * H;
      if (ext !== 0) {
        const p = base + CANONICAL_PARENTS[TO[c]] * 3;
        const dx = positions[b] - positions[p], dy = positions[b + 1] - positions[p + 1], dz = positions[b + 2] - positions[p + 2];
        const n = Math.sqrt(dx * dx + dy * dy + dz * dz);
        if (n > 0) { ex = (dx / n) * ext; ey = (dy / n) * ext; ez = (dz / n) * ext; }
      }
      out[o] = positions[a]; out[o + 1] = positions[a + 1]; out[o + 2] = positions[a + 2];
      out[o + 3] = positions[b] + ex; out[o + 4] = positions[b + 1] + ey; out[o + 5] = positions[b + 2] + ez;
    }
  }
  return out;
}
