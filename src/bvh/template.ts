/**
 * A BVH hierarchy for any skeleton, so that `exportBvh` can write motion onto a rig that did not come from a
 * BVH file (a glTF character, an FBX or glTF source's skeleton).
 */
import type { Skeleton } from '../types.js';
import type { BvhFile, BvhJoint } from './types.js';

/** A BVH template of `skeleton` (cm, root 6 channels, others ZYX; one rest frame). */
export function bvhTemplateOf(skeleton: Skeleton): BvhFile {
  let start = 0;
  const joints: BvhJoint[] = skeleton.names.map((name, j) => {
    const channels: BvhJoint['channels'] = j === 0
      ? ['Xposition', 'Yposition', 'Zposition', 'Zrotation', 'Yrotation', 'Xrotation']
      : ['Zrotation', 'Yrotation', 'Xrotation'];
    const joint: BvhJoint = {
      name, parent: skeleton.parents[j], channels, channelStart: start, endSites: [],
      offset: [skeleton.offsets[j * 3], skeleton.offsets[j * 3 + 1], skeleton.offsets[j * 3 + 2]],
    };
    start += channels.length;
    return joint;
  });
  // One rest frame whose root channels equal the OFFSET, so the channels read as absolute positions.
  const values = new Float64Array(start);
  values.set(joints[0].offset, 0);
  return { joints, frameCount: 1, frameTime: 1 / 30, channelCount: start, values };
}
