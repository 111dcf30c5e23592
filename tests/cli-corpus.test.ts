/**
 * A corpus of malformed inputs through the command line (`retarget ... --method copy` and `inspect`): every kind
 * gives exactly one line on stderr naming the file (and the line, where there is one), exit code 1, no stack
 * trace, and nothing written. And the valid-but-odd kinds (line ends, tabs, byte order marks, UTF-16, lowercase
 * keywords, scientific notation, one frame, 1000 fps, ...) are read and retargeted.
 */
import { describe, expect, it } from 'vitest';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, truncateSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { parseBvh } from '../src/index.js';
import { cliMain } from './helpers/cli.js';
import { humanoid, rigBvh } from './helpers/rigs.js';

const NAMES = { hips: 'Hips', spine: ['Spine', 'Spine1', 'Spine2'], neck: ['Neck'], head: 'Head', upLeg: '{S}UpLeg', leg: '{S}Leg',
  foot: '{S}Foot', toe: '{S}ToeBase', shoulder: '{S}Shoulder', arm: '{S}Arm', foreArm: '{S}ForeArm', hand: '{S}Hand' };
/** A valid 22-joint humanoid (cm, T-pose), 3 frames, written by the test helper: the base every kind edits. */
const BASE = rigBvh(humanoid(NAMES, { L: 'Left', R: 'Right' }), 3, (f, c) => (c === 1 ? 95 : c < 3 ? f : (f + c) % 7));
const CHANNELS = parseBvh(BASE).channelCount;

/** 1-based line of the first occurrence of `needle` in `text` (the test's own reading, to check messages). */
function lineOf(text: string, needle: string | RegExp, from = 0): number {
  const i = typeof needle === 'string' ? text.indexOf(needle, from) : text.slice(from).search(needle) + from;
  if (i < from) throw new Error(`corpus: ${String(needle)} not in the text`);
  return text.slice(0, i).split(/\r\n|\r|\n/).length;
}
/** Replace the first occurrence of `a` (which must exist) by `b`. */
function edit(text: string, a: string | RegExp, b: string): string {
  if (typeof a === 'string' ? !text.includes(a) : !a.test(text)) throw new Error(`corpus: ${String(a)} not in the base`);
  return text.replace(a, b);
}
const motionLine = (k: number) => lineOf(BASE, 'Frame Time') + k; // line of frame k (1-based)
const frameRow = (k: number) => BASE.split('\n')[motionLine(k) - 1];
const withFrames = (rows: string[], n = rows.length) => BASE.slice(0, BASE.indexOf('Frames:')) + `Frames: ${n}\nFrame Time: 0.033333\n${rows.join('\n')}\n`;
const rows3 = [frameRow(1), frameRow(2), frameRow(3)];

interface Kind {
  name: string;
  /** The file's text (or bytes); absent for the kinds that are not a file's content (missing, a folder). */
  text?: string | Uint8Array;
  /** The 1-based line the message must name, when the problem has one. */
  line?: number;
  /** What the message must say. */
  says: RegExp;
  /** Set up the path instead of writing `text` (missing file, a folder, a huge file). */
  make?: (path: string) => void;
  /** Extra CLI arguments. */
  args?: string[];
}

function deepChain(depth: number): string {
  const p = ['HIERARCHY', 'ROOT J0', '{', 'OFFSET 0 0 0', 'CHANNELS 3 Zrotation Xrotation Yrotation'];
  for (let i = 1; i < depth; i++) p.push(`JOINT J${i}`, '{', 'OFFSET 0 1 0', 'CHANNELS 3 Zrotation Xrotation Yrotation');
  for (let i = 0; i < depth; i++) p.push('}');
  p.push('MOTION', 'Frames: 1', 'Frame Time: 0.1', new Array(3 * depth).fill('0').join(' '));
  return p.join('\n');
}

