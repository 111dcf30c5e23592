/**
 * tdcn-retarget: motion retargeting with a temporal dilated convolutional network (Kim et al., 2020).
 * The public entry of the library (browser and Node; no DOM, no three.js). See docs/ARCHITECTURE.md.
 */
export type { BvhFile, BvhJoint, ChannelName } from './bvh/types.js';
export * from './bvh/index.js';

export type { Skeleton, Motion, MappingReport, CanonicalRig } from './skeleton/types.js';
export {
  CANONICAL_JOINTS, CANONICAL_PARENTS, CANONICAL_CHILDREN, BONE_DIRECTIONS, LEAF_DIRECTIONS, jointIndex,
} from './skeleton/canonical.js';
export { mapJoints, normaliseJointName, MappingError, type MappingOverride, type JointMapping } from './skeleton/mapping.js';
export { buildCanonicalRig, canonicalise, motionToCanonical, canonicalToMotion, VIRTUAL_LEAF_LENGTH } from './skeleton/canonicalise.js';
export { height, hipHeight } from './skeleton/height.js';
export { HEIGHT_JOINTS, FOOT_JOINTS, FOOT_JOINT_NAMES, JOINT_COUNT, INPUT_BLOCKS, OUTPUT_BLOCKS } from './contract.js';
export { scaleRig, type Proportions } from './skeleton/proportions.js';
export { TARGET_PRESETS, presetRig, type TargetPreset } from './skeleton/presets.js';
export { importBvh, importParsedBvh, rigFromBvh, exportBvh, NonFiniteError, type ImportedClip, type ImportOptions, type UnitsChoice } from './io.js';

export * from './math/quat.js';
export { forwardKinematics, motionPositions, restPositions, type FkResult } from './math/fk.js';
export { bestFitRotation } from './math/align.js';

export { copyRetarget } from './retarget/copy.js';
export { lockFeet, sourceFootContacts } from './retarget/footlock.js';
export * from './retarget/resample.js';
export * from './model/index.js';
export * from './metrics/index.js';
export * from './gltf/index.js';
