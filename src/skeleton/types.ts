/**
 * Rig and motion types shared by the whole library.
 *
 * Conventions (stated once): centimetres, Y up, right-handed; quaternions (w, x, y, z), Hamilton product,
 * unit norm. A joint's rotation is local to its parent; the root's is global.
 * global_j = global_parent * local_j,  pos_j = pos_parent + rotate(global_parent, translation_j).
 */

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
    bvh: import('../bvh/types.js').BvhFile; units: string; scale: number;
    /** How the units were chosen (detected or given); set by `importBvh`/`rigFromBvh`. */
    unitsChoice?: import('../io.js').UnitsChoice;
  };
  /** Set for a rig read from a glTF/VRM character (`rigFromGltf`): how its joints sit in the file's nodes. */
  character?: import('../gltf/rig.js').GltfCharacter;
}
