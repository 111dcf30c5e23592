/**
 * REFERENCE ONLY (tests, tools/bench/stages.ts): `exportBvh` of src/io.ts as it was at commit cb4dc33 (the
 * separate finiteness scan, then the string-per-number writer), kept verbatim on the reference copies of
 * canonicalToMotion, motionToBvh and writeBvh (only imports and this note changed). Do not edit or speed up.
 */
import type { BvhFile } from '../../src/bvh/types.js';
import type { CanonicalRig, Motion } from '../../src/types.js';
import { NonFiniteError } from '../../src/io.js';
import { canonicalToMotion } from './reference-canonicalise.js';
import { motionToBvh } from './reference-bvh-motion.js';
import { writeBvh } from './reference-bvh-writer.js';

/** The first non-finite number of a BVH file to be written, as a {@link NonFiniteError}; null when all are finite. */
function firstNonFinite(bvh: BvhFile): NonFiniteError | null {
  for (const j of bvh.joints) {
    if (!j.offset.every(Number.isFinite) || !j.endSites.every((e) => e.every(Number.isFinite))) {
      return new NonFiniteError(j.name, 0, 'OFFSET');
    }
  }
  const { values, channelCount: C } = bvh;
  for (let i = 0; i < values.length; i++) {
    if (Number.isFinite(values[i])) continue;
    const c = i % C;
    const joint = bvh.joints.find((j) => c >= j.channelStart && c < j.channelStart + j.channels.length)!;
    return new NonFiniteError(joint.name, Math.floor(i / C) + 1, `${joint.channels[c - joint.channelStart]} = ${values[i]}`);
  }
  if (!Number.isFinite(bvh.frameTime) || !(bvh.frameTime > 0)) return new NonFiniteError(bvh.joints[0].name, 0, `Frame Time ${bvh.frameTime}`);
  return null;
}

/**
 * Write a canonical clip (on `rig.skeleton`) as BVH in the rig's own joint names, rest pose, channel orders
 * and units. `template`/`scale` default to the BVH the rig came from.
 * @returns the BVH text; every number in it is finite
 * @throws {NonFiniteError} naming the joint and frame when a value would not be finite (nothing is returned)
 */
export function exportBvh(clip: Motion, rig: CanonicalRig, template?: BvhFile, scale?: number): string {
  const bvh = template ?? rig.source?.bvh;
  const s = scale ?? rig.source?.scale;
  if (!bvh || s === undefined) throw new Error(`exportBvh: rig '${rig.name}' has no BVH template; pass one`);
  const out = motionToBvh(canonicalToMotion(clip, rig), bvh, s);
  const bad = firstNonFinite(out);
  if (bad) throw bad;
  return writeBvh(out);
}
