/**
 * BVH input and output: parsing with line-numbered errors, writing, unit detection, and conversion to and from
 * the library's `Motion` (quaternions, centimetres).
 */
export type { BvhFile, BvhJoint, ChannelName } from './types.js';
export { BvhError } from './errors.js';
export { parseBvh, MAX_BVH_FRAMES, MAX_BVH_JOINTS, type ParseBvhOptions } from './parse.js';
export { decodeBvhBytes, MAX_BVH_BYTES } from './decode.js';
export { writeBvh, type WriteBvhOptions } from './write.js';
export { detectUnits, longestBoneChain, positionChannelsRelative, UNIT_SCALE, HUMAN_HEIGHT_CM, CHAIN_TO_HEIGHT, type Units, type UnitsGuess, type PositionChannelMode } from './units.js';
export { bvhToMotion, motionToBvh, rotationOrder, type BvhToMotionOptions, type BvhMotion } from './motion.js';
