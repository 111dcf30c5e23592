/**
 * Canonicalisation does not depend on scale (issue 9, section 1): every rig the tests know, scaled by s,
 * gets canonical offsets s times the unscaled ones, and the copy onto the scaled rig is the source scaled by s
 * (about the first frame's horizontal root, as the copy scales it), in the canonical skeleton and on the rig's
 * own joints.
 */
import { describe, expect, it } from 'vitest';
import {
  canonicalToMotion, copyRetarget, forwardKinematics, importParsedBvh, rigFromBvh, type Motion,
} from '../src/index.js';
import { bestFitRotation } from '../src/math/align.js';
import { rigCorpus } from './helpers/rig-corpus.js';
import { scaledBvh } from './helpers/rigs.js';

const SCALES = [0.5, 0.8, 1.25, 2];

/** World positions `[F, J, 3]` of a motion. */
const positions = (m: Motion) =>
  forwardKinematics(m.skeleton.parents, m.skeleton.offsets, m.rotations, m.rootPositions, m.translations).positions;

/** Largest |b - (o + s (a - o))| over all frames and joints, o = (x0, 0, z0). */
function worstScaled(a: Float32Array, b: Float32Array, s: number, x0: number, z0: number): number {
  let worst = 0;
  for (let i = 0; i < a.length; i += 3) {
    const d = Math.hypot(b[i] - (x0 + s * (a[i] - x0)), b[i + 1] - s * a[i + 1], b[i + 2] - (z0 + s * (a[i + 2] - z0)));
    if (d > worst) worst = d;
  }
  return worst;
}

describe('canonicalisation is independent of the rig scale', () => {
  for (const { name, bvh } of rigCorpus(60)) {
    it(`${name}: canonical offsets and the copy scale by s in {${SCALES.join(', ')}}`, () => {
      const src = importParsedBvh(bvh, { fileName: name });
      const srcPos = positions(src.clip);
      const srcFile = positions(canonicalToMotion(src.clip, src.rig));
      const x0 = src.clip.rootPositions[0], z0 = src.clip.rootPositions[2];
      const o = src.rig.skeleton.offsets;
      for (const s of SCALES) {
        const rig = rigFromBvh(scaledBvh(bvh, s), { fileName: `${name} x${s}`, units: src.units });
        let worst = 0;
        for (let i = 0; i < o.length; i++) worst = Math.max(worst, Math.abs(rig.skeleton.offsets[i] - s * o[i]));
        expect(worst, `canonical offsets at s = ${s} (cm)`).toBeLessThan(1e-4);

        const copy = copyRetarget(src.clip, rig.skeleton);
        expect(worstScaled(srcPos, positions(copy), s, x0, z0), `copy, canonical joints, s = ${s} (cm)`).toBeLessThan(2e-3);
        const onFile = positions(canonicalToMotion(copy, rig));
        expect(worstScaled(srcFile, onFile, s, x0, z0), `copy, the rig's own joints, s = ${s} (cm)`).toBeLessThan(2e-3);
      }
    });
  }
});

describe('bestFitRotation where the fit is not unique', () => {
  it('two opposite directions: the smallest of the equally good rotations, whatever the rounding', () => {
    // CMU's hips (+-x canonical) onto its LeftUpLeg/RightUpLeg offsets (CMU units x 5.644 cm, float32, as the
    // library stores them) at several scales: any turn about the line fits as well, and the noise of one
    // rounding (s = 0.8) used to pick a half turn about x. The answer is the minimal rotation at every scale.
    const from: [number, number, number][] = [[1, 0, 0], [-1, 0, 0]];
    const unit = (v: number[]) => { const n = Math.hypot(v[0], v[1], v[2]); return v.map((x) => x / n) as [number, number, number]; };
    for (const k of [1, 0.8, 1.25, 0.5, 2]) {
      const c = 5.644444 * k;
      const l = [1.36306 * c, -1.79463 * c, 0.83929 * c].map(Math.fround), r = [-1.30552 * c, -1.79463 * c, 0.83929 * c].map(Math.fround);
      const q = bestFitRotation(from, [unit(l), unit(r)]);
      // The best direction for +x is the normalised difference of the two targets; minimal rotation onto it.
      const d = unit([unit(l)[0] - unit(r)[0], unit(l)[1] - unit(r)[1], unit(l)[2] - unit(r)[2]]);
      const w = Math.sqrt((1 + d[0]) / 2); // minimal rotation x -> d: w = cos(theta / 2), axis = x cross d
      expect(q[0]).toBeCloseTo(w, 9);
      expect(q[1]).toBeCloseTo(0, 9);
      expect(q[2] * w * 2).toBeCloseTo(-d[2], 9);
      expect(q[3] * w * 2).toBeCloseTo(d[1], 9);
    }
  });
});
