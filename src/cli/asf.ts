/**
 * The CLI's ASF/AMC pair: a source given as two files. The positional SRC may be either half, the other one
 * comes with `--asf SKEL.asf` or `--amc CLIP.amc`; which file is which is decided by content, never by the
 * option's name, so `inspect 01.asf --amc 01_01.amc`, `inspect 01_01.amc --asf 01.asf` and a pair given the
 * wrong way round all read the same. An AMC given alone takes the one .asf in its folder (the CMU layout:
 * `01/01.asf` next to `01/01_01.amc`) and says so; none or several there is an error naming them.
 */
import { readdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { importAsfAmc, sniffFormat, type MappingOverride, type MotionSource, type Units } from '../index.js';

/** The two halves the user named (either may be missing). */
export interface AsfPair { asf?: string; amc?: string }

/** Raised for a pair that cannot be made (printed as one line, exit code 1). */
export class AsfPairError extends Error {}

const kindOf = (bytes: Uint8Array): 'asf' | 'amc' | null => {
  const s = sniffFormat(bytes);
  if (s.format !== 'asf-amc') return null;
  return s.what.startsWith('an ASF') ? 'asf' : 'amc';
};

/**
 * Read an ASF/AMC source.
 * @param path the positional SRC (bytes already read: `bytes`)
 * @param pair `--asf` / `--amc` as given
 * @param read reads a file's bytes (with the CLI's size limit)
 * @param note prints a line to the user (stderr)
 * @returns the source named after the AMC file
 * @throws {AsfPairError} two skeletons, two motions, an ASF without its AMC, an AMC without an ASF in reach
 */
export async function loadAsfAmc(
  path: string, bytes: Uint8Array, pair: AsfPair, read: (p: string) => Uint8Array, note: (line: string) => void,
  units?: Units, map?: MappingOverride,
): Promise<MotionSource> {
  const files = [{ path, bytes }];
  for (const p of [pair.asf, pair.amc]) if (p !== undefined) files.push({ path: p, bytes: read(p) });
  const kinds = files.map((f) => ({ ...f, kind: kindOf(f.bytes) }));
  for (const f of kinds) {
    if (f.kind === null) throw new AsfPairError(`${f.path}: is ${sniffFormat(f.bytes).what}, not an ASF skeleton or AMC motion (--asf/--amc name the other half of an ASF/AMC pair)`);
  }
  const asfs = kinds.filter((f) => f.kind === 'asf'), amcs = kinds.filter((f) => f.kind === 'amc');
  if (asfs.length > 1) throw new AsfPairError(`${asfs.map((f) => f.path).join(' and ')} are both ASF skeletons; give one ASF and one AMC clip`);
  if (amcs.length > 1) throw new AsfPairError(`${amcs.map((f) => f.path).join(' and ')} are both AMC motions; give one AMC clip with its ASF (--asf SKEL.asf)`);
  if (amcs.length === 0) throw new AsfPairError(`${asfs[0].path}: is an ASF skeleton, which holds no motion; give its clip with --amc CLIP.amc`);
  const amc = amcs[0];
  let asf = asfs[0];
  if (!asf) {
    const dir = dirname(amc.path);
    let found: string[] = [];
    try { found = readdirSync(dir).filter((n) => /\.asf$/i.test(n)).sort(); } catch { /* none */ }
    if (found.length !== 1) {
      throw new AsfPairError(`${amc.path}: is an AMC motion, which needs its ASF skeleton: give it with --asf SKEL.asf` +
        (found.length ? ` (its folder has ${found.length}: ${found.join(', ')})` : ''));
    }
    const p = join(dir, found[0]);
    note(`${amc.path}: skeleton ${p} (the one .asf in its folder; --asf to choose another)`);
    asf = { path: p, bytes: read(p), kind: 'asf' };
  }
  return importAsfAmc(asf.bytes, amc.bytes, { fileName: amc.path, asfName: asf.path, units, map });
}
