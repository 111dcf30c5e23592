/** One of the six BVH channel names. */
export type ChannelName =
  | 'Xposition' | 'Yposition' | 'Zposition'
  | 'Xrotation' | 'Yrotation' | 'Zrotation';

/** A joint of a BVH hierarchy, in file order (a parent always comes before its children). */
export interface BvhJoint {
  /** Joint name as written in the file (may contain spaces, colons, prefixes). */
  name: string;
  /** Index of the parent joint in `BvhFile.joints`, -1 for the root. */
  parent: number;
  /** OFFSET in file units. */
  offset: [number, number, number];
  /** Channels in file order; the order of the rotation channels is the order of application (R = R1 * R2 * R3). */
  channels: ChannelName[];
  /** Index of this joint's first value inside one frame row of `BvhFile.values`. */
  channelStart: number;
  /** OFFSETs of this joint's End Site blocks (usually zero or one), in file units. */
  endSites: [number, number, number][];
  /** 1-based line of the joint's `ROOT`/`JOINT` keyword in the file it was read from (absent for built files). */
  line?: number;
}

/** A parsed BVH file, values exactly as written (file units, degrees). */
export interface BvhFile {
  joints: BvhJoint[];
  frameCount: number;
  /** Seconds per frame (> 0). */
  frameTime: number;
  /** Total number of channels per frame (sum of all joints' channel counts). */
  channelCount: number;
  /** Motion values, row-major `[frameCount, channelCount]`. Float64 so that write(parse(x)) is lossless. */
  values: Float64Array;
  /** Problems the reader tolerated (e.g. more frame lines than `Frames:` declares); absent when none. */
  warnings?: string[];
}
