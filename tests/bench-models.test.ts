/** tools/bench/bench.ts: `--models all` finds every bundle (a new one without code changes); regenerating keeps other commands' sections. */
import { mkdirSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { keptSections, resolveModels } from '../tools/bench/bench.js';

const root = mkdtempSync(join(os.tmpdir(), 'bench-models-'));
afterAll(() => rmSync(root, { recursive: true, force: true }));

describe('bench --models', () => {
  it('all: every folder with a model.json, default first, then by name', () => {
    for (const n of ['cmu', 'default', 'causal', 'zeta']) {
      mkdirSync(join(root, n));
      writeFileSync(join(root, n, 'model.json'), '{}');
    }
    mkdirSync(join(root, 'notes')); // no model.json: not a bundle
    expect(resolveModels('all', root).map((d) => d.slice(root.length + 1))).toEqual(['default', 'causal', 'cmu', 'zeta']);
  });
  it('names resolve inside the models folder, anything else as a path', () => {
    expect(resolveModels('cmu,/elsewhere/m', root)).toEqual([join(root, 'cmu'), '/elsewhere/m']);
  });
  it('the real public/models has the shipped bundles', () => {
    const names = resolveModels('all').map((d) => d.split('/').pop());
    expect(names[0]).toBe('default');
    expect(names).toContain('cmu');
  });
});

describe('bench --out keeps the sections other commands wrote', () => {
  it('drops the generated ones, keeps the rest in order', () => {
    const md = '# Performance\n\nintro\n\n## Machine\n\nm\n\n## Stages\n\n| a |\n\n## Sources (2026-12-18)\n\ns1\n\n## Character target\n\nc\n\n## Batch (2026-12-18)\n\nb1\n\n## Command\n\nx\n';
    expect(keptSections(md)).toEqual(['## Sources (2026-12-18)\n\ns1\n', '## Batch (2026-12-18)\n\nb1\n']);
  });
});
