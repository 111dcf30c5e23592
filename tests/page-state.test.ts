/**
 * The page's state (web/app/state.ts) without a browser: the source is the library's format-neutral
 * MotionSource, results are what `retargetMotion` returned for one generation of source and target, and
 * `current()` alone says what is shown, ghosted and exported, cleaned or not.
 */
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import {
  cleanFeet, copyRetarget, importMotion, motionPositions, presetRig, retargetMotion, sourceFootContacts,
  type NetworkRetargeter,
} from '../src/index.js';
import { PageState } from '../web/app/state.js';

const SAMPLE = new Uint8Array(readFileSync(join(import.meta.dirname, '..', 'public', 'samples', 'cmu_01_01_jumps.bvh')));
const FILE = { fileName: 'jumps.bvh', bytes: SAMPLE, resources: {} };
const source = await importMotion(SAMPLE, { fileName: 'jumps.bvh' });

/** A stand-in network: the copy onto `tall` (whatever the target), as the worker client answers. */
const tallNetwork: NetworkRetargeter = {
  retarget: async (clip) => ({ motion: copyRetarget(clip, presetRig('tall').skeleton), backend: 'wasm', ms: 12 }),
};

/** A state with the sample as the source and `preset` as the target, retargeted by copy (generation returned). */
async function loaded(preset = 'child') {
  const state = new PageState({ method: 'tdcn', showBoth: false, cleanFeet: false });
  state.setSource(source, FILE, {});
  state.target = { kind: 'preset', name: preset, rig: presetRig(preset) };
  const gen = state.startRetarget();
  const copy = await retargetMotion(source, state.targetRig!, { method: 'copy' });
  state.setResult(gen, copy);
  return { state, gen, copy: copy.motion };
}

describe('PageState', () => {
  it('holds the neutral source and the file it came from', async () => {
    const { state } = await loaded();
    expect(state.source!.source.format).toBe('bvh');
    expect(state.source!.source.clip.frameCount).toBe(600);
    expect(state.source!.file.fileName).toBe('jumps.bvh');
    expect(state.source!.posed.positions.length).toBe(600 * source.clip.skeleton.names.length * 3);
  });

  it('offers the copy as a stand-in while the network\'s result is being made, never in place of a chosen result', async () => {
    const { state, gen, copy } = await loaded();
    let c = state.current();
    expect(c.shown).toBeNull();
    expect(c.preview?.motion).toBe(copy); // the network is on screen, its result not there yet
    expect(state.pageState()).toBe('loading'); // ready means the chosen method's result
    state.view.method = 'copy';
    expect(state.current().preview).toBeNull();
    state.view.method = 'tdcn';
    state.model = 'failed';
    expect(state.current().preview).toBeNull();
    state.model = 'ready';
    expect(state.setResult(gen, await retargetMotion(source, state.targetRig!, { method: 'tdcn', retargeter: tallNetwork }))).toBe(true);
    c = state.current();
    expect(c.preview).toBeNull();
    expect(c.shown?.motion).toBe(c.tdcn!.motion);
  });

  it('shows the method\'s result of the current generation only, and the other as a ghost with "show both"', async () => {
    const { state, gen, copy } = await loaded();
    expect(state.current().result).toBeNull(); // the network has not answered
    expect(state.pageState()).toBe('loading');
    state.view.method = 'copy';
    expect(state.current().result?.motion).toBe(copy);
    expect(state.pageState()).toBe('ready');
    const tdcn = await retargetMotion(source, state.targetRig!, { method: 'tdcn', retargeter: tallNetwork });
    expect(state.setResult(gen, tdcn)).toBe(true);
    let c = state.current();
    expect(c.ghost).toBeNull();
    expect(c.tdcn?.motion).toBe(tdcn.motion);
    state.view.showBoth = true;
    c = state.current();
    expect(c.ghost).toBe(c.tdcn);
    expect(Array.from(c.ghost!.posed.positions)).toEqual(Array.from(motionPositions(tdcn.motion)));
    state.view.method = 'tdcn';
    c = state.current();
    expect([c.result?.backend, c.result?.ms]).toEqual(['wasm', 12]);
    expect(c.shown).toBe(c.result);
    expect(c.ghost?.motion).toBe(copy);
    // a new target: the network's answer for the older one is dropped, a late one refused
    const next = state.startRetarget();
    expect(state.current().result).toBeNull();
    expect(state.setResult(gen, tdcn)).toBe(false);
    expect(state.setResult(next, { ...tdcn, backend: 'webgpu' })).toBe(true);
    expect(state.current().result?.backend).toBe('webgpu');
    // a new source drops both results
    state.setSource(source, FILE, {});
    expect([state.result(), state.current().ghost, state.current().tdcn]).toEqual([null, null, null]);
    state.failed = true;
    expect(state.pageState()).toBe('error');
  });

  it('"Clean feet" shows, ghosts and exports the pipeline\'s cleaned motion; none until a run with the clean-up made it', async () => {
    const { state, gen, copy } = await loaded();
    state.view = { method: 'copy', showBoth: false, cleanFeet: true };
    expect(state.current().shown).toBeNull();
    expect(state.pageState()).toBe('loading');
    expect(state.uncleaned()).toEqual(['copy']);
    const cleaned = await retargetMotion(source, state.targetRig!, { method: 'copy', cleanFeet: true });
    expect(state.setResult(gen, cleaned)).toBe(true);
    expect(state.uncleaned()).toEqual([]);
    expect(state.contactsOf(source.clip)).toBe(cleaned.contacts);
    const c = state.current();
    expect(c.feetCleaned).toBe(true);
    const expected = motionPositions(cleanFeet(copy, sourceFootContacts(source.clip)));
    expect(Array.from(c.shown!.posed.positions)).toEqual(Array.from(expected));
    expect(c.shown).not.toBe(c.result);
    expect(state.current().shown).toBe(c.shown);
    // Turned off: the plain result, the same numbers as before.
    state.view.cleanFeet = false;
    expect(Array.from(state.current().shown!.posed.positions)).toEqual(Array.from(motionPositions(copy)));
    expect(state.current().feetCleaned).toBe(false);
  });

  it('retargets onto the target scaled by the proportions, the preset itself when they are neutral', async () => {
    const { state } = await loaded('tall');
    expect(state.targetRig).toBe((state.target as { rig: unknown }).rig);
    state.proportions = { height: 1, leg: 1.2, arm: 1, torso: 1 };
    state.startRetarget();
    expect(state.targetRig!.name).toMatch(/\(scaled\)$/);
  });
});
