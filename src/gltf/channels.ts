/**
 * The animations of a glTF file as typed node channels: names (unnamed ones are `animation N`), choosing one
 * by name or index, and reading its channels with their samplers checked (key times finite and increasing,
 * values finite, one value per key, three for CUBICSPLINE). glTF layout is kept: times in seconds, rotations
 * (x, y, z, w), translations and scales in the node's parent frame, scene units (metres).
 */
import { GltfError, readAccessor, type GltfDocument, type GltfJson } from './container.js';
import type { Interpolation } from './sampler.js';

/** Node paths a channel animates (morph `weights` and other targets are not node transforms). */
export type NodePath = 'rotation' | 'translation' | 'scale';

/** One channel of an animation on a node transform. */
export interface NodeChannel {
  node: number;
  path: NodePath;
  interpolation: Interpolation;
  /** Key times `[K]` (s). */
  times: Float64Array;
  /** Values `[K, C]`, `[3K, C]` for CUBICSPLINE (in-tangent, value, out-tangent). */
  values: Float64Array;
  /** C: 4 for rotation, 3 for translation and scale. */
  components: number;
}

/** The names of every animation, `animation N` (0-based) for an unnamed one. */
export function animationNames(json: GltfJson): string[] {
  return (json.animations ?? []).map((a, i) => (typeof a.name === 'string' && a.name.trim() ? a.name : `animation ${i}`));
}

/**
 * The index of the animation `clip` names (a name, or a 0-based index as a number or a digit string that is
 * not a name); the first when undefined.
 * @throws GltfError listing the names when there is no such animation
 */
export function chooseAnimation(fileName: string, names: string[], clip: string | number | undefined): number {
  if (clip === undefined) return 0;
  let i = typeof clip === 'number' ? clip : names.indexOf(clip);
  if (i < 0 && typeof clip === 'string' && /^\d+$/.test(clip.trim())) i = Number(clip);
  if (Number.isInteger(i) && i >= 0 && i < names.length) return i;
  const list = names.map((n, k) => `${k}: '${n}'`).join(', ');
  throw new GltfError(fileName, `has no animation ${typeof clip === 'number' ? clip : `'${clip}'`}; its animations are ${list}`);
}

const COMPONENTS: Record<NodePath, number> = { rotation: 4, translation: 3, scale: 3 };

/**
 * The node-transform channels of animation `index`, each with its sampler read and checked.
 * @returns the channels and a note per kind of channel that is not a node transform (e.g. `weights`)
 * @throws GltfError naming the animation and channel for a bad sampler (non-finite or decreasing key times,
 *   non-finite values, a value count that does not match the key count, an unknown interpolation or node)
 */
export async function readNodeChannels(doc: GltfDocument, index: number, name: string):
  Promise<{ channels: NodeChannel[]; skipped: string[] }> {
  const anim = doc.json.animations![index];
  const nodeCount = doc.json.nodes?.length ?? 0;
  const channels: NodeChannel[] = [];
  const skipped = new Set<string>();
  const list: Record<string, unknown>[] = Array.isArray(anim.channels) ? anim.channels : [];
  for (let c = 0; c < list.length; c++) {
    const ch = list[c] as { sampler?: number; target?: { node?: number; path?: string } };
    const where = `animation '${name}' channel ${c}`;
    const fail = (reason: string): never => { throw new GltfError(doc.fileName, `${where}: ${reason}`); };
    const path = ch.target?.path;
    if (path !== 'rotation' && path !== 'translation' && path !== 'scale') { skipped.add(String(path)); continue; }
    const node = ch.target?.node;
    if (node === undefined) { skipped.add(`${path} without a node`); continue; }
    if (!(Number.isInteger(node) && node >= 0 && node < nodeCount)) fail(`targets node ${node}, which does not exist`);
    const sampler = anim.samplers?.[ch.sampler ?? -1] ?? fail(`sampler ${ch.sampler} does not exist`);
    const interpolation = (sampler.interpolation ?? 'LINEAR') as Interpolation;
    if (!['LINEAR', 'STEP', 'CUBICSPLINE'].includes(interpolation)) fail(`unknown interpolation '${interpolation}'`);
    const times = (await readAccessor(doc, sampler.input)).values;
    const { values, components } = await readAccessor(doc, sampler.output);
    const C = COMPONENTS[path];
    if (components !== C) fail(`${path} values have ${components} components, expected ${C}`);
    const per = interpolation === 'CUBICSPLINE' ? 3 : 1;
    if (!times.length) fail('has no keys');
    if (values.length !== times.length * C * per) {
      fail(`${times.length} key times but ${values.length / C} values (expected ${times.length * per} for ${interpolation})`);
    }
    for (let k = 0; k < times.length; k++) {
      if (!Number.isFinite(times[k])) fail(`key time ${k} is ${times[k]}`);
      if (k > 0 && times[k] < times[k - 1]) fail(`key times decrease at key ${k} (${times[k - 1]} then ${times[k]} s)`);
    }
    for (let v = 0; v < values.length; v++) {
      if (!Number.isFinite(values[v])) fail(`${path} value ${Math.floor(v / C)} is ${values[v]} (keys must be finite numbers)`);
    }
    channels.push({ node, path, interpolation, times, values, components: C });
  }
  return { channels, skipped: [...skipped] };
}
