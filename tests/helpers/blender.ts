/**
 * Fixtures from a real exporter: a BVH clip exported by Blender (Debian's 3.4.1, headless) as binary FBX or
 * GLB, through tests/fixtures/blender_export.py. Made files are cached under `<repo>/.cache/exporters/`,
 * keyed by a hash of the BVH bytes, the options and the script, so a test pays Blender's start-up once.
 * A missing Blender makes the test FAIL with the install line (nothing is skipped).
 */
import { execFileSync, spawnSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { existsSync, mkdirSync, readFileSync, renameSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const REPO = resolve(dirname(fileURLToPath(import.meta.url)), '..', '..');
/** `<repo>/.cache/exporters`. */
export const EXPORTER_CACHE = join(REPO, '.cache', 'exporters');
/** The Blender Python script the helper runs. */
export const BLENDER_SCRIPT = join(REPO, 'tests', 'fixtures', 'blender_export.py');

/** Options of {@link blenderExport}. */
export interface BlenderExportOptions {
  format: 'fbx' | 'glb';
  /** Keep only the first N frames (default: all). */
  frames?: number;
  /** Rename every bone to `mixamorig:<name>` (a Mixamo-like file). */
  mixamoNames?: boolean;
  /**
   * Add a few vertices skinned to the armature (the file gets a skin, clusters and a bind pose); a number
   * adds that many such meshes (2: every bone is linked by two skins' clusters, as in characters with eyes).
   */
  withMesh?: boolean | number;
  /** FBX only: write the file Z-up (Blender's axes: UpAxis 2) instead of Y-up. */
  zUp?: boolean;
  /**
   * BVH unit -> Blender unit (metres), Blender's BVH import `global_scale` (default 1: one BVH unit becomes
   * one metre, which Blender's FBX export writes as 100 cm: FBX UnitScaleFactor 100, values in BVH units).
   */
  scale?: number;
}

/** The Blender executable: `$BLENDER`, else `blender` on the PATH. */
const blenderBin = () => process.env.BLENDER ?? 'blender';
const INSTALL_HINT = 'install it with `apt-get install -y blender python3-numpy` (Debian; .ci/run does this)';
const working = new Set<string>();

/**
 * Checks once per process that Blender runs (also when every fixture is cached, so a machine without
 * Blender fails the tests that need it rather than passing on a warm cache).
 * @throws Error with the install line when Blender cannot be run
 */
export function requireBlender(bin = blenderBin()): void {
  if (working.has(bin)) return;
  const r = spawnSync(bin, ['--version'], { encoding: 'utf8', timeout: 60_000 });
  if (r.error || r.status !== 0) throw new Error(`blender (${bin}) is missing or does not run: ${INSTALL_HINT}`);
  working.add(bin);
}

/**
 * Export a BVH file with Blender.
 * @param bvhPath the BVH file
 * @returns path of the made `.fbx` / `.glb` (cached; made on first use, which takes a few seconds)
 * @throws Error when Blender is missing (with the install line) or the export fails (with Blender's output tail)
 */
export function blenderExport(bvhPath: string, options: BlenderExportOptions): string {
  const opts = {
    format: options.format, frames: options.frames ?? 0, mixamo_names: !!options.mixamoNames,
    with_mesh: Number(options.withMesh ?? 0), scale: options.scale ?? 1, ...(options.zUp ? { z_up: true } : {}),
  };
  const key = createHash('sha256').update(readFileSync(bvhPath)).update(JSON.stringify(opts))
    .update(readFileSync(BLENDER_SCRIPT)).digest('hex').slice(0, 20);
  const out = join(EXPORTER_CACHE, `${key}.${opts.format}`);
  requireBlender();
  if (existsSync(out)) return out;
  mkdirSync(EXPORTER_CACHE, { recursive: true });
  const tmp = `${out}.${process.pid}.tmp.${opts.format}`;
  try {
    execFileSync(blenderBin(), ['-b', '--factory-startup', '--python-exit-code', '1', '--python', BLENDER_SCRIPT, '--',
      JSON.stringify({ ...opts, bvh: resolve(bvhPath), out: tmp })], { encoding: 'utf8', stdio: 'pipe', timeout: 300_000 });
  } catch (e) {
    const err = e as { stdout?: string; stderr?: string; message: string };
    const tail = `${err.stdout ?? ''}\n${err.stderr ?? ''}`.trim().split('\n').slice(-15).join('\n');
    throw new Error(`blender export of ${bvhPath} (${JSON.stringify(opts)}) failed: ${err.message.split('\n')[0]}\n${tail}`);
  }
  if (!existsSync(tmp)) throw new Error(`blender export of ${bvhPath} wrote no file (${JSON.stringify(opts)})`);
  renameSync(tmp, out); // atomic: concurrent tests see the whole file or none
  return out;
}
