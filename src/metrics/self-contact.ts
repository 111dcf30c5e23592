/**
 * Self-contact metrics on the capsule model (./capsules.ts; docs/ARCHITECTURE.md, "Metric definitions"):
 * limb-body penetration of one clip, and how well a retarget keeps the source's hand contacts. Positions are world
 * positions `[F, 22, 3]` in cm of the canonical joints; training/metrics.py computes the same numbers.
 */
import { CANONICAL_JOINTS, CAPSULES, HAND_CONTACT } from '../contract.js';
import { HAND_CONTACT_PAIRS, PENETRATION_PAIRS, capsuleRadii, capsuleSegments } from './capsules.js';
import { segmentDistanceAt } from './segment-distance.js';

const J = CANONICAL_JOINTS.length;
const C = CAPSULES.length;

/** Limb-body penetration of one clip. */
export interface PenetrationMetrics {
  /** Mean over frames of the frame's deepest overlap `max(0, r1 + r2 - distance)` over the tested pairs, cm. */
  meanCm: number;
  /** The largest per-frame depth, cm. */
  maxCm: number;
  /** Fraction of frames with any overlap (depth > 0); 0 for an empty clip. */
  frameFrac: number;
  /** The pair (`name-name`) of the largest depth, null when nothing overlaps. */
  worstPair: string | null;
}

/**
 * Per frame the deepest capsule-capsule overlap `max(0, r1 + r2 - d)` over {@link PENETRATION_PAIRS} (d: the
 * distance between the two capsules' segments, radii `radius * H`): `depth` `[F]` cm, and `pair` `[F]` the index
 * into PENETRATION_PAIRS of the first deepest pair (-1 where nothing overlaps).
 * @param positions world positions `[F, 22, 3]`, cm
 * @param H the character's height, cm
 */
export function penetrationDepths(positions: Float32Array, H: number): { depth: Float64Array; pair: Int32Array } {
  const F = positions.length / (J * 3);
  const seg = capsuleSegments(positions, H), r = capsuleRadii(H);
  const depth = new Float64Array(F), pair = new Int32Array(F).fill(-1);
  for (let f = 0; f < F; f++) {
    let best = 0;
    PENETRATION_PAIRS.forEach(([i, k], n) => {
      const d = r[i] + r[k] - segmentDistanceAt(seg, (f * C + i) * 6, (f * C + k) * 6);
      if (d > best) { best = d; pair[f] = n; }
    });
    depth[f] = best;
  }
  return { depth, pair };
}

/** {@link PenetrationMetrics} of world positions `[F, 22, 3]` cm of a character of height `H` cm. */
export function penetrationMetrics(positions: Float32Array, H: number): PenetrationMetrics {
  const { depth, pair } = penetrationDepths(positions, H);
  let sum = 0, max = 0, hit = 0, worst = -1;
  depth.forEach((d, f) => {
    sum += d;
    if (d > 0) hit++;
    if (d > max) { max = d; worst = pair[f]; }
  });
  const F = depth.length;
  const name = worst >= 0 ? `${CAPSULES[PENETRATION_PAIRS[worst][0]].name}-${CAPSULES[PENETRATION_PAIRS[worst][1]].name}` : null;
  return { meanCm: F ? sum / F : 0, maxCm: max, frameFrac: F ? hit / F : 0, worstPair: name };
}

/** Hand-contact preservation of a retarget. */
export interface HandContactMetrics {
  /** Mean over the source's contact (frame, pair)s of `|g_out / hipHeight_out - g_src / hipHeight_src|` (g: surface gap, cm); null without contacts. */
  error: number | null;
  /** Frames with at least one source hand contact. */
  contactFrames: number;
  /** (frame, pair) contacts averaged. */
  contactPairs: number;
}

/**
 * Hand-contact preservation: over every frame and every pair of {@link HAND_CONTACT_PAIRS} (the two hands; each
 * hand and each body capsule) where the source's capsule surfaces are less than `HAND_CONTACT * H_src` apart,
 * the mean of `|g_out / hipOut - g_src / hipSrc|`, g = `d - r1 - r2` the signed gap between the two capsules'
 * surfaces (d the distance between their segments, radii on each character's own H; negative when they overlap).
 * At a touch both gaps are near 0, so the hip-height normalisation matters little there; a uniformly scaled copy
 * scores 0 exactly.
 * @param out the output's world positions `[F, 22, 3]` cm on the target (height `outH`, hip height `outHip`)
 * @param source the source's world positions `[F, 22, 3]` cm (height `srcH`, hip height `srcHip`)
 */
export function handContactMetrics(out: Float32Array, outH: number, outHip: number, source: Float32Array, srcH: number, srcHip: number): HandContactMetrics {
  if (out.length !== source.length) throw new Error(`handContactMetrics: arrays differ in length (${out.length} vs ${source.length})`);
  const F = out.length / (J * 3);
  const so = capsuleSegments(out, outH), ss = capsuleSegments(source, srcH), rs = capsuleRadii(srcH), ro = capsuleRadii(outH);
  const near = HAND_CONTACT * srcH;
  let sum = 0, pairs = 0, frames = 0;
  for (let f = 0; f < F; f++) {
    let any = false;
    for (const [i, k] of HAND_CONTACT_PAIRS) {
      const oi = (f * C + i) * 6, ok = (f * C + k) * 6;
      const gs = segmentDistanceAt(ss, oi, ok) - rs[i] - rs[k];
      if (gs >= near) continue;
      const go = segmentDistanceAt(so, oi, ok) - ro[i] - ro[k];
      sum += Math.abs(go / outHip - gs / srcHip);
      pairs++;
      any = true;
    }
    if (any) frames++;
  }
  return { error: pairs ? sum / pairs : null, contactFrames: frames, contactPairs: pairs };
}
