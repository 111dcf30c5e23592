/**
 * Best-fit rotation between two sets of directions (Horn's quaternion method).
 */
import type { Quat, Vec3 } from './quat.js';
import { qfromUnitVectors, qnormalize } from './quat.js';

/**
 * Eigen-decomposition of a symmetric 4x4 matrix (cyclic Jacobi; row-major input, not modified).
 * Returns the eigenvalues and the eigenvectors as the columns of the row-major `vectors`.
 */
function eigenSymmetric4(a: number[]): { values: number[]; vectors: number[] } {
  const A = a.slice();
  const V = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
  for (let sweep = 0; sweep < 50; sweep++) {
    let off = 0;
    for (let p = 0; p < 4; p++) for (let q = p + 1; q < 4; q++) off += A[p * 4 + q] ** 2;
    if (off < 1e-22) break;
    for (let p = 0; p < 4; p++) {
      for (let q = p + 1; q < 4; q++) {
        const apq = A[p * 4 + q];
        if (Math.abs(apq) < 1e-300) continue;
        const theta = (A[q * 4 + q] - A[p * 4 + p]) / (2 * apq);
        const t = Math.sign(theta || 1) / (Math.abs(theta) + Math.sqrt(theta * theta + 1));
        const c = 1 / Math.sqrt(t * t + 1), s = t * c;
        for (let k = 0; k < 4; k++) {
          const akp = A[k * 4 + p], akq = A[k * 4 + q];
          A[k * 4 + p] = c * akp - s * akq;
          A[k * 4 + q] = s * akp + c * akq;
        }
        for (let k = 0; k < 4; k++) {
          const apk = A[p * 4 + k], aqk = A[q * 4 + k];
          A[p * 4 + k] = c * apk - s * aqk;
          A[q * 4 + k] = s * apk + c * aqk;
        }
        for (let k = 0; k < 4; k++) {
          const vkp = V[k * 4 + p], vkq = V[k * 4 + q];
          V[k * 4 + p] = c * vkp - s * vkq;
          V[k * 4 + q] = s * vkp + c * vkq;
        }
      }
    }
  }
  return { values: [A[0], A[5], A[10], A[15]], vectors: V };
}

/**
 * Relative width of the top eigenvalue's cluster: eigenvalues of Horn's matrix lie in [-W, W] (W = the sum of
 * the weights, the vectors being unit), and Jacobi leaves errors near 1e-11 W, so eigenvalues closer than
 * this to the largest are taken as equal (the best fit is then not unique).
 */
const TIE_TOLERANCE = 1e-7;

/**
 * The unit quaternion of the top eigenspace nearest the identity: the projection of (1, 0, 0, 0) onto the span
 * of the eigenvectors whose eigenvalue ties with the largest (or, when the identity is orthogonal to it, of
 * the next basis quaternion). With a unique top eigenvalue this is its eigenvector; with ties it is the
 * smallest rotation among the equally good fits, whatever rounding noise decided the Jacobi order.
 */
function topEigenspaceNearestIdentity(values: number[], V: number[], scale: number): number[] {
  const top = Math.max(...values);
  const tied = [0, 1, 2, 3].filter((i) => values[i] >= top - TIE_TOLERANCE * scale);
  for (let basis = 0; basis < 4; basis++) {
    const q = [0, 0, 0, 0];
    for (const i of tied) {
      const c = V[basis * 4 + i]; // <e_basis, v_i>
      for (let k = 0; k < 4; k++) q[k] += c * V[k * 4 + i];
    }
    if (Math.hypot(q[0], q[1], q[2], q[3]) > 0.1) return q;
  }
  // Unreachable: the projections of the four basis vectors onto a non-empty subspace cannot all be short.
  const i = tied[0];
  return [V[i], V[4 + i], V[8 + i], V[12 + i]];
}

/**
 * Rotation R minimising sum_i w_i |R from_i - to_i|^2 for unit vectors. With one pair it is the minimal
 * rotation between them; with none, the identity. Where several rotations fit equally well (all `from`
 * directions on one line, e.g. two opposite hips), the one nearest the identity is returned, so the answer
 * depends only on the directions, never on rounding noise.
 */
export function bestFitRotation(from: Vec3[], to: Vec3[], weights?: number[]): Quat {
  if (from.length === 0) return [1, 0, 0, 0];
  if (from.length === 1) return qfromUnitVectors(from[0], to[0]);
  // S[a][b] = sum w * from_a * to_b
  const S = [0, 0, 0, 0, 0, 0, 0, 0, 0];
  from.forEach((f, i) => {
    const w = weights?.[i] ?? 1;
    for (let a = 0; a < 3; a++) for (let b = 0; b < 3; b++) S[a * 3 + b] += w * f[a] * to[i][b];
  });
  const [xx, xy, xz, yx, yy, yz, zx, zy, zz] = S;
  const N = [
    xx + yy + zz, yz - zy, zx - xz, xy - yx,
    yz - zy, xx - yy - zz, xy + yx, zx + xz,
    zx - xz, xy + yx, -xx + yy - zz, yz + zy,
    xy - yx, zx + xz, yz + zy, -xx - yy + zz,
  ];
  const { values, vectors } = eigenSymmetric4(N);
  const total = from.reduce((acc, _, i) => acc + Math.abs(weights?.[i] ?? 1), 0);
  const q = topEigenspaceNearestIdentity(values, vectors, total);
  const r = qnormalize([q[0], q[1], q[2], q[3]]);
  return r[0] < 0 ? [-r[0], -r[1], -r[2], -r[3]] : r;
}
