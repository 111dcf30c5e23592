/**
 * Every rig the tests know, as BVH files with some motion: one synthetic humanoid per naming family the mapper
 * knows, the bundled samples, the fetched real clips (.cache/data), the preset rigs' sources, CMU subject 131
 * and one clip of each Bandai Namco set from ../shared/data. A missing fetched file fails (dataFile); the
 * shared data is read where the checkout has it beside it (as on every machine of this project).
 */
import { existsSync, readdirSync, readFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { parseBvh } from '../../src/bvh/index.js';
import type { BvhFile } from '../../src/bvh/types.js';
import { PRESET_SOURCES } from '../../src/skeleton/preset-rigs.js';
import { readData, REAL_BVH_FILES } from './data.js';
import { rng } from './random.js';
import { firstFrames, humanoid, RIG_FAMILIES, rigBvh } from './rigs.js';

const REPO = resolve(import.meta.dirname, '..', '..');
const SHARED = resolve(REPO, '..', 'shared', 'data');

/** A named rig with motion. */
export interface CorpusRig { name: string; bvh: BvhFile }

/**
 * The corpus, each clip cut to its first `frames` frames.
 * Synthetic families move: root within 40 cm, every joint within +-40 degrees per axis (seeded).
 */
export function rigCorpus(frames = 60): CorpusRig[] {
  const out: CorpusRig[] = [];
  RIG_FAMILIES.forEach((fam, i) => {
    const r = rng(100 + i);
    const text = rigBvh(humanoid(fam.rig, fam.side), frames, (_f, c) => (c < 3 ? (c === 1 ? 90 : 0) + (r() - 0.5) * 40 : (r() - 0.5) * 80));
    out.push({ name: `family: ${fam.name}`, bvh: parseBvh(text, { fileName: fam.name }) });
  });
  const samples = join(REPO, 'public', 'samples');
  for (const f of readdirSync(samples).filter((n) => n.endsWith('.bvh')).sort()) {
    out.push({ name: `sample: ${f}`, bvh: parseBvh(readFileSync(join(samples, f), 'utf8'), { fileName: f }) });
  }
  for (const f of REAL_BVH_FILES) out.push({ name: `data: ${f}`, bvh: parseBvh(readData(f), { fileName: f }) });
  for (const p of PRESET_SOURCES) out.push({ name: `preset rig: ${p.name}`, bvh: parseBvh(p.bvh, { fileName: p.name }) });
  const shared = [join(SHARED, 'cmu'), join(SHARED, 'bandai', 'dataset-1'), join(SHARED, 'bandai', 'dataset-2')];
  for (const dir of shared.filter(existsSync)) {
    const files = readdirSync(dir).filter((n) => n.endsWith('.bvh')).sort();
    for (const f of dir.includes('bandai') ? files.slice(0, 1) : files) {
      out.push({ name: `shared: ${f}`, bvh: parseBvh(readFileSync(join(dir, f), 'utf8'), { fileName: f }) });
    }
  }
  return out.map((c) => ({ name: c.name, bvh: firstFrames(c.bvh, frames) }));
}
