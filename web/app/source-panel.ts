/**
 * The source panel's files: dropped or opened files -> the library's format-neutral `MotionSource`
 * (`importMotion`, which picks the reader by the file's content: BVH, FBX, glTF/GLB with animations, VRM
 * Animation), and the clip picker for a file with several animations.
 *
 * FBX is read by the library's `tdcn-retarget/fbx` entry (src/fbx, the only library code that needs three.js),
 * imported here by a literal path so that Vite bundles it, as a chunk of its own loaded on the first FBX.
 *
 * ```ts
 * const file = await sourceFileOf(droppedFiles);                     // the motion file, a .gltf's buffers
 * const source = await readSource(file, { override: {}, clip: 1 });  // throws one line naming the file
 * const picker = new ClipPicker(row, (clip) => reread({ clip }));
 * picker.show(source.clips, source.clipIndex);                        // hidden for a single animation
 * ```
 */
import {
  MAX_BVH_BYTES, importMotion, sniffFormat,
  type MappingOverride, type MotionFormat, type MotionReader, type MotionSource, type Units,
} from '../../src/index.js';
import type { SourceFile } from './state.js';

/** The formats' names, as the panel says them. */
export const FORMAT_LABEL: Record<MotionFormat, string> = {
  bvh: 'BVH', fbx: 'FBX', gltf: 'glTF', vrma: 'VRM Animation', 'asf-amc': 'ASF/AMC',
};

/** A .gltf's side files (buffers, images): given to the reader with it, never a source themselves. */
const SIDE_FILE = /\.(bin|png|jpe?g|webp|ktx2)$/i;

/** The FBX reader of the library's fbx entry, loaded on the first FBX file. */
const readFbx: MotionReader = async (bytes, options) => (await import('../../src/fbx/index.js')).readFbxMotion(bytes, options);

const bytesOf = async (f: File): Promise<Uint8Array> => new Uint8Array(await f.arrayBuffer());

/**
 * The source among dropped or picked files: a .gltf with the other files as its resources, else the first
 * file that is not a .gltf's side file (a lone side file is read, and named by the error, as any other).
 * @throws Error naming the file when it is above the size limit
 */
export async function sourceFileOf(files: File[]): Promise<SourceFile> {
  const main = files.find((f) => /\.gltf$/i.test(f.name)) ?? files.find((f) => !SIDE_FILE.test(f.name)) ?? files[0];
  if (main.size > MAX_BVH_BYTES) {
    throw new Error(`${main.name}: the file is ${(main.size / 2 ** 20).toFixed(0)} MiB, above the limit of ` +
      `${MAX_BVH_BYTES / 2 ** 20} MiB for one motion file; split the clip into shorter files`);
  }
  const resources: Record<string, Uint8Array> = {};
  if (/\.gltf$/i.test(main.name)) for (const f of files) if (f !== main) resources[f.name] = await bytesOf(f);
  return { fileName: main.name, bytes: await bytesOf(main), resources };
}

/** How to read the source file: the manual mapping, the units the user chose, the animation (0-based index). */
export interface SourceReadOptions { override: MappingOverride; units?: Units; clip?: number }

/**
 * Read a motion file by its content.
 * @returns the library's `MotionSource` (file and canonical motion, units, warnings, the file's clips)
 * @throws Error with one line naming the file: not a motion file (what it is), a glTF character without
 *   animation (drop it on the target panel), a broken file (the reader's error), no frames
 */
export async function readSource(file: SourceFile, options: SourceReadOptions): Promise<MotionSource> {
  const { fileName, bytes, resources } = file;
  const sniffed = sniffFormat(bytes);
  if (sniffed.format === 'gltf' && sniffed.gltf?.animations === 0) {
    throw new Error(`${fileName}: ${sniffed.what} has no animation; drop it on the target panel to use it as a character`);
  }
  let source: MotionSource;
  try {
    source = await importMotion(bytes, {
      fileName, clip: options.clip, units: options.units, map: options.override, resources, readers: { fbx: readFbx },
    });
  } catch (e) {
    // An FBX without animation is a character (or a skeleton) for the target panel, as a still glTF is.
    if (sniffed.format === 'fbx' && /has no animation stack/.test(String((e as Error).message))) {
      throw new Error(`${fileName}: ${sniffed.what} has no animation; drop it on the target panel to use it as a character`);
    }
    throw e;
  }
  if (source.clip.frameCount < 1) throw new Error(`${fileName}: the file has no frames`);
  return source;
}

/** One line on the source: frames, rate, length, joints, the format. */
export function describeSource(s: MotionSource): string {
  const { frameCount, fps } = s.clip;
  const rate = Math.abs(fps - Math.round(fps)) < 0.01 ? String(Math.round(fps)) : fps.toFixed(2);
  return `${FORMAT_LABEL[s.format]} · ${frameCount} frames · ${rate} fps · ${(frameCount / fps).toFixed(1)} s · ` +
    `${s.fileMotion.skeleton.names.length} joints`;
}

/**
 * The clip picker: a `<select>` of the file's animations, built in `wrap` (hidden for a file with one):
 * `<label for=ID>Clip</label> <select id=ID>`. Choosing one reports its index; the page reads it.
 */
export class ClipPicker {
  private readonly select = document.createElement('select');

  constructor(private readonly wrap: HTMLElement, id: string, onChange: (clip: number) => void) {
    const label = document.createElement('label');
    label.htmlFor = id;
    label.textContent = 'Clip';
    this.select.id = id;
    this.select.setAttribute('aria-label', 'Source clip');
    wrap.replaceChildren(label, ' ', this.select);
    wrap.hidden = true;
    this.select.addEventListener('change', () => onChange(Number(this.select.value)));
  }

  /** List the file's clips with `index` selected; one clip (or none) hides the picker. */
  show(clips: readonly string[], index: number): void {
    this.wrap.hidden = clips.length < 2;
    this.select.replaceChildren(...clips.map((name, i) => new Option(name || `clip ${i + 1}`, String(i), false, i === index)));
    this.select.value = String(index);
  }
}
