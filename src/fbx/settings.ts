/**
 * GlobalSettings -> the reader's choices: units (UnitScaleFactor: cm per file unit), frame rate (TimeMode,
 * CustomFrameRate) and the axis correction FBXLoader applies (it turns a Z-up file to Y-up, nothing else).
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
 * The correction FBXLoader puts above the file's global frame (-90 degrees about X for UpAxis 2), and a
 * warning for axis systems it leaves as they are (up axis X, or a negative up sign).
 */
export function fbxUpCorrection(settings: Map<string, FbxSetting>): { matrix: Matrix4; warning?: string } {
  const up = num(settings.get('UpAxis')) ?? 1, sign = num(settings.get('UpAxisSign')) ?? 1;
  const matrix = new Matrix4();
  if (up === 2) matrix.makeRotationX(-Math.PI / 2);
  const warning = up === 0 || sign < 0
    ? `the file's up axis is ${sign < 0 ? '-' : '+'}${'XYZ'[up] ?? up}; it was read as if Y were up (not converted)`
    : undefined;
  return { matrix, warning };
}
