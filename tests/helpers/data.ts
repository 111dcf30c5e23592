/**
 * Locating the real motion-capture files the tests run on. They are not in the repository (licences, size):
 * `python -m training fetch` downloads them into `<repo>/.cache/data/`. A missing file makes the test that
 * needs it FAIL with that instruction; nothing is skipped silently.
 */
import { existsSync, readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { rng } from './random.js';

/** `<repo>/.cache/data`. */
export const DATA_DIR = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..', '.cache', 'data');

/** The real BVH files (training/README.md, "Data and splits", plus assimp's Boxing_Toes.bvh). */
export const REAL_BVH_FILES = [
  'test.bvh', // LAFAN1, 22 joints, 30 fps, cm
  'test2.bvh', // LAFAN1
  'test3.bvh', // FreeMoCap on a Blender Rigify rig, 19 joints, 24 fps, metres, position channels everywhere
  '01_01.bvh', // CMU subject 01, 31 joints, 120 fps, CMU units
  '01_03.bvh', // CMU subject 01
  'Boxing_Toes.bvh', // assimp test model (Debian assimp-testmodels), Biovision-style names, 100 fps
] as const;

const FETCH_HINT = 'run `python -m training fetch` to download the test data';

/**
 * Path of a data file under `<repo>/.cache/data/`.
 * @throws Error naming the file and saying to run `python -m training fetch` when it is missing
 */
export function dataFile(name: string): string {
  const p = join(DATA_DIR, name);
  if (!existsSync(p)) throw new Error(`test data file ${p} is missing: ${FETCH_HINT}`);
  return p;
}

/** Whether all of `names` (default: every real BVH file) are present. */
export function hasData(names: readonly string[] = REAL_BVH_FILES): boolean {
  return names.every((n) => existsSync(join(DATA_DIR, n)));
}

/** Text of a data file (throws like {@link dataFile} when it is missing). */
export function readData(name: string): string {
  return readFileSync(dataFile(name), 'utf8');
}

/** Joint names of the synthetic rig used by {@link generateClip} (the canonical 22, in canonical order). */
export const SYNTHETIC_NAMES = ['Hips', 'Spine', 'Spine1', 'Spine2', 'Neck', 'Head', 'LeftUpLeg', 'LeftLeg', 'LeftFoot', 'LeftToeBase',
  'RightUpLeg', 'RightLeg', 'RightFoot', 'RightToeBase', 'LeftShoulder', 'LeftArm', 'LeftForeArm', 'LeftHand',
  'RightShoulder', 'RightArm', 'RightForeArm', 'RightHand'];
/** Canonical parents of {@link SYNTHETIC_NAMES} (indices into it; the file itself is written depth-first). */
export const SYNTHETIC_PARENTS = [-1, 0, 1, 2, 3, 4, 0, 6, 7, 8, 0, 10, 11, 12, 3, 14, 15, 16, 3, 18, 19, 20];
/** Rest offsets (cm) of the synthetic rig. */
export const SYNTHETIC_OFFSETS: [number, number, number][] = [[0, 0, 0], [0, 10, 0], [0, 10, 0], [0, 10, 0], [0, 15, 0], [0, 10, 0],
  [9, -5, 0], [0, -42, 0], [0, -42, 0], [0, -6, 14], [-9, -5, 0], [0, -42, 0], [0, -42, 0], [0, -6, 14],
  [4, 12, 0], [14, 0, 0], [28, 0, 0], [26, 0, 0], [-4, 12, 0], [-14, 0, 0], [-28, 0, 0], [-26, 0, 0]];


/** BVH hierarchy text of the synthetic 22-joint rig (canonical names and parents, root 6 channels, others 3). */
function hierarchy(): string {
  const children = SYNTHETIC_NAMES.map((_, j) => SYNTHETIC_PARENTS.flatMap((p, c) => (p === j ? [c] : [])));
  const out: string[] = ['HIERARCHY'];
  const walk = (j: number, d: number) => {
    const ind = '\t'.repeat(d);
    out.push(`${ind}${j === 0 ? 'ROOT' : 'JOINT'} ${SYNTHETIC_NAMES[j]}`, `${ind}{`);
    out.push(`${ind}\tOFFSET ${SYNTHETIC_OFFSETS[j].join(' ')}`);
    out.push(`${ind}\tCHANNELS ${j === 0 ? '6 Xposition Yposition Zposition ' : '3 '}Zrotation Yrotation Xrotation`);
    if (children[j].length === 0) out.push(`${ind}\tEnd Site`, `${ind}\t{`, `${ind}\t\tOFFSET 0 5 0`, `${ind}\t}`);
    for (const c of children[j]) walk(c, d + 1);
    out.push(`${ind}}`);
  };
  walk(0, 0);
  return out.join('\n');
}

/**
 * A generated clip for memory and speed tests: 1,009 distinct random frame lines (6 decimals, as exporters
 * write) cycled to `frames` lines, on a synthetic 22-joint rig (69 channels), 30 fps, cm. `distinct` holds the
 * distinct lines (frame f is `distinct[f % 1009]`).
 */
export function generateClip(frames: number, seed = 1): { text: string; distinct: string[] } {
  const r = rng(seed);
  const distinct: string[] = [];
  for (let i = 0; i < 1009; i++) {
    const v: string[] = [((r() - 0.5) * 400).toFixed(6), (90 + r() * 5).toFixed(6), ((r() - 0.5) * 400).toFixed(6)];
    for (let k = 0; k < 66; k++) v.push(((r() - 0.5) * 360).toFixed(6));
    distinct.push(v.join(' '));
  }
  const lines: string[] = new Array(frames);
  for (let f = 0; f < frames; f++) lines[f] = distinct[f % distinct.length];
  const text = `${hierarchy()}\nMOTION\nFrames: ${frames}\nFrame Time: 0.033333\n${lines.join('\n')}\n`;
  return { text, distinct };
}

