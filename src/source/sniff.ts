/**
 * What a file is, from its first bytes (never from its name alone): the motion formats the library reads, and
 * the common files that are none of them, so that a wrong drop gets one line naming what it is.
 */
import type { MotionFormat } from '../types.js';
import type { GltfJson } from '../gltf/container.js';
import { isAsciiFbx, isBinaryFbx } from '../fbx/header.js';
import { isVrma } from '../vrma/read.js';

/** What {@link sniffFormat} found. `format` is set for a readable motion format; `what` always describes it. */
export interface Sniffed {
  format: MotionFormat | null;
  /** Human words for what the file is, e.g. "binary FBX 7.4", "a PNG image", "glTF JSON". */
  what: string;
  /** For glTF/GLB: whether it declares VRM (a character) and whether it has animations, when known. */
  gltf?: { glb: boolean; vrm: boolean; animations: number };
}

const ascii = (b: Uint8Array, from: number, to: number) => String.fromCharCode(...b.subarray(from, Math.min(to, b.length)));
const startsWith = (b: Uint8Array, sig: number[]) => sig.every((x, i) => b[i] === x);

/** Signatures of common non-motion files (first bytes). */
const OTHER_FILES: { sig: number[]; what: string }[] = [
  { sig: [0x89, 0x50, 0x4e, 0x47], what: 'a PNG image' },
  { sig: [0xff, 0xd8, 0xff], what: 'a JPEG image' },
  { sig: [0x47, 0x49, 0x46, 0x38], what: 'a GIF image' },
  { sig: [0x52, 0x49, 0x46, 0x46], what: 'a RIFF file (WebP image, WAV or AVI)' },
  { sig: [0x50, 0x4b, 0x03, 0x04], what: 'a ZIP archive (unpack it and open the motion file inside)' },
  { sig: [0x1f, 0x8b], what: 'a gzip archive (unpack it first)' },
  { sig: [0x25, 0x50, 0x44, 0x46], what: 'a PDF document' },
  { sig: [0x37, 0x7a, 0xbc, 0xaf], what: 'a 7z archive (unpack it first)' },
  { sig: [0x1a, 0x45, 0xdf, 0xa3], what: 'a Matroska/WebM video' },
  { sig: [0x42, 0x4c, 0x45, 0x4e, 0x44, 0x45, 0x52], what: 'a Blender .blend file (export it from Blender as FBX, glTF or BVH)' },
];

/** The JSON chunk of a GLB (its first chunk), or null when it cannot be read. */
function glbJson(bytes: Uint8Array): unknown {
  if (bytes.length < 20) return null;
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const length = view.getUint32(12, true);
  if (view.getUint32(16, true) !== 0x4e4f534a || 20 + length > bytes.length) return null;
  try { return JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + length))); } catch { return null; }
}

interface GltfJsonShape { extensionsUsed?: unknown; extensions?: Record<string, unknown>; animations?: unknown[] }

function describeGltf(json: GltfJsonShape | null, glb: boolean): Sniffed {
  const used = Array.isArray(json?.extensionsUsed) ? (json!.extensionsUsed as unknown[]) : [];
  const ext = json?.extensions ?? {};
  const has = (name: string) => used.includes(name) || name in ext;
  const animations = Array.isArray(json?.animations) ? json!.animations.length : 0;
  const vrm = has('VRMC_vrm') || has('VRM');
  const container = glb ? 'GLB' : 'glTF JSON';
  // The VRMA reader's own test of the extension, so sniffing and reading cannot disagree.
  if (json && isVrma(json as GltfJson)) return { format: 'vrma', what: `a VRM Animation (${container})`, gltf: { glb, vrm, animations } };
  return { format: 'gltf', what: vrm ? `a VRM character (${container})` : `a glTF file (${container})`, gltf: { glb, vrm, animations } };
}

