/** model.json `padLeft`, `padRight`, `causal` and `stream` (issue 18): read, checked, defaults for older bundles. */
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { BundleError, loadBundle, validateMeta } from '../src/model/bundle.js';

const FIXTURE = fileURLToPath(new URL('./fixtures/tiny-model', import.meta.url));
const DEFAULT = fileURLToPath(new URL('../public/models/default', import.meta.url));
const META = JSON.parse(readFileSync(join(FIXTURE, 'model.json'), 'utf8')) as Record<string, unknown>;
const ONNX = new Uint8Array(readFileSync(join(FIXTURE, 'model.onnx')));

function meta(change: (m: any) => void): unknown {
  const m = structuredClone(META);
  change(m);
  return m;
}

function errorOf(json: unknown): BundleError {
  try {
    validateMeta(json);
  } catch (e) {
    expect(e).toBeInstanceOf(BundleError);
    return e as BundleError;
  }
  throw new Error('expected validateMeta to throw');
}

describe('padLeft, padRight, causal', () => {
  it('an older bundle without them is centred: pad each side, not causal', () => {
    expect(META.padLeft).toBeUndefined();
    const m = validateMeta(META);
    expect([m.padLeft, m.padRight, m.causal]).toEqual([40, 40, false]);
  });

  it('the default bundle gives them (40, 40, centred)', async () => {
    const b = await loadBundle(DEFAULT);
    expect([b.meta.pad, b.meta.padLeft, b.meta.padRight, b.meta.causal]).toEqual([40, 40, 40, false]);
    expect(b.streamOnnx).toBeUndefined(); // only read on request
  });

  it('a causal bundle: padLeft 80, padRight 0, pad = padLeft', () => {
    const m = validateMeta(meta((j) => { j.padLeft = 80; j.padRight = 0; j.pad = 80; j.causal = true; }));
    expect([m.pad, m.padLeft, m.padRight, m.causal]).toEqual([80, 80, 0, true]);
  });

  it.each([
    ['padRight', (m: any) => { m.padLeft = 40; }, 'field "padRight" is missing (model.json gives padLeft; give both or neither)'],
    ['padLeft', (m: any) => { m.padRight = 40; }, 'field "padLeft" is missing'],
    ['padLeft', (m: any) => { m.padLeft = -1; m.padRight = 40; }, 'field "padLeft" must be a non-negative integer'],
    ['causal', (m: any) => { m.causal = 'yes'; }, 'field "causal" must be true or false'],
    ['padRight', (m: any) => { m.padLeft = 40; m.padRight = 40; m.causal = true; }, 'field "padRight" must be 0 for a causal model ("causal": true), got 40'],
    ['receptiveField', (m: any) => { m.padLeft = 40; m.padRight = 39; }, 'field "receptiveField" must equal padLeft + padRight + 1 = 80, got 81'],
    ['pad', (m: any) => { m.padLeft = 80; m.padRight = 0; m.causal = true; }, 'field "pad" must equal padLeft (80), got 40'],
    ['stream.delay', (m: any) => { m.stream = { file: 's.onnx', input: 'x', output: 'y', states: [], delay: 3 }; }, 'field "stream.delay" must equal padRight (40), got 3'],
    ['stream.file', (m: any) => { m.stream = { file: '/s.onnx', input: 'x', output: 'y', states: [], delay: 40 }; }, 'field "stream.file" must be a file name relative'],
    ['stream.states[0].shape', (m: any) => { m.stream = { file: 's.onnx', input: 'x', output: 'y', states: [{ input: 'a', output: 'b', shape: [2, 3] }], delay: 40 }; }, 'field "stream.states[0].shape" must be [1, a, b]'],
  ])('%s', (field, change, message) => {
    const e = errorOf(meta(change));
    expect(e.field).toBe(field);
    expect(e.message).toContain(message);
  });
});

describe('the stream graph', () => {
  it('is read with { stream: true } and checked against stream.sha256', async () => {
    const b = await loadBundle(DEFAULT, { stream: true });
    expect(b.meta.stream?.file).toBe('model-stream.onnx');
    expect(b.meta.stream?.delay).toBe(40);
    expect(b.streamOnnx!.byteLength).toBe(readFileSync(join(DEFAULT, 'model-stream.onnx')).byteLength);
    const json = JSON.parse(readFileSync(join(DEFAULT, 'model.json'), 'utf8'));
    await expect(loadBundle({ json, onnx: readFileSync(join(DEFAULT, 'model.onnx')), streamOnnx: ONNX }, { stream: true }))
      .rejects.toThrow(/does not match model.json's "stream.sha256"/);
  });
});
