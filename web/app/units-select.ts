/**
 * The units of a BVH file, shown where the user decides: a selector with the units in use and a note saying
 * whether they were detected from the rig's size (which assumes a human-sized figure) or chosen. Changing it
 * reports the new units; the page re-reads the file with them and redoes the retarget.
 */
import type { Units, UnitsChoice } from '../../src/index.js';

const LABEL: Record<Units, string> = { cm: 'cm', m: 'm', mm: 'mm', inch: 'inch', cmu: 'CMU (1/0.45 inch)' };

/** A units selector (`<select>`) with its note, for the source or a file target. */
export class UnitsSelect {
  constructor(
    private readonly el: { wrap: HTMLElement; select: HTMLSelectElement; note: HTMLElement },
    onChange: (units: Units) => void,
  ) {
    for (const u of Object.keys(LABEL) as Units[]) {
      const o = document.createElement('option');
      o.value = u;
      o.textContent = LABEL[u];
      el.select.append(o);
    }
    el.select.addEventListener('change', () => onChange(el.select.value as Units));
  }

  /** Show the units a file was read in and how they were chosen. */
  show(choice: UnitsChoice, heightCm: number): void {
    this.el.wrap.hidden = false;
    this.el.select.value = choice.units;
    this.el.wrap.dataset.detected = String(choice.detected);
    this.el.note.textContent = `${choice.detected ? 'detected from the rig\'s size' : 'chosen'} · height ${Math.round(heightCm)} cm`;
    this.el.note.title = choice.detected
      ? `${choice.reason}. Detection assumes a human-sized figure: change it for a child, a toy or a giant.`
      : 'Chosen here; the detected units are used again when the file is loaded anew.';
  }

  /** No file (a preset target): nothing to choose. */
  hide(): void {
    this.el.wrap.hidden = true;
  }
}
