/**
 * The units of a motion file, shown where the user decides: a selector with the units in use and a note saying
 * whether they were detected from the rig's size (BVH; which assumes a human-sized figure), declared by the
 * file (FBX, glTF, VRMA) or chosen. Changing it reports the new units; the page re-reads the file with them
 * and redoes the retarget.
 */
import type { Units, UnitsChoice } from '../../src/index.js';

const LABEL: Record<Units, string> = { cm: 'cm', m: 'm', mm: 'mm', inch: 'inch', cmu: 'CMU (1/0.45 inch)' };

/**
 * A units selector (`<select>`) with its note, for the source or a file target, built in `wrap` (the row that is
 * hidden while there is no file): `<label for=ID>Units</label> <select id=ID> <span id=ID-note>`.
 */
export class UnitsSelect {
  private readonly select = document.createElement('select');
  private readonly note = document.createElement('span');

  constructor(private readonly wrap: HTMLElement, id: string, ariaLabel: string, onChange: (units: Units) => void) {
    const label = document.createElement('label');
    label.htmlFor = id;
    label.textContent = 'Units';
    this.select.id = id;
    this.select.setAttribute('aria-label', ariaLabel);
    this.note.id = `${id}-note`;
    this.note.className = 'muted';
    wrap.replaceChildren(label, ' ', this.select, ' ', this.note);
    for (const u of Object.keys(LABEL) as Units[]) {
      const o = document.createElement('option');
      o.value = u;
      o.textContent = LABEL[u];
      this.select.append(o);
    }
    this.select.addEventListener('change', () => onChange(this.select.value as Units));
  }

  /**
   * Show the units a file was read in and how they were chosen.
   * @param declaredBy the format whose file declared these units (FBX, glTF), when the user did not choose them
   */
  show(choice: UnitsChoice, heightCm: number, declaredBy?: string): void {
    this.wrap.hidden = false;
    this.select.value = choice.units;
    const how = choice.detected ? 'detected' : declaredBy ? 'declared' : 'chosen';
    this.wrap.dataset.detected = String(choice.detected);
    this.wrap.dataset.units = how;
    const said = { detected: 'detected from the rig\'s size', declared: `declared by the ${declaredBy} file`, chosen: 'chosen' }[how];
    this.note.textContent = `${said} · height ${Math.round(heightCm)} cm`;
    this.note.title = {
      detected: `${choice.reason}. Detection assumes a human-sized figure: change it for a child, a toy or a giant.`,
      declared: `${choice.reason}. Change it if the file is wrong about its own units.`,
      chosen: 'Chosen here; the file\'s own (detected or declared) units are used again when the file is loaded anew.',
    }[how];
  }

  /** No file (a preset target): nothing to choose. */
  hide(): void {
    this.wrap.hidden = true;
  }
}
