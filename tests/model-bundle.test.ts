/** Bundle loading (filesystem path, file: URL, http URL, in-memory) and metadata validation errors. */
import { readFileSync } from 'node:fs';
import { createServer, type Server } from 'node:http';
import type { AddressInfo } from 'node:net';
import { join } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { BundleError, loadBundle, validateMeta } from '../src/model/bundle.js';

const FIXTURE = fileURLToPath(new URL('./fixtures/tiny-model', import.meta.url));
const META = JSON.parse(readFileSync(join(FIXTURE, 'model.json'), 'utf8')) as Record<string, unknown>;
const ONNX = new Uint8Array(readFileSync(join(FIXTURE, 'model.onnx')));

/** A deep copy of the fixture's model.json with one change applied. */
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

describe('loadBundle', () => {
  it('reads a directory path under Node', async () => {
    const b = await loadBundle(FIXTURE);
    expect(b.meta.name).toBe('tiny-fixture');
    expect(b.meta.fps).toBe(30);
    expect(b.meta.pad).toBe(40);
    expect(b.inputChannels).toBe(223);
    expect(b.outputChannels).toBe(91);
    expect(b.mean).toBeInstanceOf(Float32Array);
    expect(b.mean.length).toBe(223);
    expect(b.std.length).toBe(223);
    expect(b.onnx.byteLength).toBe(ONNX.byteLength);
    expect(Buffer.isBuffer(b.onnx)).toBe(false);
  });

  it('reads a file: URL and in-memory bytes', async () => {
    const a = await loadBundle(pathToFileURL(FIXTURE).href);
    expect(a.meta.name).toBe('tiny-fixture');
    const b = await loadBundle({ json: META, onnx: ONNX });
    expect(b.meta.joints).toHaveLength(22);
    const c = await loadBundle({ json: JSON.stringify(META), onnx: ONNX.slice().buffer });
    expect(c.onnx.byteLength).toBe(ONNX.byteLength);
  });

  describe('over http (the browser path)', () => {
    let server: Server;
    let base = '';
    beforeAll(async () => {
      server = createServer((req, res) => {
        const name = (req.url ?? '').replace(/^\/models\/tiny\//, '');
        if (name === 'model.json' || name === 'model.onnx') {
          res.writeHead(200);
          res.end(readFileSync(join(FIXTURE, name)));
        } else {
          res.writeHead(404, 'Not Found');
          res.end();
        }
      });
      await new Promise<void>((r) => server.listen(0, '127.0.0.1', r));
      base = `http://127.0.0.1:${(server.address() as AddressInfo).port}`;
    });
    afterAll(() => new Promise<void>((r) => server.close(() => r())));

    it('fetches model.json and the onnx file it names', async () => {
      const b = await loadBundle(`${base}/models/tiny/`);
      expect(b.meta.name).toBe('tiny-fixture');
      expect(b.onnx.byteLength).toBe(ONNX.byteLength);
    });

    it('reports HTTP errors with the URL', async () => {
      await expect(loadBundle(`${base}/models/missing`)).rejects.toThrow(/models\/missing\/model\.json: HTTP 404/);
    });
  });

  it('reports a missing directory with the path', async () => {
    await expect(loadBundle(join(FIXTURE, 'nope'))).rejects.toThrow(/cannot read .*nope.*model\.json/);
  });

  it('checks the onnx sha256 when given', async () => {
    const bad = meta((m) => { m.onnx.sha256 = '0'.repeat(64); });
    await expect(loadBundle({ json: bad, onnx: ONNX })).rejects.toThrow(/model.onnx: the file does not match model.json.s "onnx.sha256".*damaged or from another model/);
  });
});

describe('validateMeta errors name the field', () => {
  it.each([
    ['pad', (m: any) => { m.pad = -1; }, 'model.json: field "pad" must be a non-negative integer'],
    ['pad', (m: any) => { m.pad = 1.5; }, 'field "pad" must be a non-negative integer'],
    ['pad', (m: any) => { delete m.pad; }, 'field "pad" is missing'],
    ['format', (m: any) => { m.format = 'other'; }, 'field "format" must be "tdcn-retarget-model"'],
    ['formatVersion', (m: any) => { m.formatVersion = 2; }, 'field "formatVersion" must be 1'],
    ['name', (m: any) => { m.name = ''; }, 'field "name" must be a non-empty string'],
    ['joints', (m: any) => { m.joints[3] = 'Chest'; }, 'field "joints" must equal the canonical joints'],
    ['parents', (m: any) => { m.parents[5] = 3; }, 'field "parents" must equal the canonical parents'],
    ['fps', (m: any) => { m.fps = 0; }, 'field "fps" must be a positive number'],
    ['receptiveField', (m: any) => { m.receptiveField = 31; }, 'field "receptiveField" must equal 2 * pad + 1 = 81'],
    ['inputBlocks[1].size', (m: any) => { m.inputBlocks[1].size = 87; }, 'field "inputBlocks[1].size" must be 88'],
    ['inputBlocks[2].name', (m: any) => { m.inputBlocks[2].name = 's'; }, 'field "inputBlocks[2].name" must be "r"'],
    ['inputBlocks', (m: any) => { m.inputBlocks.pop(); }, 'field "inputBlocks" must list 4 blocks'],
    ['outputBlocks[1].size', (m: any) => { m.outputBlocks[1].size = 4; }, 'field "outputBlocks[1].size" must be 3'],
    ['normalisation.mean', (m: any) => { m.normalisation.mean.pop(); }, 'field "normalisation.mean" must have 223 entries (the sum of the inputBlocks sizes), got 222'],
    ['normalisation.std', (m: any) => { m.normalisation.std.push(1); }, 'field "normalisation.std" must have 223 entries'],
    ['normalisation.std[5]', (m: any) => { m.normalisation.std[5] = 0; }, 'field "normalisation.std[5]" must be > 0'],
    ['normalisation.mean[7]', (m: any) => { m.normalisation.mean[7] = null; }, 'field "normalisation.mean[7]" must be a finite number'],
    ['normalisation', (m: any) => { m.normalisation = [1]; }, 'field "normalisation" must be an object'],
    ['normalisation.clip.limit', (m: any) => { m.normalisation.clip = { limit: -1, blocks: ['p'] }; }, 'field "normalisation.clip.limit" must be a positive number'],
    ['normalisation.clip.blocks', (m: any) => { m.normalisation.clip = { limit: 10, blocks: ['x'] }; }, 'field "normalisation.clip.blocks" must be a list of input block names (p, q, r, s)'],
    ['height.joints', (m: any) => { m.height.joints = ['Spine']; }, 'field "height.joints" must equal'],
    ['onnx.file', (m: any) => { m.onnx.file = '../x.onnx'; }, 'field "onnx.file" must be a file name relative to the bundle directory'],
    ['onnx.input', (m: any) => { delete m.onnx.input; }, 'field "onnx.input" is missing'],
    ['onnx.inputLayout', (m: any) => { m.onnx.inputLayout = 'NCT'; }, 'field "onnx.inputLayout" must be "NTC"'],
    ['onnx.opset', (m: any) => { m.onnx.opset = '17'; }, 'field "onnx.opset" must be an integer >= 1'],
    ['training.data', (m: any) => { m.training.data = {}; }, 'field "training.data" must be an array'],
    ['training.data[0].licence', (m: any) => { m.training.data = [{ file: 'a.bvh', sha256: 'ab' }]; }, 'field "training.data[0].licence" is missing'],
    ['metrics', (m: any) => { m.metrics = 3; }, 'field "metrics" must be an object'],
    ['rootNormalisation', (m: any) => { m.rootNormalisation = 'legs'; }, 'field "rootNormalisation" must be one of "hip", "height", got "legs"'],
  ])('%s', (field, change, msg) => {
    const e = errorOf(meta(change));
    expect(e.message).toContain(msg);
    expect(e.field).toBe(field);
  });

  it('rejects non-objects and bad JSON text', () => {
    expect(() => validateMeta([])).toThrow('model.json: must be a JSON object');
    expect(() => validateMeta('{')).toThrow(/model.json: not valid JSON/);
  });

  it('accepts the fixture', () => {
    expect(validateMeta(META).name).toBe('tiny-fixture');
  });

  it('reads rootNormalisation, "height" when absent (models before issue 11)', () => {
    expect(validateMeta(meta((m) => { delete m.rootNormalisation; })).rootNormalisation).toBe('height');
    expect(validateMeta(meta((m) => { m.rootNormalisation = 'hip'; })).rootNormalisation).toBe('hip');
  });
});
