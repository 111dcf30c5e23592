/**
 * The page's state, in one place: the source clip, the target (a preset, a BVH file or a character, and the
 * files dropped so far), the proportion factors, the view choices (method, show both, clean feet), the model's
 * state, the error flag and the results of the current source and target. `current()` is the one
 * derivation of what the page shows and exports: the result of the method on screen, its ghost, both cleaned
 * while "Clean feet" is on. main.ts changes the state on user actions and draws from `current()`.
 *
 * ```ts
 * const state = new PageState({ method: 'tdcn', showBoth: false, cleanFeet: false });
 * state.setSource(imported, text, {});
 * const gen = state.startRetarget();              // the target's rig for this generation
 * state.setCopy(copyRetarget(clip, state.targetRig!.skeleton));
 * state.setTdcn(gen, r);                          // false when a newer source or target came since
 * const { result, shown, ghost } = state.current();
 * ```
 */
import {
  cleanFeet, motionPositions, scaleRig, sourceFootContacts,
  type CanonicalRig, type ImportedClip, type MappingOverride, type Motion, type SourceFootContacts, type Units,
} from '../../src/index.js';
import type { CharacterFiles, CharacterFigure } from './character.js';
import type { Method } from './method-switch.js';
import type { Backend } from './protocol.js';
import { NEUTRAL_PROPORTIONS, isNeutral, type Proportions } from './target-panel.js';
import type { PosedClip } from './viewer.js';

/** The source file as read; `units`: chosen by the user, undefined = detected. */
export interface SourceState { imported: ImportedClip; text: string; override: MappingOverride; units?: Units; posed: PosedClip }

export type TargetBase =
  | { kind: 'preset'; name: string; rig: CanonicalRig }
  | { kind: 'file'; key: string; fileName: string; text: string; override: MappingOverride; units?: Units; imported: ImportedClip }
  | { kind: 'character'; key: string; fileName: string; files: CharacterFiles; override: MappingOverride; rig: CanonicalRig; figure: CharacterFigure };
export type FileTarget = Extract<TargetBase, { kind: 'file' | 'character' }>;
export type CharacterTarget = Extract<TargetBase, { kind: 'character' }>;

/** A motion with its world positions, as the viewer draws it. */
export interface Shown { motion: Motion; posed: PosedClip }
/** A retarget's output; `cleaned` is its clean-feet version, made the first time "Clean feet" shows it. */
export interface Result extends Shown { backend?: Backend; ms?: number; cleaned?: Shown }

export interface ViewChoice { method: Method; showBoth: boolean; cleanFeet: boolean }
export type ModelState = 'loading' | 'ready' | 'failed';

/** What the page shows and exports now (see {@link PageState.current}). */
export interface Current {
  method: Method;
  otherMethod: Method;
  /** The shown method's result for this source and target; null while it is being made. */
  result: Result | null;
  /** What is drawn, followed in the top view and exported: `result`, or its clean-feet version. */
  shown: Shown | null;
  /** The other method's output drawn as a ghost: with "Show both" and both results only (cleaned alike). */
  ghost: Shown | null;
  /** The network's result for this source and target (the status line's time), whichever method is shown. */
  tdcn: Result | null;
  /** Whether `shown` and `ghost` are the clean-feet versions. */
  feetCleaned: boolean;
  /** Set when the clean-up failed this time: "Clean feet" is now off and the plain results are shown. */
  cleanError?: unknown;
}

/** A motion with its world positions `[F, J, 3]` (cm). */
export function posed(motion: Motion): Shown {
  return { motion, posed: { skeleton: motion.skeleton, positions: motionPositions(motion), frameCount: motion.frameCount } };
}

export class PageState {
  source: SourceState | null = null;
  target: TargetBase | null = null;
  /** Every BVH or character target loaded so far, by key (the file name); the target select lists them. */
  readonly targetFiles = new Map<string, FileTarget>();
  proportions: Proportions = { ...NEUTRAL_PROPORTIONS };
  /** The target's rig the current results are on (the target with the proportions applied). */
  targetRig: CanonicalRig | null = null;
  model: ModelState = 'loading';
  /** The last action failed (the banner says why) until the next one begins. */
  failed = false;

