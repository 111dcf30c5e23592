/**
 * The learned retargeter: bundle loading, feature building, sessions with provider fallback, windowed
 * inference and `createRetargeter`. See docs/ARCHITECTURE.md ("Network features", "model.json").
 */
export {
  BundleError, loadBundle, validateMeta, isNode,
  type BundleSource, type FeatureBlock, type ModelBundle, type ModelMeta, type TrainingDataEntry,
} from './bundle.js';
export {
  FEATURE_JOINTS, INPUT_CHANNELS, OUTPUT_CHANNELS, buildInputFeatures, decodeOutput, normaliseFeatures,
  type InputFeatures,
} from './features.js';
export {
  BackendError, configureOrt, createSession, defaultNumThreads, loadOrt, webGpuAvailability,
  type Backend, type BackendAttempt, type ModelSession, type RunOutput, type SessionOptions,
} from './session.js';
export { DEFAULT_WINDOW_SIZE, abortError, runWindowed, type WindowedOptions } from './infer.js';
export {
  createRetargeter, MAX_MODEL_FRAMES,
  type RetargetOptions, type RetargetResult, type Retargeter, type RetargeterOptions,
} from './retargeter.js';
