/**
 * Time to read a one-minute Blender FBX (LAFAN1 test.bvh, first 1800 frames at 30 fps, 22 joints) with
 * readFbxMotion in Node: the median of 5 runs after one warm-up, with and without a skinned mesh.
 *   npx tsx tools/bench/fbx-read.ts
 * Needs Blender (tests/helpers/blender.ts makes and caches the files) and `.cache/data/test.bvh`.
 */
import { readFileSync, statSync } from 'node:fs';
import { readFbxMotion } from '../../src/fbx/index.js';
import type { MotionRead } from '../../src/source/reader.js';
import { blenderExport } from '../../tests/helpers/blender.js';
import { dataFile } from '../../tests/helpers/data.js';

for (const withMesh of [false, true]) {
  const path = blenderExport(dataFile('test.bvh'), { format: 'fbx', frames: 1800, scale: 0.01, withMesh });
  const bytes = new Uint8Array(readFileSync(path));
  const times: number[] = [];
  let r: MotionRead | undefined;
  for (let i = 0; i < 6; i++) {
    const t0 = performance.now();
    r = readFbxMotion(bytes, { fileName: path }) as MotionRead;
    if (i > 0) times.push(performance.now() - t0);
  }
  times.sort((a, b) => a - b);
  const m = r!.motion;
  console.log(`${withMesh ? 'with mesh   ' : 'bones only  '} ${(statSync(path).size / 1e6).toFixed(1)} MB, ${m.frameCount} frames at ${m.fps.toFixed(3)} fps, ${m.skeleton.names.length} joints: median ${times[2].toFixed(0)} ms (runs ${times.map((t) => t.toFixed(0)).join(', ')} ms)`);
}
