/**
 * One worker thread of `tdcn-retarget batch`: it loads the target and the model once, then retargets the files
 * the main thread sends, one message each, and answers with what it did (never throws: a bad file is a reply).
 */
import { parentPort, workerData } from 'node:worker_threads';
import { createRetargeter, loadBundle, retargetMotion, addAnimationToGltf, exportBvh, writeVrma, type NetworkRetargeter } from '../index.js';
import { canonicalClipJson, load, named, targetRig, writeAtomic } from './files.js';
import type { BatchJob, BatchReply, BatchSetup } from './batch.js';

const setup = workerData as BatchSetup;

/** The canonical clip file of each file (`canonical --out-dir`, used by `python -m training prepare`). */
function canonicalJobs(): (job: BatchJob) => Promise<BatchReply> {
  return async (job) => {
    const t0 = performance.now();
    try {
      const src = await load(job.source, setup.units);
      writeAtomic(job.out, canonicalClipJson(job.source, src));
      return { id: job.id, ok: true, frames: src.clip.frameCount, ms: performance.now() - t0, warnings: src.warnings };
    } catch (e) {
      const err = named(job.source, e);
      return { id: job.id, ok: false, error: err instanceof Error ? err.message.split('\n')[0] : String(err), ms: performance.now() - t0 };
    }
  };
}

async function start(): Promise<(job: BatchJob) => Promise<BatchReply>> {
  if (setup.mode === 'canonical') return canonicalJobs();
  const target = await targetRig(setup.target, setup.targetUnits, setup.targetMap);
  let retargeter: NetworkRetargeter | undefined;
  if (setup.method === 'tdcn') {
    const bundle = await loadBundle(setup.modelDir).catch((e) => { throw named(setup.modelDir, e); });
    retargeter = await createRetargeter(bundle, { executionProviders: ['wasm'], numThreads: 1 }).catch((e) => { throw named(setup.modelDir, e); });
  }
  return async (job) => {
    const t0 = performance.now();
    try {
      const src = await load(job.source);
      const { motion } = await retargetMotion(src, target.rig, { method: setup.method, retargeter, cleanFeet: setup.cleanFeet, window: setup.window });
      const name = job.source.split(/[\\/]/).pop()!.replace(/\.[^.]+$/, '');
      const data = setup.format === 'glb'
        ? addAnimationToGltf(target.character!.bytes, motion, target.rig, { resources: target.character!.resources, name })
        : setup.format === 'vrma' ? writeVrma(motion, target.rig, { name, fileName: job.out }) : exportBvh(motion, target.rig);
      writeAtomic(job.out, data);
      return { id: job.id, ok: true, frames: motion.frameCount, ms: performance.now() - t0, warnings: src.warnings };
    } catch (e) {
      const err = named(job.source, e);
      return { id: job.id, ok: false, error: err instanceof Error ? err.message.split('\n')[0] : String(err), ms: performance.now() - t0 };
    }
  };
}

const port = parentPort!;
start().then(
  (run) => {
    port.on('message', (job: BatchJob) => { void run(job).then((r) => port.postMessage(r)); });
    port.postMessage({ ready: true });
  },
  (e) => port.postMessage({ fatal: e instanceof Error ? e.message.split('\n')[0] : String(e) }),
);
