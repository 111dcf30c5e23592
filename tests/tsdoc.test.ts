/**
 * "Every export carries TSDoc", kept true: every name the package exports from src/index.ts (values and types,
 * followed through `export *` and `export { ... } from`) is declared with a `/** ... *\/` comment directly above
 * its declaration. The exports are resolved from the source text (TypeScript 7 ships no compiler API to Node);
 * the resolver is checked against the runtime exports of the module, so it cannot silently miss names.
 */
import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import * as lib from '../src/index.js';

const SRC = join(import.meta.dirname, '..', 'src');

interface Decl { file: string; line: number; documented: boolean }

/** The source without string and template contents (so a brace or `export` inside a string is not read). */
function blankStrings(text: string): string {
  return text.replace(/(['"`])(?:\\.|(?!\1)[^\\\n])*\1/g, (m) => m[0] + ' '.repeat(m.length - 2) + m[0]);
}

const cache = new Map<string, Map<string, Decl>>();

/** Exported name -> its declaration, for one module file (following re-exports). */
function exportsOf(file: string): Map<string, Decl> {
  const hit = cache.get(file);
  if (hit) return hit;
  const out = new Map<string, Decl>();
  cache.set(file, out);
  const raw = readFileSync(file, 'utf8');
  const text = blankStrings(raw);
  const lineAt = (i: number) => text.slice(0, i).split('\n').length;
  const target = (spec: string) => resolve(dirname(file), spec.replace(/\.js$/, '.ts'));
  const specAt = (i: number) => /['"]([^'"]+)['"]/.exec(raw.slice(i))![1];
  // export * from '...'
  for (const m of text.matchAll(/^export\s+\*\s+from\s+(['"])/gm)) {
    for (const [name, d] of exportsOf(target(specAt(m.index! + m[0].length - 1)))) if (!out.has(name)) out.set(name, d);
  }
  // export { a, b as c, type T } from '...'   and   export type { A } from '...'
  for (const m of text.matchAll(/^export\s+(?:type\s+)?\{([^}]*)\}\s*from\s*(['"])/gm)) {
    const from = exportsOf(target(specAt(m.index! + m[0].length - 1)));
    for (const item of m[1].split(',').map((s) => s.trim()).filter(Boolean)) {
      const [orig, alias] = item.replace(/^type\s+/, '').split(/\s+as\s+/);
      const d = from.get(orig);
      if (!d) throw new Error(`${file}: re-exports ${orig}, which ${specAt(m.index! + m[0].length - 1)} does not export`);
      out.set(alias ?? orig, d);
    }
  }
  // Declarations: export [declare] [async] function|function*|const|let|class|abstract class|interface|type|enum NAME
  const declRe = /^export\s+(?:declare\s+)?(?:default\s+)?(?:async\s+)?(?:abstract\s+)?(?:function\s*\*?|const|let|var|class|interface|type|enum)\s+([A-Za-z_$][\w$]*)/gm;
  for (const m of text.matchAll(declRe)) {
    // Documented: a `/** ... */` block ends on the line directly above (a module comment followed by a blank
    // line, or a `//` comment, does not count).
    const before = raw.slice(0, m.index!);
    const end = /\*\/[ \t]*\r?\n[ \t]*$/.exec(before);
    const start = end ? before.lastIndexOf('/*', end.index) : -1;
    out.set(m[1], { file, line: lineAt(m.index!), documented: start >= 0 && before.startsWith('/**', start) });
  }
  return out;
}

describe('TSDoc on every export of src/index.ts', () => {
  const exported = exportsOf(join(SRC, 'index.ts'));

  it('the resolver finds every runtime export (so no name escapes the check)', () => {
    const missing = Object.keys(lib).filter((k) => !exported.has(k));
    expect(missing).toEqual([]);
    expect(exported.size).toBeGreaterThan(Object.keys(lib).length); // the types too
  });

  it('every exported name is declared with a /** */ comment directly above it', () => {
    const undocumented = [...exported].filter(([, d]) => !d.documented)
      .map(([name, d]) => `${name} (${d.file.slice(SRC.length + 1)}:${d.line})`);
    expect(undocumented).toEqual([]);
  });
});
