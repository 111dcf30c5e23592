/**
 * A self-referenced graph is run on WASM even when WebGPU is asked for (src/model/retargeter.ts; docs/ARCHITECTURE.md,
 * "Self reference"), and the reason comes first in the retargeter's fallbacks; a plain graph keeps the list it had.
 */
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { createRetargeter, loadBundle } from '../src/index.js';

const DEFAULT = join(import.meta.dirname, '..', 'public', 'models', 'default');
const TINY = join(import.meta.dirname, 'fixtures', 'tiny-model');

describe('backends of a self-referenced graph', () => {
  it('WebGPU and WASM asked: WASM runs it and the first fallback says why', async () => {
    const bundle = await loadBundle(DEFAULT);
    expect(bundle.meta.selfReference).toBe(true);
    const r = await createRetargeter(bundle, { executionProviders: ['webgpu', 'wasm'] });
    expect(r.backend).toBe('wasm');
    expect(r.fallbacks[0]).toEqual({ provider: 'webgpu', reason: expect.stringMatching(/^not used for a self-referenced graph/) });
    await r.dispose();
  }, 60_000);

  it('a plain graph is not affected', async () => {
    const bundle = await loadBundle(TINY);
    expect(bundle.meta.selfReference).toBe(false);
    const r = await createRetargeter(bundle, { executionProviders: ['webgpu', 'wasm'] });
    expect(r.fallbacks.some((f) => /self-referenced/.test(f.reason))).toBe(false);
    await r.dispose();
  }, 60_000);
});
