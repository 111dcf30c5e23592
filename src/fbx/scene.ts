/**
 * three's FBXLoader run headless (Node or a worker, no DOM): the file's scene graph and animation clips.
 * Two things of the loader need a browser and are stood in for while it parses: cameras read
 * `window.innerWidth/innerHeight` (a 1x1 window is lent when there is none), and textures load through an
 * image element (every texture loads as an empty Texture; a motion reader needs no pixels).
 */
import { LoadingManager, Texture, type AnimationClip, type Group } from 'three';
import { FBXLoader } from 'three/examples/jsm/loaders/FBXLoader.js';
import { FbxError } from './error.js';

/** The loader's result. */
export interface FbxScene {
  /** The scene root FBXLoader returns (its matrixWorld includes the loader's Z-up correction). */
  root: Group;
  clips: AnimationClip[];
}

/** A texture loader that makes empty textures (no image element, no fetch). */
const noTextures = {
  path: '',
  setPath(p: string) { this.path = p; return this; },
  load() { return new Texture(); },
};

/**
 * Parse the bytes with FBXLoader.
 * @throws {FbxError} naming the loader's own message when it fails
 */
export function loadFbxScene(bytes: Uint8Array, fileName: string): FbxScene {
  const manager = new LoadingManager();
  manager.addHandler(/./, noTextures as never);
  const loader = new FBXLoader(manager);
  const g = globalThis as Record<string, unknown>;
  const lentWindow = g.window === undefined;
  if (lentWindow) g.window = { innerWidth: 1, innerHeight: 1 };
  try {
    const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) as ArrayBuffer;
    const root = loader.parse(buffer, '');
    return { root, clips: root.animations };
  } catch (e) {
    const msg = (e instanceof Error ? e.message : String(e)).split('\n')[0];
    throw new FbxError(fileName, `could not be read by three's FBXLoader: ${msg}`);
  } finally {
    if (lentWindow) delete g.window;
  }
}
