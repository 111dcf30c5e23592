/**
 * The canonical 22-joint skeleton: the contract's joints (src/contract.ts, from contract/canonical.json, shared
 * with the Python package) and what derives from them (index lookup, children).
 */
import { CANONICAL_JOINTS, CANONICAL_PARENTS } from '../contract.js';

export { BONE_DIRECTIONS, CANONICAL_JOINTS, CANONICAL_PARENTS, JOINT_COUNT, LEAF_DIRECTIONS } from '../contract.js';

/** Index of a canonical joint by name (throws for an unknown name). */
export function jointIndex(name: string): number {
  const i = CANONICAL_JOINTS.indexOf(name);
  if (i < 0) throw new Error(`unknown canonical joint '${name}'`);
  return i;
}

/** Canonical children of each joint, in index order. */
export const CANONICAL_CHILDREN: readonly number[][] = CANONICAL_JOINTS.map((_, j) =>
  CANONICAL_JOINTS.map((__, c) => c).filter((c) => CANONICAL_PARENTS[c] === j),
);
