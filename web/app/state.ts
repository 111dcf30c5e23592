/**
 * The page's state, in one place: the motion source (the library's format-neutral `MotionSource`, read by
 * `importMotion` from a BVH, FBX, glTF/GLB or VRMA file, with the file's bytes to read it again), the target (a
 * preset, a BVH file or a character, and the files dropped so far), the proportion factors, the view choices
 * (method, show both, clean feet), the model's state, the error flag and the results of the current source and
 * target. Every result is what the library's `retargetMotion` returned for one method (its raw motion, and the
 * cleaned one when it ran with the clean-up). `current()` is the one derivation of what the page shows and
 * exports: the result of the method on screen, its ghost, both cleaned while "Clean feet" is on, and the copy
 * that stands in while the network's result is being made (drawn, never exported). main.ts
 * changes the state on user actions and draws from `current()`.
 *
 * ```ts
 * const state = new PageState({ method: 'tdcn', showBoth: false, cleanFeet: false });
 * state.setSource(await importMotion(bytes, { fileName }), { fileName, bytes, resources: {} }, {});
 * const gen = state.startRetarget();              // the target's rig for this generation
 * state.setResult(gen, await retargetMotion(state.source!.source, state.targetRig!, { method: 'copy' }));
 * const { result, shown, ghost } = state.current();
 * ```
 */
import {
  motionPositions, scaleRig,
  type CanonicalRig, type ImportedClip, type MappingOverride, type Method, type Motion, type MotionSource,
  type RetargetMotionResult, type SourceFootContacts, type Units,
} from '../../src/index.js';
import type { CharacterFiles, CharacterFigure } from './character.js';
import type { Backend } from './protocol.js';
import { NEUTRAL_PROPORTIONS, isNeutral, type Proportions } from './target-panel.js';
import type { PosedClip } from './viewer.js';

/** The bytes of the source file (and of a .gltf's buffers and images, by name), to read it again. */
export interface SourceFile { fileName: string; bytes: Uint8Array; resources: Record<string, Uint8Array> }

/**
 * The source as read: the library's `MotionSource`, the file, the manual mapping, and `units` chosen by the
 * user (undefined: detected for BVH, as the file declares for FBX and glTF). The clip read is `source.clipIndex`.
 */
export interface SourceState { source: MotionSource; file: SourceFile; override: MappingOverride; units?: Units; posed: PosedClip }

export type TargetBase =
  | { kind: 'preset'; name: string; rig: CanonicalRig }
  | { kind: 'file'; key: string; fileName: string; text: string; override: MappingOverride; units?: Units; imported: ImportedClip }
  | { kind: 'character'; key: string; fileName: string; files: CharacterFiles; override: MappingOverride; rig: CanonicalRig; figure: CharacterFigure };
export type FileTarget = Extract<TargetBase, { kind: 'file' | 'character' }>;
export type CharacterTarget = Extract<TargetBase, { kind: 'character' }>;

/** A motion with its world positions, as the viewer draws it. */
export interface Shown { motion: Motion; posed: PosedClip }
/**
 * One method's `retargetMotion` output for the current source and target: the raw motion (drawn as `Shown`),
 * and `cleaned`, its clean-feet version, once a run with the clean-up made it.
 */
export interface Result extends Shown { method: Method; backend?: Backend; ms?: number; cleaned?: Shown }

export interface ViewChoice { method: Method; showBoth: boolean; cleanFeet: boolean }
export type ModelState = 'loading' | 'ready' | 'failed';

/** What the page shows and exports now (see {@link PageState.current}). */
export interface Current {
  method: Method;
  otherMethod: Method;
  /** The shown method's result for this source and target; null while it is being made. */
  result: Result | null;
  /**
   * What is drawn, followed in the top view and exported: `result`, or its clean-feet version while "Clean
   * feet" is on (null while that is being made).
   */
  shown: Shown | null;
  /** The other method's output drawn as a ghost: with "Show both" and both results only (cleaned alike). */
  ghost: Shown | null;
  /** The network's result for this source and target (the status line's time), whichever method is shown. */
  tdcn: Result | null;
  /** Whether `shown` and `ghost` are the clean-feet versions. */
  feetCleaned: boolean;
  /**
   * The copy (cleaned alike) that may stand in while the network's result is being made: set only when the
   * method on screen is the network, its result is not there yet and the model has not failed.
   */
  preview: Shown | null;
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