const hipsBlock = BASE.indexOf('ROOT Hips');
const firstJoint = BASE.indexOf('JOINT ');
const KINDS: Kind[] = [
  { name: 'empty file', text: '', says: /is an empty file \(0 bytes\), not a motion file \(readable: BVH, FBX/ },
  { name: 'only blank lines', text: '\n\n  \n', line: 1, says: /empty file/ },
  { name: 'plain text', text: 'hello world\n', line: 1, says: /not a BVH file: expected "HIERARCHY", found "hello"/ },
  { name: 'random bytes', text: Uint8Array.from({ length: 3000 }, (_, i) => (i * 7919 + 13) % 251), says: /is binary data of no format this library reads \(first bytes 0d 97 26/ },
  { name: 'a JSON file', text: '{"joints": []}\n', says: /is a JSON file that is not glTF \(no "asset"\), not a motion file/ },
  { name: 'HIERARCHY only', text: 'HIERARCHY\n', line: 2, says: /unexpected end of file: expected "ROOT"/ },
  { name: 'no ROOT keyword', text: edit(BASE, 'ROOT Hips', 'Hips'), line: 2, says: /expected "ROOT", found "Hips"/ },
  { name: 'ROOT without a name', text: edit(BASE, 'ROOT Hips', 'ROOT'), line: 2, says: /ROOT without a name/ },
  { name: 'no brace after ROOT', text: edit(BASE, 'ROOT Hips\n{', 'ROOT Hips\n'), line: 4, says: /expected "\{" after ROOT "Hips", found "OFFSET"/ },
  { name: 'joint without OFFSET', text: edit(BASE, /(JOINT Spine\n\t*\{\n)\t*OFFSET 0 10 0\n/, '$1'), line: lineOf(BASE, 'JOINT Spine1') - 1, says: /joint "Spine" has no OFFSET before its first child/ },
  { name: 'OFFSET with two numbers', text: edit(BASE, 'OFFSET 0 95 0', 'OFFSET 0 95'), line: lineOf(BASE, 'CHANNELS 6'), says: /expected a number for the OFFSET of joint "Hips", found "CHANNELS"/ },
  { name: 'OFFSET not a number', text: edit(BASE, 'OFFSET 0 95 0', 'OFFSET 0 abc 0'), line: lineOf(BASE, 'OFFSET 0 95 0'), says: /expected a number for the OFFSET of joint "Hips", found "abc"/ },
  { name: 'OFFSET NaN', text: edit(BASE, 'OFFSET 0 95 0', 'OFFSET 0 nan 0'), line: lineOf(BASE, 'OFFSET 0 95 0'), says: /NaN value "nan"/ },
  { name: 'OFFSET out of range', text: edit(BASE, 'OFFSET 0 95 0', 'OFFSET 0 1e400 0'), line: lineOf(BASE, 'OFFSET 0 95 0'), says: /infinite or out-of-range value "1e400"/ },
  { name: 'CHANNELS count mismatch', text: edit(BASE, 'CHANNELS 6 Xposition', 'CHANNELS 5 Xposition'), line: lineOf(BASE, 'CHANNELS 6'), says: /CHANNELS count mismatch in joint "Hips": declares 5 channels but lists 6/ },
  { name: 'unknown channel', text: edit(BASE, 'CHANNELS 6 Xposition', 'CHANNELS 6 Wposition'), line: lineOf(BASE, 'CHANNELS 6'), says: /unknown channel name "Wposition"/ },
  { name: 'channel twice', text: edit(BASE, 'Xposition Yposition', 'Xposition Xposition'), line: lineOf(BASE, 'CHANNELS 6'), says: /channel Xposition listed twice/ },
  { name: 'channel count not a number', text: edit(BASE, 'CHANNELS 6', 'CHANNELS six'), line: lineOf(BASE, 'CHANNELS 6'), says: /expected the channel count after CHANNELS, found "six"/ },
  { name: 'CHANNELS after a child joint', text: edit(BASE, /(\t*CHANNELS 6 [^\n]*\n)([\s\S]*?)(\t*JOINT Spine1\n[\s\S]*?\n)(?=\t*\})/, '$1$2$3\tCHANNELS 1 Xrotation\n'), says: /CHANNELS|second/ },
  { name: 'duplicate joint name', text: edit(BASE, 'JOINT Spine1', 'JOINT Spine'), line: lineOf(BASE, 'JOINT Spine1'), says: /duplicate joint name "Spine" \(first defined at line \d+\)/ },
  { name: 'second OFFSET', text: edit(BASE, 'OFFSET 0 95 0', 'OFFSET 0 95 0\nOFFSET 0 95 0'), line: lineOf(BASE, 'OFFSET 0 95 0') + 1, says: /second OFFSET in joint "Hips"/ },
  { name: 'End Site without OFFSET', text: edit(BASE, /(End Site\n\t*\{\n)\t*OFFSET 0 5 0\n/, '$1'), says: /expected OFFSET in End Site, found "\}"/ },
  { name: '"End" without "Site"', text: edit(BASE, 'End Site', 'End'), says: /expected "End Site"/ },
  { name: 'an unclosed brace', text: edit(BASE, /\}\nMOTION/, 'MOTION'), line: lineOf(BASE, 'MOTION') - 1, says: /unbalanced braces: MOTION reached with 1 unclosed "\{"/ },
  { name: 'one "}" too many', text: edit(BASE, /\}\nMOTION/, '}\n}\nMOTION'), line: lineOf(BASE, 'MOTION'), says: /unbalanced braces: "\}" after the root joint was closed/ },
  { name: 'a second ROOT', text: edit(BASE, 'MOTION', 'ROOT Other\n{\nOFFSET 0 0 0\n}\nMOTION'), line: lineOf(BASE, 'MOTION'), says: /only one ROOT is supported/ },
  { name: 'no MOTION', text: BASE.slice(0, BASE.indexOf('MOTION')), says: /no motion: the file ends after the hierarchy/ },
  { name: 'MOTION misspelt', text: edit(BASE, 'MOTION', 'MOTOIN'), line: lineOf(BASE, 'MOTION'), says: /expected "MOTION" after the hierarchy, found "MOTOIN"/ },
  { name: 'no Frames line', text: edit(BASE, /Frames: 3\n/, ''), line: lineOf(BASE, 'Frames:'), says: /expected "Frames: <count>"/ },
  { name: 'Frames: -1', text: edit(BASE, 'Frames: 3', 'Frames: -1'), line: lineOf(BASE, 'Frames:'), says: /expected a whole number of frames after "Frames:", found "-1"/ },
  { name: 'Frames: 0', text: edit(BASE, 'Frames: 3', 'Frames: 0'), line: lineOf(BASE, 'Frames:'), says: /no motion: "Frames: 0"/ },
  { name: 'Frames: 2.5', text: edit(BASE, 'Frames: 3', 'Frames: 2.5'), line: lineOf(BASE, 'Frames:'), says: /whole number of frames/ },
  { name: 'a 1,000,000-frame header (above the limit)', text: edit(BASE, 'Frames: 3', 'Frames: 1000000'), line: lineOf(BASE, 'Frames:'), says: /"Frames: 1000000" is above the limit of 300000 frames per clip; split the clip/ },
  { name: 'no Frame Time', text: edit(BASE, /Frame Time: [^\n]*\n/, ''), line: lineOf(BASE, 'Frame Time'), says: /expected "Frame Time: <seconds>"/ },
  { name: 'Frame Time: 0', text: edit(BASE, /Frame Time: [^\n]*/, 'Frame Time: 0'), line: lineOf(BASE, 'Frame Time'), says: /frame time must be greater than 0/ },
  { name: 'Frame Time negative', text: edit(BASE, /Frame Time: [^\n]*/, 'Frame Time: -0.03'), line: lineOf(BASE, 'Frame Time'), says: /frame time must be greater than 0/ },
  { name: 'Frame Time not a number', text: edit(BASE, /Frame Time: [^\n]*/, 'Frame Time: fast'), line: lineOf(BASE, 'Frame Time'), says: /expected a number of seconds after "Frame Time:", found "fast"/ },
  { name: 'truncated: a frame missing', text: withFrames(rows3.slice(0, 2), 3), line: motionLine(3), says: /truncated motion: the file ends after frame 2 of 3/ },
  { name: 'truncated mid-frame', text: withFrames([...rows3.slice(0, 2), rows3[2].split(' ').slice(0, 10).join(' ')], 3).trimEnd(), line: motionLine(3), says: /truncated motion: frame 3 of 3 is short, 10 of \d+ values/ },
  { name: 'a short frame line', text: withFrames([rows3[0], rows3[1].split(' ').slice(1).join(' '), rows3[2]]), line: motionLine(2), says: new RegExp(`frame 2 has ${CHANNELS - 1} values, expected ${CHANNELS}`) },
  { name: 'a long frame line', text: withFrames([rows3[0], rows3[1] + ' 0', rows3[2]]), line: motionLine(2), says: new RegExp(`frame 2 has more than ${CHANNELS} values`) },
  { name: 'a word in a frame', text: withFrames([rows3[0], rows3[1].replace(/ \S+ /, ' x ').replace(/^(\S+ \S+ \S+ \S+) \S+/, '$1 oops'), rows3[2]]), line: motionLine(2), says: /expected a number, found "(x|oops)" at frame 2, value \d+ \(\w+ \w+\)/ },
  { name: 'NaN in a frame', text: withFrames([rows3[0], rows3[1], rows3[2].replace(/^(\S+ \S+ \S+ \S+)/, '$1 NaN')].map((r, i) => (i === 2 ? r.split(' ').slice(0, CHANNELS).join(' ') : r))), line: motionLine(3), says: /NaN value "NaN" at frame 3, value 5 \(Hips Xrotation\)/ },
  { name: 'Infinity in a frame', text: withFrames([rows3[0], rows3[1].replace(/^(\S+) \S+/, '$1 -1e999'), rows3[2]]), line: motionLine(2), says: /infinite or out-of-range value "-1e999" at frame 2, value 2 \(Hips Yposition\)/ },
  { name: 'junk after the last frame', text: BASE + 'end of take\n', line: motionLine(4), says: /unexpected data after the last frame \(Frames: 3\): found "end"/ },
  { name: 'no CHANNELS at all', text: BASE.slice(0, BASE.indexOf('MOTION')).replace(/\t*CHANNELS[^\n]*\n/g, '') + 'MOTION\nFrames: 1\nFrame Time: 0.1\n1\n', says: /the hierarchy has no CHANNELS/ },
  { name: 'UTF-16 without a mark, cut in the hierarchy', text: Uint8Array.from(Buffer.from(BASE.slice(0, 300), 'utf16le')), says: /unexpected end of file/ },
  { name: 'not a humanoid: one chain', text: deepChain(5), says: /no left knee found .*is this a humanoid rig\?/ },
  { name: 'not a humanoid: no arms', text: BASE.replace(/Left(Shoulder|Arm|ForeArm|Hand)/g, 'Prop$1'), says: /no left elbow found/ },
  { name: 'all OFFSETs zero', text: BASE.replace(/OFFSET [^\n]*/g, 'OFFSET 0 0 0'), says: /the rig has no size: its hip height is 0 cm .*all OFFSETs zero/ },
  { name: 'a length too large for float32', text: withFrames(rows3.map((r) => r.replace(/^(\S+) \S+/, '$1 3e38'))), line: lineOf(BASE, 'ROOT Hips'), args: ['--units', 'inch'], says: /the Yposition channel at frame 1 of joint "Hips" is too large: in cm \(inch, x2\.54 to cm\) it exceeds float32's 3\.4e38; .*give the units/ },
  { name: 'a result too large for the target', text: withFrames(rows3.map((r) => r.replace(/^(\S+) \S+/, '$1 3e38'))), says: /out-\d+\.bvh: the result is not finite at joint "Hips", frame 1 \(Yposition = Infinity\)/ },
  { name: 'a 200,000-deep chain (refused at its joint 20,001)', text: deepChain(200_000), line: lineOf(deepChain(20_001), 'JOINT J20000\n'), says: /more than 20000 joints, the limit per file/ },
  { name: 'more than 20,000 joints', text: deepChain(20_001), line: lineOf(deepChain(20_001), 'JOINT J20000\n'), says: /more than 20000 joints, the limit per file/ },
  { name: 'a mapping override naming no joint', text: BASE, args: ['--map', 'Head=Skull'], says: /mapping override: file joint 'Skull' for Head not found in the rig/ },
  { name: 'a mapping override against the hierarchy', text: BASE, args: ['--map', 'LeftHand=RightHand'], says: /is not below|not below/ },
  { name: 'a missing file', make: () => undefined, says: /cannot read file \(ENOENT\)/ },
  { name: 'a folder', make: (p) => mkdirSync(p), says: /cannot read file \(EISDIR\)/ },
  { name: 'a file above 256 MiB', make: (p) => { writeFileSync(p, 'HIERARCHY\n'); truncateSync(p, 257 * 2 ** 20); }, says: /the file is 257 MiB, above the limit of 256 MiB for one motion file; split the clip/ },
];

/** Valid files that look unusual: each must be read (and retargeted) with the frame count given. */
const ODD: { name: string; text: string | Uint8Array; frames: number; fps?: number }[] = [
  { name: 'CRLF line ends', text: BASE.replace(/\n/g, '\r\n'), frames: 3 },
  { name: 'CR line ends (old Mac)', text: BASE.replace(/\n/g, '\r'), frames: 3 },
  { name: 'spaces instead of tabs, tabs between numbers', text: BASE.replace(/\t/g, '    ').replace(/(\d) (-?\d)/g, '$1\t$2'), frames: 3 },
  { name: 'a UTF-8 byte order mark', text: '\ufeff' + BASE, frames: 3 },
  { name: 'UTF-16 LE with a byte order mark', text: Uint8Array.from(Buffer.from('\ufeff' + BASE, 'utf16le')), frames: 3 },
  { name: 'UTF-16 LE without a mark', text: Uint8Array.from(Buffer.from(BASE, 'utf16le')), frames: 3 },
  { name: 'UTF-16 BE with a byte order mark', text: Uint8Array.from(Buffer.from('\ufeff' + BASE, 'utf16le').swap16()), frames: 3 },
  { name: 'lowercase keywords', text: BASE.replace(/HIERARCHY|ROOT|JOINT|OFFSET|CHANNELS|End Site|MOTION|Frames|Frame Time/g, (k) => k.toLowerCase()), frames: 3 },
  { name: 'scientific notation', text: withFrames(rows3.map((r) => r.split(' ').map((v, i) => (i === 1 ? '9.5E+01' : `${Number(v) * 10}e-1`)).join(' '))), frames: 3 },
  { name: 'a 1-frame clip', text: withFrames([rows3[0]]), frames: 1 },
  { name: '1000 fps', text: edit(BASE, /Frame Time: [^\n]*/, 'Frame Time: 0.001'), frames: 3, fps: 1000 },
  { name: '"Frames:3" without a space, trailing blanks', text: BASE.replace('Frames: 3', 'Frames:3   ').replace(/\n/g, ' \n'), frames: 3 },
  { name: 'blank lines between frames', text: withFrames([rows3[0], '', rows3[1], '   ', rows3[2]], 3), frames: 3 },
  { name: 'names with spaces and a namespace', text: BASE.replace(/(ROOT|JOINT) (Left|Right)?(\S+)/g, '$1 rig:$2 $3'), frames: 3 },
  { name: 'a named End Site and "MOTION take_1"', text: BASE.replace(/End Site/g, 'End Site tip').replace('MOTION', 'MOTION take_1'), frames: 3 },
];

describe('a corpus of malformed inputs through the CLI', () => {
  it(`has at least 40 kinds (${KINDS.length})`, () => {
    expect(KINDS.length).toBeGreaterThanOrEqual(40);
    expect(new Set(KINDS.map((k) => k.name)).size).toBe(KINDS.length);
  });

  const dir = mkdtempSync(join(tmpdir(), 'tdcn-corpus-'));
  KINDS.forEach((kind, i) => {
    it(kind.name, async () => {
      const file = join(dir, `kind-${String(i).padStart(2, '0')}.bvh`);
      if (kind.make) kind.make(file);
      else writeFileSync(file, kind.text!);
      const out = join(dir, `out-${i}.bvh`);
      for (const args of [['retarget', file, '--target', 'long-legs', '-o', out, '--method', 'copy'], ['inspect', file]]) {
        const named = kind.name === 'a result too large for the target' ? out : file;
        if (args[0] === 'inspect' && named === out) continue; // inspect writes nothing, so this kind reads fine
        const r = await cliMain(...args, ...(kind.args ?? []));
        expect(r.code, `${args[0]}: ${r.stderr}`).toBe(1);
        const lines = r.stderr.split('\n').filter((l) => l.length > 0 && !/: units \w+ \(/.test(l));
        expect(lines, r.stderr).toHaveLength(1);
        const [line] = lines;
        expect(line).not.toMatch(/\bat .*\.(ts|js):\d+|Error:|undefined|\[object/);
        expect(line.startsWith(`tdcn-retarget: ${named}`), line).toBe(true);
        if (kind.line !== undefined) expect(line).toContain(`${named}:${kind.line}: `);
        expect(line).toMatch(kind.says);
        expect(existsSync(out)).toBe(false);
      }
    });
  });
});

describe('valid but unusual files are read', () => {
  const dir = mkdtempSync(join(tmpdir(), 'tdcn-odd-'));
  ODD.forEach((kind, i) => {
    it(kind.name, async () => {
      const file = join(dir, `odd-${i}.bvh`), out = join(dir, `odd-${i}-out.bvh`);
      writeFileSync(file, kind.text);
      const j = await cliMain('inspect', file, '--json');
      expect(j.code, j.stderr).toBe(0);
      const info = JSON.parse(j.stdout);
      expect(info.frames).toBe(kind.frames);
      expect(info.virtual).toEqual([]);
      if (kind.fps) expect(info.fps).toBeCloseTo(kind.fps, 6);
      const r = await cliMain('retarget', file, '--target', 'long-legs', '-o', out, '--method', 'copy', '-q');
      expect(r.code, r.stderr).toBe(0);
      expect(parseBvh(readFileSync(out, 'utf8')).frameCount).toBe(kind.frames);
    });
  });
});
