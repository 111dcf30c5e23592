/**
 * Seeded random mutations of BVH text for the fuzz tests (tests/bvh-fuzz.test.ts parses them,
 * tests/pipeline-fuzz.test.ts runs them through import, copy and export): token edits, random bytes, special
 * number spellings, braces, line edits, digits, line breaks and `Frames:` values.
 */

/** The hierarchy and the first `n` frames of a real file, with its own line ends, "Frames:" set to n. */
export function excerpt(text: string, n: number): string {
  const eol = text.includes('\r\n') ? '\r\n' : '\n';
  const lines = text.split(/\r?\n/);
  const ft = lines.findIndex((l) => /^\s*Frame Time:/i.test(l));
  const head = lines.slice(0, ft + 1).map((l) => (/^\s*Frames:/i.test(l) ? `Frames: ${n}` : l));
  return [...head, ...lines.slice(ft + 1, ft + 1 + n), ''].join(eol);
}

/** Tokens that stress the reader: NaN and infinity spellings, huge numbers, keywords out of place. */
export const SPECIAL = ['1e309', '-1e309', '1e-400', 'nan', 'NaN', '-nan(ind)', 'inf', '-Infinity', '1.#QNAN', '9'.repeat(400),
  '0x1F', '{', '}', '{}', 'JOINT', 'End', 'Site', 'End Site', 'ROOT', 'MOTION', 'CHANNELS', 'OFFSET', 'HIERARCHY',
  'Frames:', 'Frame Time:', '-', '.', '+', 'e5', '1e', '+-1', '1.2.3', '--1', '7', '0', '-0', '6', '3', '1e22', '1e23',
  '123456789012345678901234567890', '\u00e9', '\u0000', '\t', ' ', '\r', '\n', '\r\n', 'Xrotation', 'Wrotation'];

/** One mutation: the text and a random source in, the mutated text out. */
export type Mutation = (s: string, r: () => number) => string;

function tokenAt(s: string, pos: number): [number, number] {
  let a = pos, b = pos;
  while (a > 0 && !/\s/.test(s[a - 1])) a--;
  while (b < s.length && !/\s/.test(s[b])) b++;
  return [a, b];
}
/** A random element. */
export const pick = <T>(arr: readonly T[], r: () => number): T => arr[Math.floor(r() * arr.length)];
const at = (s: string, r: () => number) => Math.floor(r() * (s.length + 1));

/** The mutations by name. */
export const MUTATIONS: Record<string, Mutation> = {
  truncate: (s, r) => s.slice(0, at(s, r)),
  deleteToken: (s, r) => { const [a, b] = tokenAt(s, at(s, r)); return s.slice(0, a) + s.slice(b); },
  duplicateToken: (s, r) => { const [a, b] = tokenAt(s, at(s, r)); return s.slice(0, b) + ' ' + s.slice(a, b) + s.slice(b); },
  swapTokens: (s, r) => {
    let [a1, b1] = tokenAt(s, at(s, r)), [a2, b2] = tokenAt(s, at(s, r));
    if (a2 < a1) [a1, b1, a2, b2] = [a2, b2, a1, b1];
    if (b1 > a2) return s;
    return s.slice(0, a1) + s.slice(a2, b2) + s.slice(b1, a2) + s.slice(a1, b1) + s.slice(b2);
  },
  randomBytes: (s, r) => {
    const p = at(s, r);
    let junk = '';
    for (let i = 1 + Math.floor(r() * 8); i > 0; i--) junk += String.fromCharCode(r() < 0.9 ? Math.floor(r() * 256) : Math.floor(r() * 0xd7ff));
    return s.slice(0, p) + junk + s.slice(p);
  },
  special: (s, r) => { const [a, b] = tokenAt(s, at(s, r)); return s.slice(0, a) + pick(SPECIAL, r) + s.slice(b); },
  removeBrace: (s, r) => {
    const idx: number[] = [];
    for (let i = 0; i < s.length; i++) if (s[i] === '{' || s[i] === '}') idx.push(i);
    if (idx.length === 0) return s;
    const i = pick(idx, r);
    return s.slice(0, i) + s.slice(i + 1);
  },
  insertBrace: (s, r) => { const p = at(s, r); return s.slice(0, p) + (r() < 0.5 ? '{' : '}') + s.slice(p); },
  lines: (s, r) => {
    const lines = s.split('\n');
    const i = Math.floor(r() * lines.length), j = Math.floor(r() * lines.length);
    const k = r();
    if (k < 0.4) lines.splice(i, 1);
    else if (k < 0.7) lines.splice(i, 0, lines[j]);
    else [lines[i], lines[j]] = [lines[j], lines[i]];
    return lines.join('\n');
  },
  digit: (s, r) => {
    for (let tries = 0; tries < 20; tries++) {
      const p = Math.floor(r() * s.length);
      if (/[0-9]/.test(s[p])) return s.slice(0, p) + String(Math.floor(r() * 10)) + s.slice(p + 1);
    }
    return s;
  },
  lineBreaks: (s, r) => {
    const p = at(s, r);
    if (r() < 0.5) return s.slice(0, p) + '\n' + s.slice(p);
    const nl = s.indexOf('\n', p);
    return nl < 0 ? s : s.slice(0, nl) + ' ' + s.slice(nl + 1);
  },
  magnitude: (s, r) => {
    // A number scaled by 10^k, k in [-40, 40]: lengths and angles far outside any real file, still finite.
    for (let tries = 0; tries < 20; tries++) {
      const [a, b] = tokenAt(s, at(s, r));
      const v = Number(s.slice(a, b));
      if (s.slice(a, b).length && Number.isFinite(v)) return s.slice(0, a) + `${v || 1}e${Math.floor(r() * 81) - 40}` + s.slice(b);
    }
    return s;
  },
  frames: (s, r) => s.replace(/Frames:\s*\d+/, `Frames: ${pick(['0', '-1', '19', '21', '1', '1000000000000', '99999999999999999999', '2.5', ''], r)}`),
};
/** The names of {@link MUTATIONS}. */
export const NAMES = Object.keys(MUTATIONS);


/** Apply 1 to 3 random mutations to `base`; returns the text and the names of the mutations applied. */
export function mutate(base: string, r: () => number): { text: string; applied: string[] } {
  let text = base;
  const applied: string[] = [];
  for (let k = 1 + Math.floor(r() * 3); k > 0; k--) {
    const kind = pick(NAMES, r);
    applied.push(kind);
    text = MUTATIONS[kind](text, r);
  }
  return { text, applied };
}