  /** Each method's result, with the generation it was made for. */
  private readonly results = new Map<Method, { gen: number; result: Result }>();
  /** Bumped whenever the source or the target changes; results of older generations are dropped. */
  private generation = 0;
  /** The source clip's foot contacts, from the first run with the clean-up (given to the next runs). */
  private readonly contacts = new WeakMap<Motion, SourceFootContacts>();

  constructor(public view: ViewChoice) {}

  /** A new source: the results of the previous one are dropped. */
  setSource(source: MotionSource, file: SourceFile, override: MappingOverride, units?: Units): SourceState {
    this.source = { source, file, override, units, posed: posed(source.clip).posed };
    this.generation++;
    this.results.clear();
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

  /**
   * What `retargetMotion` made for generation `gen` (either method, with or without the clean-up); false (and
   * dropped) when a newer source or target came since. A run with the clean-up keeps its source contacts.
   */
  setResult(gen: number, r: RetargetMotionResult): boolean {
    if (!this.isCurrent(gen)) return false;
    const result: Result = {
      ...posed(r.raw), method: r.method, backend: r.backend, ms: r.ms, cleaned: r.contacts ? posed(r.motion) : undefined,
    };
    if (r.contacts && this.source) this.contacts.set(this.source.source.clip, r.contacts);
    this.results.set(r.method, { gen, result });
    return true;
  }

  /** The source clip's foot contacts when a run with the clean-up computed them (for `retargetMotion`'s `contacts`). */
  contactsOf(clip: Motion): SourceFootContacts | undefined {
    return this.contacts.get(clip);
  }

  /** Whether `gen` is still the current source and target (a running inference for an older one is moot). */
  isCurrent(gen: number): boolean {
    return gen === this.generation;
  }

  /** The current generation (for a run that adds the clean-up to this source and target's results). */
  get currentGeneration(): number {
    return this.generation;
  }

  /** Another model: its result is to be made again. */
  dropTdcn(): void {
    this.results.delete('tdcn');
  }

  /** The methods whose result for this source and target has no clean-feet version yet (to run with the clean-up). */
  uncleaned(): Method[] {
    return [...this.results.entries()].filter(([, v]) => v.gen === this.generation && !v.result.cleaned).map(([m]) => m);
  }

  /** `loading`, `ready` (the source retargeted by the method on screen, as shown) or `error` (document.body.dataset.state). */
  pageState(): 'loading' | 'ready' | 'error' {
    return this.failed ? 'error' : this.source && this.current().shown ? 'ready' : 'loading';
  }

  /** The shown method's result, as made (no clean-up): what {@link current} starts from. */
  result(): Result | null {
    return this.resultOf(this.view.method);
  }

  private resultOf(method: Method): Result | null {
    const r = this.results.get(method);
    return r && r.gen === this.generation ? r.result : null;
  }

  /**
   * What the page shows and exports now: the shown method's result and the other's as a ghost, both their
   * clean-feet versions while "Clean feet" is on (none until a run with the clean-up made them).
   */
  current(): Current {
    const { method, showBoth, cleanFeet } = this.view;
    const otherMethod: Method = method === 'tdcn' ? 'copy' : 'tdcn';
    const result = this.result(), other = this.resultOf(otherMethod);
    const look = (r: Result | null): Shown | null => (r && cleanFeet ? r.cleaned ?? null : r);
    const shown = look(result);
    const ghost = showBoth && shown ? look(other) : null;
    const preview = method === 'tdcn' && !result && this.model !== 'failed' ? look(other) : null;
    return { method, otherMethod, result, shown, ghost, tdcn: this.resultOf('tdcn'), feetCleaned: cleanFeet && !!shown, preview };
  }
}
