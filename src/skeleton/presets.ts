/**
 * Named target skeletons: the real rigs of the training data and proportion variants built from the CMU rig
 * (whose data is free for any use).
 */
import type { CanonicalRig } from '../types.js';
import { PRESET_SOURCES } from './preset-rigs.js';
import { scaleRig, type Proportions } from './proportions.js';
import { parseBvh } from '../bvh/index.js';
import { rigFromBvh } from '../io.js';

/** A named target skeleton shipped with the library (`presetRig(name)` builds its rig). */
export interface TargetPreset {
  name: string;
  description: string;
  /** The preset's base rig and its proportion changes (none for the real rigs). */
  base: string;
  proportions?: Proportions;
}

/** The named target skeletons: the real rigs as captured and proportion variants of them. */
export const TARGET_PRESETS: readonly TargetPreset[] = [
  { name: 'cmu', base: 'cmu', description: 'CMU mocap subject 01 (31 joints, CMU units), as captured' },
  { name: 'lafan1', base: 'lafan1', description: 'LAFAN1 actor (22 joints, cm), as captured' },
  { name: 'rigify', base: 'rigify', description: 'FreeMoCap subject on a Blender Rigify rig (19 joints, metres), as captured' },
  { name: 'child', base: 'cmu', description: 'CMU rig at 60% height with relatively shorter legs and a longer torso', proportions: { height: 0.6, leg: 0.9, torso: 1.08 } },
  { name: 'tall', base: 'cmu', description: 'CMU rig at 120% height', proportions: { height: 1.2 } },
  { name: 'long-legs', base: 'cmu', description: 'CMU rig with legs 35% longer', proportions: { leg: 1.35 } },
  { name: 'short-legs', base: 'cmu', description: 'CMU rig with legs 30% shorter', proportions: { leg: 0.7 } },
  { name: 'big-torso', base: 'cmu', description: 'CMU rig with a 40% longer torso and 10% longer arms', proportions: { torso: 1.4, arm: 1.1 } },
];

const cache = new Map<string, CanonicalRig>();

/** The canonical rig of a preset (with its BVH template for writing). Throws for an unknown name. */
export function presetRig(name: string): CanonicalRig {
  const hit = cache.get(name);
  if (hit) return hit;
  const preset = TARGET_PRESETS.find((p) => p.name === name);
  if (!preset) throw new Error(`unknown target preset '${name}' (known: ${TARGET_PRESETS.map((p) => p.name).join(', ')})`);
  const src = PRESET_SOURCES.find((s) => s.name === preset.base)!;
  const baseRig = rigFromBvh(parseBvh(src.bvh, { fileName: `preset:${src.name}` }), { fileName: `preset:${src.name}` });
  const rig = preset.proportions ? scaleRig(baseRig, preset.proportions, `preset:${name}`) : baseRig;
  rig.name = `preset:${name}`;
  cache.set(name, rig);
  return rig;
}
