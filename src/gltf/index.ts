/** Skinned glTF / GLB / VRM characters as retargeting targets, and the retargeted animation written back. */
export { GltfError, readGltf, writeGlb, isGlb, type GltfDocument, type GltfJson } from './container.js';
export { rigFromGltf, vrmHumanBones, GLTF_UNIT_CM, type GltfCharacter, type GltfRigOptions } from './rig.js';
export { addAnimationToGltf, gltfNodeTracks, type AddAnimationOptions, type GltfNodeTrack } from './animation.js';
