/**
 * three's FBXLoader run headless (Node or a worker, no DOM): the file's scene graph and animation clips.
 * Two things of the loader need a browser and are stood in for while it parses: cameras read
 * `window.innerWidth/innerHeight` (a 1x1 window is lent when there is none), and textures load through an
 * image element (every texture loads as an empty Texture; a motion reader needs no pixels).
 *
 * Axes: the loader rotates a Z-up file's scene root, but when that root is the file's only Null it
 * overwrites the Null's own rotation (a Blender armature exported Z-up). So the loader is given the file
 * with UpAxis set to 1 (no correction of its own) and the scene is put under a Group holding the full axis
 * conversion of settings.ts instead.
 */
import { Group, LoadingManager, Texture, type AnimationClip, type Matrix4 } from 'three';
import { FBXLoader } from 'three/examples/jsm/loaders/FBXLoader.js';
import { FbxError } from './error.js';
import { withIntSetting, type FbxHeader } from './header.js';

/** The loader's result. */
export interface FbxScene {
  /** A Group holding the axis conversion (its matrix) with the loader's scene root as its only child. */
  root: Group;
  /** The axis conversion (file axes -> Y up), the matrix of `root`. */
  axes: Matrix4;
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
export function loadFbxScene(bytes: Uint8Array, header: FbxHeader, axes: Matrix4, fileName: string): FbxScene {
  const manager = new LoadingManager();
  manager.addHandler(/./, noTextures as never);
  const loader = new FBXLoader(manager);
  const g = globalThis as Record<string, unknown>;
  const lentWindow = g.window === undefined;
  if (lentWindow) g.window = { innerWidth: 1, innerHeight: 1 };
  try {
    const yUp = withIntSetting(bytes, header, 'UpAxis', 1);
    const buffer = (yUp === bytes ? bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) : yUp.buffer) as ArrayBuffer;
    const scene = loader.parse(buffer, '');
    const root = new Group();
    root.matrixAutoUpdate = false;
    root.matrix.copy(axes);
    root.add(scene);
    return { root, axes, clips: scene.animations };
  } catch (e) {
    const msg = (e instanceof Error ? e.message : String(e)).split('\n')[0].replace(/^THREE\.FBXLoader:\s*/, '')
      .replace(/[^\x20-\x7e]/g, '?').slice(0, 200);
    throw new FbxError(fileName, `could not be read by three's FBXLoader: ${msg}`, e);
  } finally {
    if (lentWindow) delete g.window;
  }
}