/** The first non-space characters of a text file, without a byte order mark (UTF-8 only; UTF-16 is handled by the BVH decoder). */
function textStart(bytes: Uint8Array, n = 4096): string {
  let s = new TextDecoder('utf-8', { fatal: false }).decode(bytes.subarray(0, n));
  if (s.charCodeAt(0) === 0xfeff) s = s.slice(1);
  return s.trimStart();
}

/** Whether the bytes look like text (few control characters other than tabs and line breaks; UTF-16 counts). */
function looksLikeText(bytes: Uint8Array): boolean {
  const n = Math.min(bytes.length, 1024);
  if (n === 0) return true;
  if ((bytes[0] === 0xff && bytes[1] === 0xfe) || (bytes[0] === 0xfe && bytes[1] === 0xff)) return true;
  let zeros = 0, control = 0;
  for (let i = 0; i < n; i++) {
    const c = bytes[i];
    if (c === 0) zeros++;
    else if (c < 9 || (c > 13 && c < 32)) control++;
  }
  // UTF-16 ASCII text: a zero in every other byte and nothing else odd.
  if (zeros >= 0.4 * n && zeros <= 0.6 * n && control === 0) return true;
  return zeros === 0 && control <= n * 0.01;
}

/**
 * Identify a file by its content.
 * @param bytes the whole file (only its first few kilobytes are read, plus a GLB's JSON chunk)
 * @returns the motion format it is (`format`), or `format: null` and what it is instead
 */
export function sniffFormat(bytes: Uint8Array): Sniffed {
  if (bytes.length === 0) return { format: null, what: 'an empty file (0 bytes)' };
  if (isBinaryFbx(bytes)) {
    const version = bytes.length >= 27 ? new DataView(bytes.buffer, bytes.byteOffset + 23, 4).getUint32(0, true) : NaN;
    return { format: 'fbx', what: `binary FBX${Number.isFinite(version) ? ` ${(version / 1000).toFixed(1)}` : ''}` };
  }
  if (ascii(bytes, 0, 4) === 'glTF') return describeGltf(glbJson(bytes) as GltfJsonShape | null, true);
  for (const o of OTHER_FILES) if (startsWith(bytes, o.sig)) return { format: null, what: o.what };
  if (!looksLikeText(bytes)) {
    const hex = Array.from(bytes.subarray(0, 8), (b) => b.toString(16).padStart(2, '0')).join(' ');
    return { format: null, what: `binary data of no format this library reads (first bytes ${hex})` };
  }
  const head = textStart(bytes);
  if (isAsciiFbx(bytes)) return { format: 'fbx', what: 'ASCII FBX' };
  if (head.startsWith('{')) {
    if (/"asset"\s*:/.test(head) || /"VRMC_vrm_animation"/.test(head)) {
      let json: GltfJsonShape | null = null;
      try { json = JSON.parse(new TextDecoder().decode(bytes)); } catch { /* the reader names the error */ }
      return describeGltf(json, false);
    }
    return { format: null, what: 'a JSON file that is not glTF (no "asset")' };
  }
  if (/^(#[^\n]*\n\s*)*:(version|name|units|documentation|root|bonedata)\b/.test(head)) return { format: 'asf-amc', what: 'an ASF skeleton' };
  if (/^(#[^\n]*\n\s*)*:(FULLY-SPECIFIED|DEGREES|RADIANS)\b/i.test(head)) return { format: 'asf-amc', what: 'an AMC motion (needs its ASF skeleton)' };
  if (/^<\?xml|^<!DOCTYPE|^<html|^<COLLADA/i.test(head)) {
    return { format: null, what: /COLLADA/i.test(head) ? 'a COLLADA (.dae) file (export it as FBX, glTF or BVH)' : 'an XML/HTML document' };
  }
  // Everything else that is text goes to the BVH reader: its errors name the line (e.g. "expected HIERARCHY").
  return { format: 'bvh', what: 'BVH text' };
}
