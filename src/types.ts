/**
 * The library's ground floor: the types every layer shares (rigs, motion, the format-neutral motion source).
 * It imports nothing but other leaf type modules, so no layer points up through it.
 *
 * Conventions (stated once): centimetres, Y up, right-handed; quaternions (w, x, y, z), Hamilton product,
 * unit norm. A joint's rotation is local to its parent; the root's is global.
 * global_j = global_parent * local_j,  pos_j = pos_parent + rotate(global_parent, translation_j).
 */
import type { BvhFile } from './bvh/types.js';

/** Length units a motion file may be written in. `cmu`: the CMU mocap unit, 1/0.45 inch. */
export type Units = 'cm' | 'm' | 'mm' | 'inch' | 'cmu';

/** The units a file was read in and how they were chosen (shown to the user, who may override them). */
export interface UnitsChoice {
  units: Units;
  /** File units -> cm. */
  scale: number;
  /** True when detected from the rig's size, false when given (by the user or by the file itself). */
  detected: boolean;
  /** What was measured and why these units (or "given", or what the file declares). */
  reason: string;
}


/** A skeleton: joint names, parents (parent index < child index) and rest offsets in cm. */
export interface Skeleton {
  names: string[];
  /** parents[j] < j, -1 for the root (index 0). */
  parents: Int32Array;
  /** Rest offsets `[J, 3]` in cm (offset of joint j from its parent, in the parent's frame). */
  offsets: Float32Array;
  /** Optional first End Site offset per joint in cm (null where the joint has none). */
  endSites?: (Float32Array | null)[];
}

/**
 * Motion on a skeleton, all frames at once.
 * `rotations` `[F, J, 4]` local unit quaternions (root: global).
 * `rootPositions` `[F, 3]` world position of the root in cm.
 * `translations` optional `[F, J, 3]` per-frame local translations in cm for rigs whose non-root joints carry
 * position channels; when absent, joint j's translation is `skeleton.offsets[j]` for j > 0.
 */
export interface Motion {
  skeleton: Skeleton;
  fps: number;
  frameCount: number;
  rotations: Float32Array;
  rootPositions: Float32Array;
  translations?: Float32Array;
}

/** How a file rig maps onto the canonical skeleton (see docs/ARCHITECTURE.md, "Canonicalisation"). */
export interface MappingReport {
  /** canonical joint name -> file joint name, or null when the canonical joint is virtual. */
  mapping: Record<string, string | null>;
  /** canonical joints the rig lacks (made virtual). */
  virtual: string[];
  /** file joints folded into a mapped child (in-between joints). */
  collapsed: string[];
  /** file joints below the mapped ones that are ignored (fingers, end effectors, props). */
  ignored: string[];
  /**
   * Joints whose motion the canonical skeleton cannot carry exactly, so the joints below them move a little:
   * in-between joints that rotate (max angle in degrees) and joints whose position channels vary over the
   * clip (max distance from their mean, cm).
   */
  lossy: { joint: string; maxAngleDeg?: number; maxShiftCm?: number }[];
}

/**
 * Everything needed to go from a file rig to the canonical skeleton and back.
 * `skeleton` is the canonical 22-joint skeleton of this rig (its own bone lengths, canonical T-pose,
 * root offset zero). `fileJoint[c]` is the file joint index of canonical joint c, -1 for a virtual joint.
 * `restAlign` `[22, 4]` holds A_c, the constant re-orientation of each canonical joint's frame.
 */
export interface CanonicalRig {
  name: string;
  skeleton: Skeleton;
  fileSkeleton: Skeleton;
  fileJoint: Int32Array;
  restAlign: Float32Array;
  report: MappingReport;
  /** The BVH the rig came from (its hierarchy is the template for writing this rig) and its unit scale to cm. */
  source?: {
    bvh: BvhFile; units: string; scale: number;
    /** How the units were chosen (detected or given); set by `importBvh`/`rigFromBvh`. */
    unitsChoice?: UnitsChoice;
  };
  /** Set for a rig read from a glTF/VRM character (`rigFromGltf`): how its joints sit in the file's nodes. */
  character?: GltfCharacter;
}

/** A skinned glTF character as a rig: what the writer needs to turn a motion on the rig back into node animation of the same file. */
export interface GltfCharacter {
  /** glTF node index of each file joint `[J]`. */
  nodes: Int32Array;
  /** World rest rotation W_j of each file joint `[J, 4]` (w, x, y, z) in the scene frame. */
  restWorld: Float64Array;
  /** World matrix (scene units) of the root joint's parent node; identity when the root is a scene root. */
  rootParentWorld: Float64Array;
  /** Where the humanoid mapping came from. */
  humanoid: 'names' | 'vrm0' | 'vrm1';
  /** Largest distance (cm) between a joint's node-pose position and its bind-pose position, or null when no skin has inverse bind matrices. */
  bindPoseErrorCm: number | null;
  /** Things the reader noticed (node pose is not the bind pose, non-uniform scales). */
  warnings: string[];
}

/** The file formats a motion source is read from (docs/ARCHITECTURE.md, "Sources"). */
export type MotionFormat = 'bvh' | 'fbx' | 'gltf' | 'vrma' | 'asf-amc';

/**
 * A motion clip read from a file, whatever its format: the file's own skeleton and motion in the library's
 * conventions (cm, Y up), the same motion on the canonical skeleton, the units choice and the reader's warnings.
 * Every reader returns this (`importMotion`), and every front end (CLI, page, evaluation) takes it.
 */
export interface MotionSource {
  fileName: string;
  format: MotionFormat;
  /** The file's units and how they were chosen (glTF and VRMA are metres by the format; FBX declares its own). */
  units: Units;
  /** File units -> cm. */
  scale: number;
  unitsChoice: UnitsChoice;
  /** Problems the reader tolerated, for the user to see; empty when none. */
  warnings: string[];
  /** For files holding several animations (glTF, FBX stacks): the names of all, and which one was read. */
  clips: string[];
  clipIndex: number;
  rig: CanonicalRig;
  /** The motion on the canonical skeleton of this rig, at the file's frame rate. */
  clip: Motion;
  /** The motion on the file's own joints (names, parents, rest offsets in cm, Y up) at the file's frame rate. */
  fileMotion: Motion;
  /** The parsed BVH, for a BVH source (its hierarchy is the template for writing onto this rig). */
  bvh?: BvhFile;
}
