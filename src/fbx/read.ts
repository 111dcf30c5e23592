/**
 * The FBX motion reader (binary FBX 7.x and ASCII FBX): the skeleton and one animation stack, in the
 * library's conventions (cm, Y up; see src/types.ts and the contract in src/source/reader.ts).
 *
 * Steps: (1) check the file and read GlobalSettings ourselves (header.ts), (2) check the raw curve keys
 * (keys.ts), (3) parse it with three's FBXLoader under the file's axis conversion (scene.ts, settings.ts),
 * (4) pick the skeleton and its rest pose (joints.ts), (5) choose the clip, frame rate and units, (6) sample
 * the clip at the file's frame rate and turn world poses into local rotations (sample.ts).
 */
import type { MotionRead, MotionReader, ReadOptions } from '../source/reader.js';
import { FbxError } from './error.js';
import { readFbxHeader } from './header.js';
import { checkCurveKeys } from './keys.js';
import { pickJoints } from './joints.js';
import { frameGrid, sampleMotion } from './sample.js';
import { loadFbxScene } from './scene.js';
import { fbxAxisConversion, fbxFrameRate, fbxUnits } from './settings.js';
import type { AnimationClip } from 'three';

/**
 * Read an FBX file's skeleton and animation.
 * @param bytes the whole file
 * @param options `fileName` (in every message), `clip` (stack name or index; the first by default), `units`
 *   (overrides UnitScaleFactor), `maxFrames`
 * @returns format 'fbx', the motion (`rotations [F, J, 4]`, `rootPositions [F, 3]` cm, `translations [F, J, 3]`
 *   only when non-root joints' translations are animated), units as the file declares them, stack names
 * @throws {FbxError} one line naming the file: not FBX, truncated, no skeleton, no animation stack, unknown
 *   clip, zero-length clip, NaN keys, too many frames
 */
export const readFbxMotion: MotionReader = (bytes: Uint8Array, options: ReadOptions): MotionRead => {
  try {
    return readFbx(bytes, options);
  } catch (e) {
    if (e instanceof FbxError) throw e;
    // anything else is a file this reader (or three) did not foresee: still one line naming the file
    const msg = (e instanceof Error ? e.message : String(e)).split('\n')[0];
    throw new FbxError(options.fileName, `could not be read: ${msg}`, e);
  }
};

function readFbx(bytes: Uint8Array, options: ReadOptions): MotionRead {
  const fileName = options.fileName;
  const header = readFbxHeader(bytes, fileName);
  const warnings: string[] = [];
  const axes = fbxAxisConversion(header.settings);
  if (axes.warning) warnings.push(axes.warning);
  checkCurveKeys(bytes, header, fileName);
  const { root, clips } = loadFbxScene(bytes, header, axes.matrix, fileName);
  const joints = pickJoints(root, axes.matrix, fileName);
  warnings.push(...joints.warnings);
  if (clips.length === 0) throw new FbxError(fileName, 'has no animation stack; as a target it is a skeleton');
  const clipIndex = chooseClip(clips, options.clip, fileName);
  const clip = clips[clipIndex];
  const rate = fbxFrameRate(header.settings);
  const fps = rate?.fps ?? keySpacingFps(clip, warnings);
  const unitsChoice = fbxUnits(header.settings, options.units);
  const grid = frameGrid(clip, fps, fileName, options.maxFrames);
  const motion = sampleMotion(root, clip, joints, grid, unitsChoice.scale);
  return { format: 'fbx', motion, unitsChoice, warnings, clips: clips.map((c) => c.name), clipIndex };
}

/** The clip by name or index (the first when not given). */
function chooseClip(clips: AnimationClip[], want: string | number | undefined, fileName: string): number {
  if (want === undefined) return 0;
  const i = typeof want === 'number' ? want : clips.findIndex((c) => c.name === want);
  if (!Number.isInteger(i) || i < 0 || i >= clips.length) {
    throw new FbxError(fileName, `has no animation ${typeof want === 'number' ? `number ${want}` : `"${want}"`}; its animation stacks are ${clips.map((c, k) => `${k}: "${c.name}"`).join(', ')}`);
  }
  return i;
}

/**
 * Frame rate from the keys' spacing, for files whose GlobalSettings give no TimeMode: the median step between
 * neighbouring keys (the loader adds keys inside rotation steps of 180 degrees or more; the median ignores
 * them), rounded to 0.001 fps; 30 when no track has two keys.
 */
function keySpacingFps(clip: AnimationClip, warnings: string[]): number {
  const steps: number[] = [];
  for (const t of clip.tracks) for (let i = 1; i < t.times.length; i++) if (t.times[i] > t.times[i - 1]) steps.push(t.times[i] - t.times[i - 1]);
  steps.sort((a, b) => a - b);
  const dt = steps.length ? steps[steps.length >> 1] : NaN;
  const fps = dt > 0 ? Math.round(1000 / dt) / 1000 : 30;
  warnings.push(`the file declares no frame rate (GlobalSettings TimeMode); sampled at ${fps} fps${dt > 0 ? ', the spacing of its keys' : ''}`);
  return fps;
}
