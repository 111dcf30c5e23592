/**
 * The npm package as users get it: `npm run build` emits ESM with declarations, `import ... from
 * 'tdcn-retarget'` works from plain Node 20, and the `bin` CLI runs from dist/.
 */
import { describe, expect, it, beforeAll } from 'vitest';
import { execFileSync, spawnSync } from 'node:child_process';
import { existsSync } from 'node:fs';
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
});
