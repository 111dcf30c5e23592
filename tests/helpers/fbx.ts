/**
 * A small skinned humanoid as an ASCII FBX 7.4 file, written from scratch for the page's FBX path (no FBX
 * file ships with any package the project uses). The same 22-bone skeleton as makeHumanoidGlb, in
 * centimetres (FBX's unit), Y up, identity bone orientations, Mixamo names with the `mixamorig:` prefix, and
 * one box per bone weighted fully to it (a Skin deformer with one Cluster per bone; TransformLink = the
 * bone's bind matrix, Transform = the mesh's, both as FBX writes them). three's FBXLoader reads it.
 */
import { CANON, PARENT, restOffsets } from './characters.js';

const arr = (name: string, values: number[], indent: string) =>
  `${indent}${name}: *${values.length} {\n${indent}\ta: ${values.map((v) => +v.toFixed(6)).join(',')}\n${indent}}`;

/** The FBX text. */
export function makeHumanoidFbx(): string {
  const offsets = restOffsets(false).map((o) => o.map((v) => v * 100)); // metres -> cm
  const world: number[][] = [];
  offsets.forEach((o, j) => { const p = PARENT[j] >= 0 ? world[PARENT[j]] : [0, 0, 0]; world.push([p[0] + o[0], p[1] + o[1], p[2] + o[2]]); });
  const vertices: number[] = [], polygons: number[] = [];
  const cube = [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]];
  const faces = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3]];
  world.forEach((w) => {
    const base = vertices.length / 3;
    for (const c of cube) vertices.push(w[0] + c[0] * 3, w[1] + c[1] * 3, w[2] + c[2] * 3);
    for (const f of faces) polygons.push(base + f[0], base + f[1], base + f[2], -(base + f[3]) - 1);
  });
  const identity = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  const L: string[] = [
    '; FBX 7.4.0 project file', '; written by tdcn-retarget tests (tests/helpers/fbx.ts)',
    'FBXHeaderExtension:  {', '\tFBXHeaderVersion: 1003', '\tFBXVersion: 7400', '\tCreator: "tdcn-retarget tests"', '}',
    'GlobalSettings:  {', '\tVersion: 1000', '\tProperties70:  {',
    '\t\tP: "UpAxis", "int", "Integer", "",1', '\t\tP: "UpAxisSign", "int", "Integer", "",1',
    '\t\tP: "FrontAxis", "int", "Integer", "",2', '\t\tP: "FrontAxisSign", "int", "Integer", "",1',
    '\t\tP: "CoordAxis", "int", "Integer", "",0', '\t\tP: "CoordAxisSign", "int", "Integer", "",1',
    '\t\tP: "UnitScaleFactor", "double", "Number", "",1', '\t}', '}',
    'Objects:  {',
    '\tGeometry: 100, "Geometry::Body", "Mesh" {', arr('Vertices', vertices, '\t\t'), arr('PolygonVertexIndex', polygons, '\t\t'),
    '\t\tGeometryVersion: 124', '\t}',
    '\tModel: 200, "Model::Body", "Mesh" {', '\t\tVersion: 232', '\t\tProperties70:  {', '\t\t}', '\t\tShading: T', '\t\tCulling: "CullingOff"', '\t}',
  ];
  CANON.forEach((n, j) => {
    const o = offsets[j];
    L.push(`\tModel: ${1000 + j}, "Model::mixamorig:${n}", "LimbNode" {`, '\t\tVersion: 232', '\t\tProperties70:  {',
      `\t\t\tP: "Lcl Translation", "Lcl Translation", "", "A",${o.map((v) => +v.toFixed(6)).join(',')}`, '\t\t}', '\t\tShading: Y', '\t\tCulling: "CullingOff"', '\t}');
  });
  L.push('\tDeformer: 400, "Deformer::", "Skin" {', '\t\tVersion: 101', '\t\tLink_DeformAcuracy: 50', '\t}');
  CANON.forEach((_, j) => {
    const w = world[j];
    const link = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, w[0], w[1], w[2], 1];
    L.push(`\tDeformer: ${500 + j}, "SubDeformer::", "Cluster" {`, '\t\tVersion: 100', '\t\tUserData: "", ""',
      arr('Indexes', Array.from({ length: 8 }, (_, k) => j * 8 + k), '\t\t'), arr('Weights', new Array(8).fill(1), '\t\t'),
      arr('Transform', identity, '\t\t'), arr('TransformLink', link, '\t\t'), '\t}');
  });
  L.push('}', 'Connections:  {', '\tC: "OO",200,0', '\tC: "OO",100,200', '\tC: "OO",400,100');
  CANON.forEach((_, j) => {
    L.push(`\tC: "OO",${1000 + j},${PARENT[j] >= 0 ? 1000 + PARENT[j] : 0}`, `\tC: "OO",${500 + j},400`, `\tC: "OO",${1000 + j},${500 + j}`);
  });
  L.push('}', '');
  return L.join('\n');
}
