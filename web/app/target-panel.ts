/**
 * The target panel: a preset list (plus any target BVH or character the user dropped or picked), a file
 * input for a target BVH or character (several files for a .gltf with its buffers and textures), and
 * proportion sliders (overall height, leg, arm, torso, as factors of the chosen target), which are disabled
 * with a note for a character target (its mesh is bound to its own bones).
 * It only reports what the user did; the page decides what to load.
 *
 * ```ts
 * const panel = new TargetPanel(elements, {
 *   onPreset: (name) => ..., onFiles: (files) => ..., onProportions: (p) => ...,
 * });
 * panel.setPresets(TARGET_PRESETS);
 * ```
 */
export interface Proportions { height: number; leg: number; arm: number; torso: number }

export const NEUTRAL_PROPORTIONS: Proportions = { height: 1, leg: 1, arm: 1, torso: 1 };

export interface TargetPanelElements {
  preset: HTMLSelectElement;
  input: HTMLInputElement;
  sliders: Record<keyof Proportions, HTMLInputElement>;
  values: Record<keyof Proportions, HTMLOutputElement>;
  reset: HTMLButtonElement;
  info: HTMLElement;
  /** Shown while the sliders are disabled, saying why. */
  sliderNote: HTMLElement;
}

export interface TargetPanelEvents {
  onPreset(name: string): void;
  onFileTarget(key: string): void;
  onFiles(files: File[]): void;
  /** Called on every slider movement (debounce on the receiving side). */
  onProportions(p: Proportions): void;
}

const FILE_PREFIX = 'file:';

export class TargetPanel {
  constructor(private readonly el: TargetPanelElements, events: TargetPanelEvents) {
    el.preset.addEventListener('change', () => {
      const v = el.preset.value;
      if (v.startsWith(FILE_PREFIX)) events.onFileTarget(v.slice(FILE_PREFIX.length));
      else events.onPreset(v);
    });
    el.input.addEventListener('change', () => {
      const files = el.input.files ? Array.from(el.input.files) : [];
      el.input.value = '';
      if (files.length) events.onFiles(files);
    });
    for (const key of Object.keys(el.sliders) as (keyof Proportions)[]) {
      el.sliders[key].addEventListener('input', () => { this.renderValues(); events.onProportions(this.proportions); });
    }
    el.reset.addEventListener('click', () => {
      this.proportions = NEUTRAL_PROPORTIONS;
      events.onProportions(this.proportions);
    });
    this.renderValues();
  }

  setPresets(presets: { name: string; description: string }[], selected?: string): void {
    const group = document.createElement('optgroup');
    group.label = 'Presets';
    for (const p of presets) {
      const o = document.createElement('option');
      o.value = p.name;
      o.textContent = p.name;
      o.title = p.description;
      group.append(o);
    }
    this.el.preset.querySelector('optgroup[data-kind="presets"]')?.remove();
    group.dataset.kind = 'presets';
    this.el.preset.prepend(group);
    if (selected) this.el.preset.value = selected;
  }

  /** Add (or select) a target loaded from a file; `key` identifies it, `label` is shown. */
  addFileTarget(key: string, label: string): void {
    let group = this.el.preset.querySelector<HTMLOptGroupElement>('optgroup[data-kind="files"]');
    if (!group) {
      group = document.createElement('optgroup');
      group.label = 'From files';
      group.dataset.kind = 'files';
      this.el.preset.append(group);
    }
    const value = FILE_PREFIX + key;
    if (!Array.from(group.children).some((o) => (o as HTMLOptionElement).value === value)) {
      const o = document.createElement('option');
      o.value = value;
      o.textContent = label;
      group.append(o);
    }
    this.el.preset.value = value;
  }

  /** Select a preset or file target without firing events. */
  select(kind: 'preset' | 'file', key: string): void {
    this.el.preset.value = kind === 'file' ? FILE_PREFIX + key : key;
  }

  get proportions(): Proportions {
    const s = this.el.sliders;
    return { height: Number(s.height.value), leg: Number(s.leg.value), arm: Number(s.arm.value), torso: Number(s.torso.value) };
  }

  set proportions(p: Proportions) {
    for (const key of Object.keys(this.el.sliders) as (keyof Proportions)[]) this.el.sliders[key].value = String(p[key]);
    this.renderValues();
  }

  setInfo(text: string): void { this.el.info.textContent = text; }

  /** Enable the proportion sliders, or disable them (and the reset) showing `note`. */
  setSlidersEnabled(enabled: boolean, note = ''): void {
    for (const s of Object.values(this.el.sliders)) s.disabled = !enabled;
    this.el.reset.disabled = !enabled;
    this.el.sliderNote.textContent = enabled ? '' : note;
    this.el.sliderNote.hidden = enabled;
  }

  private renderValues(): void {
    const p = this.proportions;
    for (const key of Object.keys(this.el.values) as (keyof Proportions)[]) this.el.values[key].value = `×${p[key].toFixed(2)}`;
  }
}

export function isNeutral(p: Proportions): boolean {
  return p.height === 1 && p.leg === 1 && p.arm === 1 && p.torso === 1;
}
