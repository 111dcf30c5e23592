/**
 * The page's state (web/app/state.ts) without a browser: results belong to one generation of source and target,
 * and `current()` alone says what is shown, ghosted and exported, cleaned or not.
 */
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import {
  cleanFeet, copyRetarget, importBvh, motionPositions, presetRig, resampleMotion, sourceFootContacts, type Motion,
} from '../src/index.js';
import { PageState } from '../web/app/state.js';

const SAMPLE = readFileSync(join(import.meta.dirname, '..', 'public', 'samples', 'cmu_01_01_jumps.bvh'), 'utf8');
const imported = importBvh(SAMPLE, { fileName: 'jumps.bvh' });

/** A state with the sample as the source and `preset` as the target, retargeted by copy (generation returned). */
function loaded(preset = 'child'): { state: PageState; gen: number; copy: Motion } {
  const state = new PageState({ method: 'tdcn', showBoth: false, cleanFeet: false });
  state.setSource(imported, SAMPLE, {});
  state.target = { kind: 'preset', name: preset, rig: presetRig(preset) };
  const gen = state.startRetarget();
  const copy = copyRetarget(imported.clip, state.targetRig!.skeleton);
  state.setCopy(copy);
  return { state, gen, copy };
}

describe('PageState', () => {
  it('shows the method\'s result of the current generation only, and the other as a ghost with "show both"', () => {
    const { state, gen, copy } = loaded();
    expect(state.current().result).toBeNull(); // the network has not answered
    expect(state.pageState()).toBe('loading');
    state.view.method = 'copy';
    expect(state.current().result?.motion).toBe(copy);
    expect(state.pageState()).toBe('ready');
    const tdcn = copyRetarget(imported.clip, presetRig('tall').skeleton);
    expect(state.setTdcn(gen, { motion: tdcn, backend: 'wasm', ms: 12 })).toBe(true);
    let c = state.current();
    expect(c.ghost).toBeNull();
    expect(c.tdcn?.motion).toBe(tdcn);
    state.view.showBoth = true;
    c = state.current();
    expect(c.ghost).toBe(c.tdcn);
    expect(Array.from(c.ghost!.posed.positions)).toEqual(Array.from(motionPositions(tdcn)));
    state.view.method = 'tdcn';
    c = state.current();
    expect([c.result?.backend, c.result?.ms]).toEqual(['wasm', 12]);
    expect(c.shown).toBe(c.result);
    expect(c.ghost?.motion).toBe(copy);
    // a new target: the network's answer for the older one is dropped, a late one refused
    const next = state.startRetarget();
    expect(state.current().result).toBeNull();
    expect(state.setTdcn(gen, { motion: tdcn, backend: 'wasm', ms: 1 })).toBe(false);
    expect(state.setTdcn(next, { motion: tdcn, backend: 'webgpu', ms: 2 })).toBe(true);
    expect(state.current().result?.backend).toBe('webgpu');
    // a new source drops both results
    state.setSource(imported, SAMPLE, {});
    expect([state.result(), state.current().ghost, state.current().tdcn]).toEqual([null, null, null]);
    state.failed = true;
    expect(state.pageState()).toBe('error');
  });

  it('"Clean feet" shows, ghosts and exports the library\'s cleanFeet of each result, made once', () => {
    const { state, copy } = loaded();
    state.view = { method: 'copy', showBoth: false, cleanFeet: true };
    const c = state.current();
    expect(c.feetCleaned).toBe(true);
    const expected = motionPositions(cleanFeet(copy, sourceFootContacts(imported.clip)));
    expect(Array.from(c.shown!.posed.positions)).toEqual(Array.from(expected));
    expect(c.shown).not.toBe(c.result);
    expect(state.current().shown).toBe(c.shown);
  });

  it('a clean-up that fails turns "Clean feet" off and shows the plain results', () => {
    const { state, gen } = loaded();
    const short = resampleMotion(copyRetarget(imported.clip, state.targetRig!.skeleton), imported.clip.fps, 10);
    state.setTdcn(gen, { motion: short, backend: 'wasm', ms: 1 }); // 10 frames: not the source's contacts
    state.view = { method: 'tdcn', showBoth: true, cleanFeet: true };
    const c = state.current();
    expect(String(c.cleanError)).toMatch(/frames/);
    expect(state.view.cleanFeet).toBe(false);
    expect([c.feetCleaned, c.shown === c.result, c.ghost?.motion === state.current().ghost?.motion]).toEqual([false, true, true]);
    expect('cleanError' in state.current()).toBe(false);
  });

  it('retargets onto the target scaled by the proportions, the preset itself when they are neutral', () => {
    const { state } = loaded('tall');
    expect(state.targetRig).toBe((state.target as { rig: unknown }).rig);
    state.proportions = { height: 1, leg: 1.2, arm: 1, torso: 1 };
    state.startRetarget();
    expect(state.targetRig!.name).toMatch(/\(scaled\)$/);
  });
});
