/**
 * The npm package as users get it: `npm run build` emits ESM with declarations, `import ... from
 * 'tdcn-retarget'` works from plain Node 20, and the `bin` CLI runs from dist/. And `npm pack` on a tree
 * without dist/ builds it first (the `prepack` script); the tarball installs into an empty folder, where
 * `npx tdcn-retarget presets` runs and a Node script retargets a clip with the packaged default model.
 */
import { describe, expect, it, beforeAll } from 'vitest';
import { execFileSync, spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { dataFile } from './helpers/data.js';

const ROOT = join(import.meta.dirname, '..');

describe('the built package', () => {
  beforeAll(() => {
    execFileSync('npm', ['run', 'build', '--silent'], { cwd: ROOT, stdio: 'pipe' });
  });

  it('emits ESM and type declarations for the public entry', () => {
    for (const f of ['dist/index.js', 'dist/index.d.ts', 'dist/cli/main.js', 'dist/contract.js', 'contract/canonical.json', 'contract/protocol.json']) {
      expect(existsSync(join(ROOT, f)), f).toBe(true);
    }
  });

  it("imports as 'tdcn-retarget' from plain Node and reads a real file", () => {
    const script = `import { readFileSync } from 'node:fs';
      import { importBvh, height, TARGET_PRESETS } from 'tdcn-retarget';
      const imp = importBvh(readFileSync(${JSON.stringify(dataFile('01_01.bvh'))}, 'utf8'));
      console.log(JSON.stringify({ frames: imp.clip.frameCount, h: height(imp.clip.skeleton), presets: TARGET_PRESETS.length }));`;
    const out = execFileSync(process.execPath, ['--input-type=module', '-e', script], { cwd: ROOT, encoding: 'utf8' });
    const j = JSON.parse(out);
    expect(j.frames).toBe(2752);
    expect(j.h).toBeGreaterThan(100);
    expect(j.presets).toBeGreaterThanOrEqual(8);
  });

  it('runs the CLI from dist', () => {
    const r = spawnSync(process.execPath, [join(ROOT, 'dist/cli/main.js'), 'inspect', dataFile('test3.bvh'), '--json'], { encoding: 'utf8' });
    expect(r.status, r.stderr).toBe(0);
    expect(JSON.parse(r.stdout).units).toBe('m');
  });

  it('npm pack builds dist first; the tarball installs offline into an empty folder and works there', () => {
    rmSync(join(ROOT, 'dist'), { recursive: true, force: true }); // as in a fresh clone
    const dir = mkdtempSync(join(tmpdir(), 'tdcn-pack-'));
    execFileSync('npm', ['pack', '--pack-destination', dir, '--silent'], { cwd: ROOT, stdio: 'pipe' });
    expect(existsSync(join(ROOT, 'dist/index.js'))).toBe(true);
    const tgz = readdirSync(dir).find((f) => f.endsWith('.tgz'))!;
    const listing = execFileSync('tar', ['tzf', join(dir, tgz)], { encoding: 'utf8' }).split('\n');
    for (const f of ['package/dist/index.js', 'package/dist/index.d.ts', 'package/dist/cli/main.js', 'package/public/models/default/model.onnx']) {
      expect(listing, f).toContain(f);
    }
    expect(listing.some((f) => f.startsWith('package/src/') || f.startsWith('package/tests/'))).toBe(false);
    // An empty project that depends on the tarball. Offline, the package's dependencies (onnxruntime-web,
    // meshoptimizer) are taken from this checkout's node_modules by file: links: nothing is fetched (npm ci
    // caches tarballs but not the registry metadata an offline install of a version range needs).
    const app = join(dir, 'app');
    execFileSync('mkdir', [app]);
    writeFileSync(join(app, 'package.json'), JSON.stringify({
      name: 'app', version: '1.0.0', private: true, type: 'module',
      dependencies: { 'tdcn-retarget': `file:../${tgz}`, 'onnxruntime-web': `file:${join(ROOT, 'node_modules/onnxruntime-web')}`,
        meshoptimizer: `file:${join(ROOT, 'node_modules/meshoptimizer')}` },
    }));
    execFileSync('npm', ['install', '--offline', '--ignore-scripts', '--no-audit', '--no-fund', '--silent'], { cwd: app, stdio: 'pipe' });
    const presets = execFileSync('npx', ['--offline', 'tdcn-retarget', 'presets'], { cwd: app, encoding: 'utf8' });
    expect(presets).toMatch(/^cmu\s+H=139\.\d cm/m);
    expect(presets.trim().split('\n').length).toBeGreaterThanOrEqual(8);
    const sample = join(ROOT, 'public/samples/cmu_01_01_jumps.bvh');
    writeFileSync(join(app, 'retarget.mjs'), `import { readFileSync } from 'node:fs';
      import { importBvh, presetRig, loadBundle, createRetargeter, exportBvh, parseBvh } from 'tdcn-retarget';
      const src = importBvh(readFileSync(${JSON.stringify(sample)}, 'utf8'), { fileName: 'jumps.bvh' });
      const rig = presetRig('child');
      const r = await createRetargeter(await loadBundle('node_modules/tdcn-retarget/public/models/default'), { executionProviders: ['wasm'] });
      const { motion, backend } = await r.retarget(src.clip, rig.skeleton);
      const out = parseBvh(exportBvh(motion, rig));
      console.log(JSON.stringify({ backend, frames: out.frameCount, finite: out.values.every(Number.isFinite) }));`);
    const out = JSON.parse(execFileSync(process.execPath, ['retarget.mjs'], { cwd: app, encoding: 'utf8' }));
    expect(out).toEqual({ backend: 'wasm', frames: 600, finite: true });
  });
});
