/**
 * tdcn-retarget: motion retargeting with a temporal dilated convolutional network (Kim et al., 2020).
 * The public entry of the library (browser and Node; no DOM, no three.js). See docs/ARCHITECTURE.md.
 *
 * The public API is listed here name by name (no `export *`): everything else in src/ is internal and may
 * change. The README's API table lists the same names (tests/public-api.test.ts keeps the two equal).
 */

// The shared contract (contract/canonical.json, contract/protocol.json).
export {
  CANONICAL_JOINTS, CANONICAL_PARENTS, JOINT_COUNT, BONE_DIRECTIONS, LEAF_DIRECTIONS, HEIGHT_JOINTS, FOOT_JOINTS,
  FOOT_JOINT_NAMES, INPUT_BLOCKS, OUTPUT_BLOCKS, SHORT_WINDOW, SHORT_MIN_TAIL, FLOOR_PERCENTILE, CONTACT_SPEED,
  CONTACT_HEIGHT, BELOW_FLOOR_TOLERANCE_CM, UNIFORM_SCALES, type FeatureBlock,
} from './contract.js';

// BVH text in and out.
export type { BvhFile, BvhJoint, ChannelName } from './bvh/types.js';
export { BvhError } from './bvh/errors.js';
export { parseBvh, MAX_BVH_FRAMES, MAX_BVH_JOINTS, type ParseBvhOptions } from './bvh/parse.js';
export { decodeBvhBytes, MAX_BVH_BYTES } from './bvh/decode.js';
export { writeBvh, type WriteBvhOptions } from './bvh/write.js';
export { detectUnits, UNIT_SCALE, type Units, type UnitsGuess, type PositionChannelMode } from './bvh/units.js';
export { bvhToMotion, motionToBvh, rotationOrder, type BvhToMotionOptions, type BvhMotion } from './bvh/motion.js';

// Rigs: mapping, canonical skeleton, presets, import and export.
export type { Skeleton, Motion, MappingReport, CanonicalRig, MotionSource, MotionFormat, GltfCharacter } from './types.js';
export { CANONICAL_CHILDREN, jointIndex } from './skeleton/canonical.js';
export { mapJoints, normaliseJointName, MappingError, type MappingOverride, type JointMapping } from './skeleton/mapping.js';
export { buildCanonicalRig, canonicalise, motionToCanonical, canonicalToMotion, VIRTUAL_LEAF_LENGTH } from './skeleton/canonicalise.js';
export { height, hipHeight } from './skeleton/height.js';
export { mirrorMotion, mirrorSkeleton } from './skeleton/mirror.js';
export { scaleRig, type Proportions } from './skeleton/proportions.js';
export { TARGET_PRESETS, presetRig, type TargetPreset } from './skeleton/presets.js';
export { importBvh, importParsedBvh, readBvhMotion, rigFromBvh, exportBvh, NonFiniteError, type ImportedClip, type ImportOptions, type UnitsChoice } from './io.js';

// Motion sources of every format: one reader contract, content sniffing, one import.
export type { MotionRead, MotionReader, ReadOptions } from './source/reader.js';
export { sniffFormat, type Sniffed } from './source/sniff.js';
export { importMotion, SourceError, READABLE_FORMATS, type ImportMotionOptions } from './source/import.js';
export { sourceFromRead, type FinishOptions } from './source/finish.js';
export { bvhTemplateOf } from './bvh/template.js';

// ASF/AMC (Acclaim skeleton + motion, e.g. the CMU database): a pair of files, so its own entry.
export { AsfError } from './asf/errors.js';
export { readAsfAmc, AMC_DEFAULT_FPS, type AsfReadOptions } from './asf/read.js';
export { importAsfAmc, type ImportAsfAmcOptions } from './source/asf.js';

// Math: quaternions (w, x, y, z), forward kinematics, rotation fitting.
export {
  qmul, qrot, qconj, qinv, qnormalize, QUAT_IDENTITY, qfromAxisAngle, qfromUnitVectors, qslerpAt, qfromEulerDeg,
  qtoEulerDeg, qtoMatrix, type Quat, type Vec3, type EulerOrder,
} from './math/quat.js';
export { forwardKinematics, motionPositions, restPositions, type FkResult } from './math/fk.js';
export { bestFitRotation } from './math/align.js';

