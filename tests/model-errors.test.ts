/**
 * A damaged or mismatched model bundle through the command line: one line naming the file and what to do, exit
 * 1, no onnxruntime log line, nothing written. Truncated and random `model.onnx`, a `model.onnx` from another
 * export (caught by model.json's sha256; the shipped bundle records it), a `pad` that does not fit the graph,
 * and a clip whose Frame Time makes it too long for the network.
 */
import { describe, expect, it } from 'vitest';
import { createHash, randomBytes } from 'node:crypto';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { cliMain, ROOT } from './helpers/cli.js';

const DEFAULT = join(ROOT, 'public/models/default');
const TINY = join(ROOT, 'tests/fixtures/tiny-model');
const SAMPLE = join(ROOT, 'public/samples/cmu_01_01_jumps.bvh');

/** A copy of the default bundle in a temp folder, with `edit` applied to model.json and the ONNX bytes. */
function bundle(edit: { json?: (m: any) => void; onnx?: (b: Buffer) => Buffer }): string {
  const dir = join(mkdtempSync(join(tmpdir(), 'tdcn-model-')), 'bundle');
  mkdirSync(dir);
  const meta = JSON.parse(readFileSync(join(DEFAULT, 'model.json'), 'utf8'));
  edit.json?.(meta);
  writeFileSync(join(dir, 'model.json'), JSON.stringify(meta));
  const onnx = readFileSync(join(DEFAULT, 'model.onnx'));
  writeFileSync(join(dir, 'model.onnx'), edit.onnx ? edit.onnx(onnx) : onnx);
  return dir;
}
const noSha = (m: any) => { delete m.onnx.sha256; };

async function expectOneLine(modelDir: string, pattern: RegExp) {
  const out = join(mkdtempSync(join(tmpdir(), 'tdcn-out-')), 'out.bvh');
  const r = await cliMain('retarget', SAMPLE, '--target', 'long-legs', '-o', out, '--model', modelDir, '-q');
  expect(r.code, r.stderr).toBe(1);
  const lines = r.stderr.trim().split('\n');
  expect(lines, r.stderr).toHaveLength(1);
  expect(lines[0]).toMatch(pattern);
  expect(r.stderr).not.toMatch(/onnxruntime:,|\n\s+at /);
  expect(existsSync(out)).toBe(false);
}

describe('a damaged model bundle fails with one line naming the file', () => {
  it('the shipped model.json records the sha256 of its model.onnx', () => {
    const meta = JSON.parse(readFileSync(join(DEFAULT, 'model.json'), 'utf8'));
    expect(meta.onnx.sha256).toBe(createHash('sha256').update(readFileSync(join(DEFAULT, 'model.onnx'))).digest('hex'));
  });

  it('a truncated model.onnx: the sha256 names it; without a sha256, onnxruntime cannot parse it', async () => {
    await expectOneLine(bundle({ onnx: (b) => b.subarray(0, 20000) }),
      /bundle\/model\.onnx: the file does not match model\.json's "onnx\.sha256".*damaged or from another model; copy the bundle/);
    await expectOneLine(bundle({ json: noSha, onnx: (b) => b.subarray(0, 20000) }),
      /bundle\/model\.onnx: not a readable ONNX model \(onnxruntime: .*protobuf parsing failed.*\); the file is truncated or not an ONNX file/);
  });

  it('random bytes as model.onnx', async () => {
    await expectOneLine(bundle({ json: noSha, onnx: () => randomBytes(5000) }), /bundle\/model\.onnx: not a readable ONNX model/);
  });

  it('a model.onnx from another export (swapped) is refused by the sha256', async () => {
    await expectOneLine(bundle({ onnx: () => readFileSync(join(TINY, 'model.onnx')) }),
      /bundle\/model\.onnx: the file does not match model\.json's "onnx\.sha256"/);
  });

  for (const pad of [3, 39, 41, 60]) {
    it(`a pad of ${pad} in model.json for a graph that takes 40`, async () => {
      await expectOneLine(bundle({ json: (m) => { m.pad = pad; m.padLeft = pad; m.padRight = pad; m.receptiveField = 2 * pad + 1; delete m.stream; } }),
        new RegExp(`model\\.json: field "pad" \\(${pad}\\) does not fit the graph .*bundle/model\\.onnx: an input of ${2 * pad + 1} frames .*export the bundle again`));
    });
  }

  it('an empty model.onnx and a model.json that is not JSON', async () => {
    await expectOneLine(bundle({ onnx: () => Buffer.alloc(0) }), /bundle\/model\.onnx: the ONNX file is empty; copy the model bundle again/);
    const dir = bundle({});
    writeFileSync(join(dir, 'model.json'), '{"format": "tdcn-retarget-model", ');
    await expectOneLine(dir, /bundle\/model\.json\): not valid JSON/);
  });
});

describe('a clip too long for the network', () => {
  it('a huge Frame Time fails at once naming the file and the limit', async () => {
    const dir = mkdtempSync(join(tmpdir(), 'tdcn-ft-'));
    const src = join(dir, 'slow.bvh');
    writeFileSync(src, readFileSync(SAMPLE, 'utf8').replace(/Frame Time:.*/, 'Frame Time: 1e9'));
    const r = await cliMain('retarget', src, '--target', 'long-legs', '-o', join(dir, 'out.bvh'), '-q');
    expect(r.code).toBe(1);
    expect(r.stderr.trim()).toMatch(/^tdcn-retarget: \S*slow\.bvh: retarget: the clip lasts 600000000000 s .* above the limit of 300000: check the file's Frame Time/);
    expect(existsSync(join(dir, 'out.bvh'))).toBe(false);
  });
});