  private copyResult: Result | null = null;
  private tdcnResult: Result | null = null;
  /** Bumped whenever the source or the target changes; results of older generations are dropped. */
  private generation = 0;
  private tdcnGeneration = -1;
  /** The source's foot contacts, positions and floor, computed once per source clip (cleanFeet's input). */
  private readonly contacts = new WeakMap<Motion, SourceFootContacts>();

  constructor(public view: ViewChoice) {}

  /** A new source clip: the results of the previous one are dropped. */
  setSource(imported: ImportedClip, text: string, override: MappingOverride, units?: Units): SourceState {
    this.source = { imported, text, override, units, posed: posed(imported.clip).posed };
    this.generation++;
    this.tdcnResult = null;
    this.copyResult = null;
    return this.source;
  }

  /** A BVH or character target just loaded: the target now, and listed by its key from then on. */
  setFileTarget(t: FileTarget): void {
    this.targetFiles.set(t.key, t);
    this.target = t;
  }

  /** The rig to retarget onto: the target's, scaled by the proportions (never a character's: its mesh is bound to its bones). */
  private rigOfTarget(target: TargetBase): CanonicalRig {
    const base = target.kind === 'file' ? target.imported.rig : target.rig;
    if (isNeutral(this.proportions) || target.kind === 'character') return base;
    return scaleRig(base, this.proportions, `${base.name} (scaled)`);
  }

  /** A retarget of the source onto the target as they are now: a new generation (returned) on the target's rig. */
  startRetarget(): number {
    if (!this.target) throw new Error('no target');
    const gen = ++this.generation;
    this.targetRig = this.rigOfTarget(this.target);
    return gen;
  }

  /** The copy's result for the current generation (made at once, with the generation). */
  setCopy(motion: Motion): void {
    this.copyResult = posed(motion);
  }

  /** The network's answer for generation `gen`; false (and dropped) when a newer source or target came since. */
  setTdcn(gen: number, r: { motion: Motion; backend: Backend; ms: number }): boolean {
    if (!this.isCurrent(gen)) return false;
    this.tdcnResult = { ...posed(r.motion), backend: r.backend, ms: r.ms };
    this.tdcnGeneration = gen;
    return true;
  }

  /** Whether `gen` is still the current source and target (a running inference for an older one is moot). */
  isCurrent(gen: number): boolean {
    return gen === this.generation;
  }

  /** Another model: its result is to be made again. */
  dropTdcn(): void {
    this.tdcnResult = null;
  }

  /** `loading`, `ready` (the source retargeted by the method on screen) or `error` (document.body.dataset.state). */
  pageState(): 'loading' | 'ready' | 'error' {
    return this.failed ? 'error' : this.source && this.result() ? 'ready' : 'loading';
  }

  /** The shown method's result, as made (no clean-up): what {@link current} starts from. */
  result(): Result | null {
    return this.resultOf(this.view.method);
  }

  private resultOf(method: Method): Result | null {
    if (method === 'copy') return this.copyResult;
    return this.tdcnGeneration === this.generation ? this.tdcnResult : null;
  }

  /** The clean-feet version of a result, made once; throws what cleanFeet throws. */
  private cleaned(r: Result, clip: Motion): Shown {
    if (!r.cleaned) {
      let c = this.contacts.get(clip);
      if (!c) { c = sourceFootContacts(clip); this.contacts.set(clip, c); }
      r.cleaned = posed(cleanFeet(r.motion, c));
    }
    return r.cleaned;
  }

  /**
   * What the page shows and exports now: the shown method's result and the other's as a ghost, both cleaned
   * while "Clean feet" is on. A clean-up that fails turns "Clean feet" off (`cleanError` says why) and the
   * plain results are shown.
   */
  current(): Current {
    const { method, showBoth } = this.view;
    const otherMethod: Method = method === 'tdcn' ? 'copy' : 'tdcn';
    const result = this.result(), other = this.resultOf(otherMethod);
    const withGhost = showBoth && result && other ? other : null;
    const base = { method, otherMethod, result, tdcn: this.resultOf('tdcn') };
    const plain: Current = { ...base, shown: result, ghost: withGhost, feetCleaned: false };
    if (!this.view.cleanFeet || !this.source) return plain;
    const clip = this.source.imported.clip;
    try {
      return {
        ...base, shown: result && this.cleaned(result, clip), ghost: withGhost && this.cleaned(withGhost, clip), feetCleaned: true,
      };
    } catch (e) {
      this.view.cleanFeet = false;
      return { ...plain, cleanError: e };
    }
  }
}