// Retargeting: the classical copy, frame rates, foot clean-up.
export { copyRetarget } from './retarget/copy.js';
export {
  CLEAN_FEET_DEFAULTS, cleanFeet, sourceFootContacts, type CleanFeetOptions, type SourceFootContacts,
} from './retarget/cleanfeet.js';
export { solveTwoBone, twoBoneLeg, type TwoBoneLeg } from './math/ik.js';
export { resampleMotion, resampledFrameCount } from './retarget/resample.js';
export {
  METHODS, retargetMotion, type Method, type NetworkRetargeter, type RetargetMotionOptions, type RetargetMotionResult,
} from './retarget/pipeline.js';

// The learned retargeter: model bundle, features, sessions, createRetargeter.
export {
  BundleError, loadBundle,
  type BundleSource, type LoadBundleOptions, type ModelBundle, type ModelMeta, type RootNormalisation, type StreamMeta,
  type StreamState, type TrainingDataEntry,
} from './model/bundle.js';
export {
  INPUT_CHANNELS, OUTPUT_CHANNELS, buildInputFeatures, decodeOutput, normaliseFeatures, referenceOffsets, type InputFeatures,
} from './model/features.js';
export {
  BackendError, createSession, defaultNumThreads, useOrt, webGpuAvailability,
  type Backend, type BackendAttempt, type ExtraInputs, type ModelSession, type RunOutput, type SessionOptions,
} from './model/session.js';
export { DEFAULT_WINDOW_SIZE } from './model/infer.js';
export {
  createRetargeter, MAX_MODEL_FRAMES,
  type RetargetOptions, type RetargetResult, type Retargeter, type RetargeterOptions,
} from './model/retargeter.js';
export {
  createStreamRetargeter, createCopyStream,
  type StreamEngine, type StreamFrame, type StreamOutputFrame, type StreamRetargeter, type StreamRetargeterOptions, type CopyStreamOptions,
} from './model/stream.js';
export type { OnlineCleanFeetOptions } from './retarget/cleanfeet-online.js';
export { openBvhFeed, isFeedHeaderEnd, type BvhFeed } from './bvh-feed.js';

// Metrics (docs/ARCHITECTURE.md, "Metric definitions").
export {
  mseHLong, mseHShort, shortWindows, footContacts, footSkate, rmsError, meanAcceleration, smoothnessRatio,
  floorHeight, targetFloor, contactMetrics, kneeAngles, kneePop, type ContactMetrics,
} from './metrics/index.js';
export { segmentDistance } from './metrics/segment-distance.js';
export { CAPSULES, HAND_CONTACT, type CapsuleSpec } from './contract.js';
export { PENETRATION_PAIRS, HAND_CONTACT_PAIRS, capsuleRadii, capsuleSegments } from './metrics/capsules.js';
export {
  penetrationDepths, penetrationMetrics, handContactMetrics, type PenetrationMetrics, type HandContactMetrics,
} from './metrics/self-contact.js';
export { SIDE_BIAS_LIMBS, boneDirectionAngles, type BoneDirectionAngles, type LimbAngle } from './metrics/bone-direction.js';

// Characters: skinned glTF / GLB / VRM as targets, and the retargeted animation written back.
export { GltfError, readGltf, writeGlb, isGlb, type GltfDocument, type GltfJson } from './gltf/container.js';
export { rigFromGltf, type GltfRigOptions } from './gltf/rig.js';
export { readGltfMotion } from './gltf/motion.js';
export { readVrmaMotion, isVrma } from './vrma/read.js';
export { writeVrma, restHipsHeight, VRMA_BONES, VRM_REQUIRED_BONES, type WriteVrmaOptions } from './vrma/write.js';
export { addAnimationToGltf, gltfNodeTracks, type AddAnimationOptions, type GltfNodeTrack } from './gltf/animation.js';
