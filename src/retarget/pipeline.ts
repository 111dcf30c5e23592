/**
 * The one retargeting pipeline every front end calls (the CLI, the page, the evaluation): a source clip and a
 * target rig -> the target's motion by the chosen method, optionally with the foot clean-up. A method, an
 * option or a new source format is added here once.
 *
 *   const src = await importMotion(bytes, { fileName });
 *   const { motion } = await retargetMotion(src, presetRig('child'), { method: 'tdcn', retargeter, cleanFeet: true });
 */
import type { CanonicalRig, Motion, MotionSource, Skeleton } from '../types.js';
import type { RetargetOptions, RetargetResult } from '../model/retargeter.js';
import { copyRetarget } from './copy.js';
import { cleanFeet, sourceFootContacts, type CleanFeetOptions, type SourceFootContacts } from './cleanfeet.js';

/** The retargeting methods: the network (`tdcn`) and the classical copy of local rotations (`copy`). */
export const METHODS = ['tdcn', 'copy'] as const;
/** One of {@link METHODS}. */
export type Method = (typeof METHODS)[number];

/** Whatever runs the network: the library's `Retargeter`, or the page's worker client with the same method. */
export interface NetworkRetargeter {
  retarget(source: Motion, target: Skeleton, options?: RetargetOptions): Promise<RetargetResult>;
}

/** Options of {@link retargetMotion}. */
export interface RetargetMotionOptions {
  /** Default `tdcn`. */
  method?: Method;
  /** Runs the network; required for `tdcn` (`createRetargeter(await loadBundle(dir))`). */
  retargeter?: NetworkRetargeter;
  /** The contact-aware foot clean-up after the retarget (true for the defaults, or its options). */
  cleanFeet?: boolean | CleanFeetOptions;
  /** The source's foot contacts when already computed (else computed here when `cleanFeet` is on). */
  contacts?: SourceFootContacts;
  /** Frames per inference window (`tdcn`). */
  window?: number;
  signal?: AbortSignal;
  /** Inference progress in frames (`tdcn`). */
  onProgress?: (done: number, total: number) => void;
}

/** What {@link retargetMotion} returns. */
export interface RetargetMotionResult {
  /** The target's motion on `target.skeleton`, at the source's frame rate and length (cleaned when asked). */
  motion: Motion;
  /** The method's output before the clean-up (the same object as `motion` without it). */
  raw: Motion;
  method: Method;
  /** Where the network ran (`tdcn` only). */
  backend?: RetargetResult['backend'];
  /** Milliseconds of the method (inference for `tdcn`), without the clean-up. */
  ms: number;
  /** The source's contacts, when the clean-up ran. */
  contacts?: SourceFootContacts;
}

const isSource = (s: MotionSource | Motion): s is MotionSource => 'clip' in s && 'rig' in s;
const skeletonOf = (t: CanonicalRig | Skeleton): Skeleton => ('skeleton' in t ? t.skeleton : t);
const now = () => (typeof performance !== 'undefined' ? performance.now() : Date.now());

/**
 * Retarget a source clip onto a target.
 * @param source a {@link MotionSource} (from `importMotion`) or a canonical clip `Motion`
 * @param target the target rig (or its canonical skeleton)
 * @param options method, the network, clean-up, window, cancellation, progress
 * @returns the target's motion (canonical skeleton of the target), its raw version and timings
 * @throws TypeError for an unknown method or `tdcn` without a retargeter; what the method throws otherwise
 */
export async function retargetMotion(
  source: MotionSource | Motion, target: CanonicalRig | Skeleton, options: RetargetMotionOptions = {},
): Promise<RetargetMotionResult> {
  const clip = isSource(source) ? source.clip : source;
  const skeleton = skeletonOf(target);
  const method = options.method ?? 'tdcn';
  let raw: Motion, backend: RetargetResult['backend'] | undefined, ms: number;
  if (method === 'copy') {
    const t0 = now();
    raw = copyRetarget(clip, skeleton);
    ms = now() - t0;
  } else if (method === 'tdcn') {
    if (!options.retargeter) throw new TypeError("retargetMotion: method 'tdcn' needs options.retargeter (createRetargeter(bundle))");
    const r = await options.retargeter.retarget(clip, skeleton, { windowSize: options.window, signal: options.signal, onProgress: options.onProgress });
    raw = r.motion; backend = r.backend; ms = r.ms;
  } else {
    throw new TypeError(`retargetMotion: unknown method '${String(method)}' (use ${METHODS.join(' or ')})`);
  }
  if (!options.cleanFeet) return { motion: raw, raw, method, backend, ms };
  const contacts = options.contacts ?? sourceFootContacts(clip);
  const motion = cleanFeet(raw, contacts, options.cleanFeet === true ? {} : options.cleanFeet);
  return { motion, raw, method, backend, ms, contacts };
}
