/**
 * `tdcn-retarget/fbx`: the FBX motion reader. The only library entry that imports three (an optional peer
 * dependency): `import { readFbxMotion } from 'tdcn-retarget/fbx'` and pass it to `importMotion`.
 */
export { readFbxMotion } from './read.js';
export { FbxError } from './error.js';
export { readFbxHeader, isBinaryFbx, isAsciiFbx, type FbxHeader, type FbxSetting } from './header.js';
