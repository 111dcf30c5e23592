/**
 * The public API by intent: src/index.ts names every export (no `export *`), internals stay out of it, and the
 * README's API table lists exactly the values the entry exports.
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import * as lib from '../src/index.js';

const ROOT = join(import.meta.dirname, '..');

/** The backticked names in the exports column of the README's "| area | exports |" table (`name(...)` counts as name; paths do not). */
function readmeTableNames(): string[] {
  const text = readFileSync(join(ROOT, 'README.md'), 'utf8');
  const start = text.indexOf('| area | exports |');
  expect(start, 'README has the API table').toBeGreaterThan(0);
  const rows = text.slice(start, text.indexOf('\n\n', start)).split('\n').slice(2);
  const cells = rows.map((r) => r.split('|')[2] ?? '').join(' ');
  const names = [...cells.matchAll(/`([A-Za-z_$][\w$]*)(?=[`(\s])/g)].map((m) => m[1]);
  return [...new Set(names)];
}

describe('the public API', () => {
  it('src/index.ts lists its exports by name (no export *)', () => {
    const text = readFileSync(join(ROOT, 'src', 'index.ts'), 'utf8');
    expect(text).not.toMatch(/^export\s+\*/m);
  });

  it('keeps internals out of the entry', () => {
    for (const name of ['qmulAt', 'qrotAt', 'qtoEulerDegAt', 'configureOrt', 'loadOrt', 'isNode', 'runWindowed', 'abortError']) {
      expect(lib, name).not.toHaveProperty(name);
    }
  });

  it("the README's API table lists exactly the entry's values", () => {
    const exported = Object.keys(lib).sort();
    const listed = readmeTableNames();
    const missing = exported.filter((n) => !listed.includes(n));
    const extra = listed.filter((n) => !exported.includes(n));
    expect(missing, 'exported but not in the README table').toEqual([]);
    expect(extra, 'in the README table but not exported').toEqual([]);
  });
});
