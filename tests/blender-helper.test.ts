/** The Blender fixture helper (tests/helpers/blender.ts): its GLB output and its failure without Blender. */
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { blenderExport, requireBlender } from './helpers/blender.js';
import { dataFile } from './helpers/data.js';

describe('blenderExport', () => {
  it('makes a GLB with a skin and one animation (cached: the same path twice)', () => {
    const path = blenderExport(dataFile('test.bvh'), { format: 'glb', frames: 30, scale: 0.01, withMesh: true });
    expect(blenderExport(dataFile('test.bvh'), { format: 'glb', frames: 30, scale: 0.01, withMesh: true })).toBe(path);
    const b = readFileSync(path);
    expect(b.subarray(0, 4).toString('latin1')).toBe('glTF');
    const jsonLength = b.readUInt32LE(12);
    const json = JSON.parse(b.subarray(20, 20 + jsonLength).toString('utf8'));
    expect(json.skins).toHaveLength(1);
    expect(json.animations).toHaveLength(1);
    expect(json.nodes.map((n: { name: string }) => n.name)).toContain('Hips');
  }, 120_000);

  it('fails with the install line when Blender is missing', () => {
    expect(() => requireBlender('/nonexistent/blender')).toThrow(
      'blender (/nonexistent/blender) is missing or does not run: install it with `apt-get install -y blender python3-numpy`');
  });
});
