/**
 * The characters on the stage: the source on the left, the retargeted character on the right, and an
 * optional ghost (the other method) on top of the retargeted one. Every clip is shown relative to the
 * source's first-frame root (x, z); the two sides are `spacing` cm apart. With `follow`, the orbit
 * camera and the key light's shadow camera track the characters. With a skinned character set
 * (`setCharacter`), it takes the retargeted mannequin's place and plays the same frames.
 *
 * ```ts
 * const viewer = new Viewer(stage, { source: 0x5b9dff, retargeted: 0xff9248, ghost: 0xc38bff });
 * viewer.setSource({ skeleton, positions, frameCount });
 * viewer.setRetargeted({ skeleton, positions, frameCount });
 * viewer.showFrame(f);
 * ```
 */
import * as THREE from 'three/webgpu';
import { Mannequin, type MannequinSkeleton } from './mannequin.js';
import type { CharacterFigure } from './character.js';
import type { Stage } from './scene.js';

export interface PosedClip {
  skeleton: MannequinSkeleton;
  /** World positions `[F, J, 3]` in cm. */
  positions: Float32Array;
  frameCount: number;
}

export interface ViewerColors { source: number; retargeted: number; ghost: number }

export interface ViewerOptions {
  colors: ViewerColors;
  /** Ghost opacity (default 0.35). */
  ghostOpacity?: number;
}

type Slot = 'source' | 'retargeted' | 'ghost';

export class Viewer {
  /** Keep the characters in view while they move (default true). */
  follow = true;
  private readonly clips: Record<Slot, PosedClip | null> = { source: null, retargeted: null, ghost: null };
  private readonly figures: Record<Slot, Mannequin | null> = { source: null, retargeted: null, ghost: null };
  private readonly skeletons: Record<Slot, MannequinSkeleton | null> = { source: null, retargeted: null, ghost: null };
  private origin: [number, number] = [0, 0];
  private spacing = 120;
  private frame = 0;
  private framed = false;
  private readonly focusPoint = new THREE.Vector3();
  private character: CharacterFigure | null = null;

  constructor(private readonly stage: Stage, private readonly options: ViewerOptions) {}

  setSource(clip: PosedClip): void {
    this.origin = [clip.positions[0], clip.positions[2]];
    this.set('source', clip);
    this.layout();
  }

  setRetargeted(clip: PosedClip | null): void { this.set('retargeted', clip); this.layout(); }
  setGhost(clip: PosedClip | null): void { this.set('ghost', clip); }

  /** Draw this skinned character instead of the retargeted mannequin (null: back to the mannequin). */
  setCharacter(figure: CharacterFigure | null): void {
    if (figure === this.character) return;
    this.character?.object.removeFromParent();
    this.character = figure;
    if (figure) this.stage.world.add(figure.object);
    this.set('retargeted', this.clips.retargeted);
  }

  showFrame(frame: number): void {
    this.frame = frame;
    const off = new THREE.Vector3();
    for (const slot of ['source', 'retargeted', 'ghost'] as Slot[]) {
      const clip = this.clips[slot], fig = this.figures[slot];
      if (!clip) continue;
      const f = Math.min(frame, clip.frameCount - 1);
      const side = slot === 'source' ? -1 : 1;
      off.set(side * this.spacing / 2 - this.origin[0], 0, -this.origin[1]);
      if (slot === 'retargeted' && this.character) this.character.showFrame(f, off);
      else fig?.pose(clip.positions, f, off);
    }
    this.updateFocus(!this.framed);
  }

  /** Centre of the characters in metres at the current frame. */
  center(out = new THREE.Vector3()): THREE.Vector3 {
    const pts: THREE.Vector3[] = [];
    for (const slot of ['source', 'retargeted'] as Slot[]) {
      const clip = this.clips[slot];
      if (!clip) continue;
      const f = Math.min(this.frame, clip.frameCount - 1);
      const J = clip.skeleton.names.length;
      const side = slot === 'source' ? -1 : 1;
      pts.push(new THREE.Vector3(
        clip.positions[f * J * 3] + side * this.spacing / 2 - this.origin[0], 0, clip.positions[f * J * 3 + 2] - this.origin[1]));
    }
    out.set(0, 0, 0);
    for (const p of pts) out.add(p);
    if (pts.length) out.multiplyScalar(1 / pts.length);
    out.multiplyScalar(0.01);
    return out;
  }

  /** Re-frame the camera on the characters. */
  reframe(): void { this.framed = false; this.updateFocus(true); }

  private updateFocus(reframe: boolean): void {
    const c = this.center(this.focusPoint);
    const h = this.maxHeight() * 0.01;
    const radius = Math.max(this.spacing * 0.01 / 2 + h * 0.6, h);
    if (reframe) {
      if (!this.clips.source) return;
      c.y = h * 0.5;
      this.stage.frame(c, radius * 1.1);
      this.framed = true;
    } else {
      c.y = this.stage.controls.target.y;
      this.stage.focus(c, radius * 1.4, this.follow);
    }
  }

  private set(slot: Slot, clip: PosedClip | null): void {
    this.clips[slot] = clip;
    if (!clip || (slot === 'retargeted' && this.character)) {
      this.figures[slot]?.dispose();
      this.figures[slot] = null;
      this.skeletons[slot] = null;
      return;
    }
    if (this.skeletons[slot] !== clip.skeleton || !this.figures[slot] || !sameSkeleton(this.skeletons[slot]!, clip.skeleton)) {
      this.figures[slot]?.dispose();
      const colors = this.options.colors;
      const fig = slot === 'ghost'
        ? new Mannequin(clip.skeleton, { color: colors.ghost, opacity: this.options.ghostOpacity ?? 0.35, thickness: 1.04 })
        : new Mannequin(clip.skeleton, { color: slot === 'source' ? colors.source : colors.retargeted });
      this.stage.world.add(fig.object);
      this.figures[slot] = fig;
      this.skeletons[slot] = clip.skeleton;
    }
  }

  private layout(): void {
    this.spacing = Math.max(80, this.maxHeight() * 0.75);
  }

  /** Largest standing height (frame-0 vertical extent) among the shown characters, cm. */
  private maxHeight(): number {
    let h = 0;
    for (const slot of ['source', 'retargeted'] as Slot[]) {
      const clip = this.clips[slot];
      if (!clip) continue;
      const J = clip.skeleton.names.length;
      let lo = Infinity, hi = -Infinity;
      for (let j = 0; j < J; j++) { const y = clip.positions[j * 3 + 1]; lo = Math.min(lo, y); hi = Math.max(hi, y); }
      h = Math.max(h, (hi - lo) * 1.1);
    }
    return h || 170;
  }
}

function sameSkeleton(a: MannequinSkeleton, b: MannequinSkeleton): boolean {
  if (a.names.length !== b.names.length) return false;
  for (let i = 0; i < a.offsets.length; i++) if (Math.abs(a.offsets[i] - b.offsets[i]) > 1e-4) return false;
  return true;
}
