/**
 * GlobalSettings -> the reader's choices: units (UnitScaleFactor: cm per file unit), frame rate (TimeMode,
 * CustomFrameRate) and the conversion of the file's axes (UpAxis, FrontAxis, CoordAxis and signs) to Y up.
 */
import { Matrix4 } from 'three';
import { UNIT_SCALE } from '../bvh/units.js';
import type { Units, UnitsChoice } from '../types.js';
import type { FbxSetting } from './header.js';

/** FBX SDK FbxTime::EMode -> frames per second (14 = custom: CustomFrameRate). */
const TIME_MODE_FPS: Record<number, number> = {
  1: 120, 2: 100, 3: 60, 4: 50, 5: 48, 6: 30, 7: 30, 8: 30000 / 1001, 9: 30000 / 1001, 10: 25, 11: 24, 12: 1000,
  13: 24000 / 1001, 15: 96, 16: 72, 17: 60000 / 1001, 18: 120000 / 1001,
};

const num = (v: FbxSetting | undefined) => (typeof v === 'number' && Number.isFinite(v) ? v : undefined);

/**
 * The units: given by the user, else as the file declares (UnitScaleFactor, cm per unit; 1 when absent).
 * `units` is the named unit with that scale, else 'cm' (and `scale` the factor, the reason saying so).
 */
export function fbxUnits(settings: Map<string, FbxSetting>, given?: Units): UnitsChoice {
  if (given) {
    const scale = UNIT_SCALE[given];
    return { units: given, scale, detected: false, reason: `given (${given}, ${scale} cm per file unit)` };
  }
  const factor = num(settings.get('UnitScaleFactor'));
  if (factor === undefined || !(factor > 0)) {
    return { units: 'cm', scale: 1, detected: false, reason: `the file declares no UnitScaleFactor${factor !== undefined ? ` it can use (${factor})` : ''}; FBX's default, cm` };
  }
  const named = (Object.keys(UNIT_SCALE) as Units[]).find((u) => Math.abs(UNIT_SCALE[u] - factor) <= 1e-6 * factor);
  return {
    units: named ?? 'cm', scale: factor, detected: false,
    reason: `the file declares UnitScaleFactor ${factor} (cm per file unit${named ? `: ${named}` : ''})`,
  };
}

/**
 * Frames per second from TimeMode (CustomFrameRate for mode 14); null when the file does not say (mode 0 or
 * absent), so the caller falls back to the keys' spacing.
 */
export function fbxFrameRate(settings: Map<string, FbxSetting>): { fps: number; source: string } | null {
  const mode = num(settings.get('TimeMode'));
  if (mode === 14) {
    const custom = num(settings.get('CustomFrameRate'));
    return custom && custom > 0 ? { fps: custom, source: `CustomFrameRate ${custom}` } : null;
  }
  if (mode !== undefined && TIME_MODE_FPS[mode]) return { fps: TIME_MODE_FPS[mode], source: `TimeMode ${mode}` };
  return null;
}

/**
 * The file's axis system -> the library's (X right, Y up, Z front, right-handed): the rows of the rotation
 * are the file's CoordAxis, UpAxis and FrontAxis with their signs (defaults: Y up, Z front, X coord, all +).
 * Y-up files get the identity, Z-up files (UpAxis 2, FrontAxis 1 sign -1) -90 degrees about X.
 * FBXLoader's own correction (a rotation for UpAxis 2 only) is switched off by the caller.
 */
export function fbxAxisConversion(settings: Map<string, FbxSetting>): { matrix: Matrix4; warning?: string } {
  const axis = (name: string, dflt: number) => { const v = num(settings.get(name)); return v === 0 || v === 1 || v === 2 ? v : dflt; };
  const sign = (name: string) => ((num(settings.get(name)) ?? 1) < 0 ? -1 : 1);
  const up = axis('UpAxis', 1), front = axis('FrontAxis', 2), coord = axis('CoordAxis', 0);
  if (new Set([up, front, coord]).size !== 3) {
    return { matrix: new Matrix4(), warning: `the file's axes (UpAxis ${up}, FrontAxis ${front}, CoordAxis ${coord}) are not three distinct axes; read as Y up` };
  }
  const row = (a: number, s: number) => [0, 1, 2].map((k) => (k === a ? s : 0));
  const [x, y, z] = [row(coord, sign('CoordAxisSign')), row(up, sign('UpAxisSign')), row(front, sign('FrontAxisSign'))];
  const matrix = new Matrix4().set(x[0], x[1], x[2], 0, y[0], y[1], y[2], 0, z[0], z[1], z[2], 0, 0, 0, 0, 1);
  const warning = matrix.determinant() < 0
    ? 'the file declares a left-handed axis system; it was mirrored into the library\'s right-handed one (rotations may be unreliable)'
    : undefined;
  return { matrix, warning };
}
