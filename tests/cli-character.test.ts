/**
 * The command line with a character target: `inspect character.glb`, `retarget SRC.bvh --target character.glb
 * -o out.glb` (and `-o out.bvh`), a .gltf with separate files, a VRM, and bad character files.
 */
import { describe, expect, it } from 'vitest';
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { parseBvh, readGltf, rigFromGltf } from '../src/index.js';
import { dataFile } from './helpers/data.js';
import { AVATAR_DIR, avatarFiles, loadGlb, makeHumanoidGlb } from './helpers/characters.js';

const ROOT = join(import.meta.dirname, '..');
function cli(...args: string[]) {
  const r = spawnSync(process.execPath, ['--import', 'tsx', join(ROOT, 'src/cli/main.ts'), ...args], { encoding: 'utf8', cwd: ROOT, maxBuffer: 1 << 30 });
  return { code: r.status, stdout: r.stdout, stderr: r.stderr };
}

describe('tdcn-retarget with a character target', () => {
  const dir = mkdtempSync(join(tmpdir(), 'tdcn-char-'));
  const source = dataFile('test.bvh');
  const { frameCount: frames, frameTime } = parseBvh(readFileSync(source, 'utf8'));

  it('retarget -o out.glb writes the character with one animation of the source length; -o out.bvh its skeleton', async () => {
    const avatar = avatarFiles()[0];
    const target = avatar ? join(AVATAR_DIR, avatar) : join(dir, 'made.glb');
    if (!avatar) writeFileSync(target, await makeHumanoidGlb({ prefix: 'mixamorig:' }));
    const glbOut = join(dir, 'out.glb');
    const r = cli('retarget', source, '--target', target, '-o', glbOut, '--method', 'copy');
    expect(r.stderr).toMatch(/wrote .*out\.glb \(\d+ frames, copy/);
    expect(r.code).toBe(0);
    const out = new Uint8Array(readFileSync(glbOut));
    const doc = readGltf(out);
    expect(doc.json.animations).toHaveLength(1);
    expect(doc.json.animations![0].name).toBe('test');
    const time = doc.json.accessors![doc.json.animations![0].samplers[0].input];
    expect(time.count).toBe(frames);
    const { gltf, warnings } = await loadGlb(out);
    expect(warnings).toEqual([]);
    expect(gltf.animations[0].duration).toBeCloseTo((frames - 1) * frameTime, 3);

    const bvhOut = join(dir, 'out.bvh');
    expect(cli('retarget', source, '--target', target, '-o', bvhOut, '--method', 'copy', '-q').code).toBe(0);
    const bvh = parseBvh(readFileSync(bvhOut, 'utf8'));
    const rig = await rigFromGltf(new Uint8Array(readFileSync(target)));
    expect(bvh.joints.map((j) => j.name)).toEqual(rig.fileSkeleton.names);
    expect(bvh.frameCount).toBe(frames);
  });

  it('inspect character.glb prints the mapping report (text and --json); a VRM says its bone map mapped it', async () => {
    const vrm = join(dir, 'made.vrm');
    writeFileSync(vrm, await makeHumanoidGlb({ naming: 'vrm', vrm: 0 }));
    const text = cli('inspect', vrm);
    expect(text.code).toBe(0);
    expect(text.stdout).toMatch(/made\.vrm: character, 24 skeleton joints, mapped from the VRM 0\.x humanoid bone map/);
    expect(text.stdout).toMatch(/LeftForeArm +<- J_Bip_L_LowerArm/);
    const j = JSON.parse(cli('inspect', vrm, '--json').stdout);
    expect(j.kind).toBe('character');
    expect(j.virtual).toEqual([]);
    expect(j.mapping.Spine2).toBe('J_Bip_C_UpperChest');
    expect(j.heightCm).toBeGreaterThan(100);
  });

  it('a .gltf reads its separate buffer file from its folder', async () => {
    const doc = readGltf(await makeHumanoidGlb({}));
    const json = structuredClone(doc.json);
    json.buffers = [{ byteLength: json.buffers![0].byteLength, uri: 'body.bin' }];
    writeFileSync(join(dir, 'body.bin'), doc.buffers[0]!.subarray(0, json.buffers[0].byteLength));
    writeFileSync(join(dir, 'made.gltf'), JSON.stringify(json));
    const r = cli('retarget', source, '--target', join(dir, 'made.gltf'), '-o', join(dir, 'made-out.glb'), '--method', 'copy', '-q');
    expect(r.stderr).toBe('');
    expect(r.code).toBe(0);
    expect(readGltf(new Uint8Array(readFileSync(join(dir, 'made-out.glb')))).json.buffers![0].uri).toBeUndefined();
  });

  it('bad character files: one line naming the file, exit 1; -o .glb with a BVH target is a usage error', () => {
    writeFileSync(join(dir, 'broken.glb'), Buffer.from('glTF\x02\x00\x00\x00\xff\xff\x00\x00', 'latin1'));
    const r = cli('inspect', join(dir, 'broken.glb'));
    expect(r.code).toBe(1);
    expect(r.stderr.trim().split('\n')).toHaveLength(1);
    expect(r.stderr).toMatch(/broken\.glb: truncated GLB/);
    const p = cli('retarget', source, '--target', 'child', '-o', join(dir, 'x.glb'), '--method', 'copy');
    expect(p.code).toBe(2);
    expect(p.stderr).toMatch(/-o OUT\.glb needs a character target/);
  });
});
