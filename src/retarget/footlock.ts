/**
 * Root-only foot locking: a post-process that removes the horizontal slide of planted feet by moving the
 * root, leaving every joint rotation (and so the pose) as the retarget made it.
 *
 * Not part of Kim et al. 2020; an option (off by default) for any retarget's output, because foot skate is
 * what users see first. A contact comes from the SOURCE (`footContacts` on the source's canonical positions,
 * the same rule the foot-skate metric uses), so the output's feet are held where the source's feet were
 * planted. For frame f > 0 the planted joints are those in contact at f-1 and f; the root's horizontal step
 * is corrected by minus the mean horizontal step those joints take in the retarget. With one foot planted
 * it then stays exactly where it landed; with both planted but moving apart (legs that disagree) the mean
 * splits the difference. Vertical motion is untouched, so the feet keep the retarget's height above the floor.
 */
import { motionPositions } from '../math/fk.js';
import { CANONICAL_JOINTS } from '../skeleton/canonical.js';
import { height } from '../skeleton/height.js';
import type { Motion } from '../skeleton/types.js';
import { FOOT_JOINT_NAMES } from '../contract.js';
import { footContacts } from '../metrics/index.js';

const FOOT_INDEX = FOOT_JOINT_NAMES.map((n) => CANONICAL_JOINTS.indexOf(n));

/**
 * Foot contacts `[F, 4]` (LeftFoot, LeftToeBase, RightFoot, RightToeBase) of a canonical source motion, by the
 * rule of the foot-skate metric (speed below 0.3 heights/s and within 0.06 heights of the clip's floor).
 */
export function sourceFootContacts(source: Motion): Uint8Array {
  return footContacts(motionPositions(source), height(source.skeleton), source.fps);
}

/**
 * The retarget `motion` with its root moved so that the foot joints marked in `contacts` do not slide
 * horizontally (see the module notes). `contacts` is `[F, 4]` for the motion's F frames, usually
 * {@link sourceFootContacts} of the source it was retargeted from (same frame count and fps).
 *
 * @returns a new motion sharing `motion`'s skeleton and rotations, with new root positions
 * @throws Error when `contacts` does not have 4 entries per frame of `motion`
 */
export function lockFeet(motion: Motion, contacts: Uint8Array): Motion {
  const F = motion.frameCount;
  if (contacts.length !== F * 4) {
    throw new Error(`lockFeet: contacts has ${contacts.length / 4} frames, the motion has ${F}`);
  }
  const J = motion.skeleton.parents.length;
  if (J !== CANONICAL_JOINTS.length) throw new Error(`lockFeet: needs a canonical (22-joint) motion, got ${J} joints`);
  const p = motionPositions(motion);
  const root = Float32Array.from(motion.rootPositions.subarray(0, F * 3));
  let cx = 0, cz = 0; // accumulated horizontal correction of the root
  for (let f = 1; f < F; f++) {
    let sx = 0, sz = 0, n = 0;
    for (let k = 0; k < 4; k++) {
      if (!contacts[f * 4 + k] || !contacts[(f - 1) * 4 + k]) continue;
      const a = ((f - 1) * J + FOOT_INDEX[k]) * 3, b = (f * J + FOOT_INDEX[k]) * 3;
      sx += p[b] - p[a];
      sz += p[b + 2] - p[a + 2];
      n++;
    }
    if (n > 0) { cx -= sx / n; cz -= sz / n; }
    root[f * 3] += cx;
    root[f * 3 + 2] += cz;
  }
  return { ...motion, rootPositions: root };
}
