/**
 * Analytic two-bone inverse kinematics (hip -> knee -> ankle), on world positions and world rotations in
 * float64 scratch arrays, allocation-free.
 *
 * The knee bends in the leg's current plane: the hinge axis is the normal of the plane through hip, knee and
 * ankle as the pose has it, and the caller's hinge reference (cleanFeet: the mean of that normal over the clip,
 * in the thigh's frame) says which side is forward. A knee bent backwards against the reference stays bent
 * backwards; only a (nearly) straight leg, whose plane is undefined, uses the reference axis itself. The knee
 * angle is set from the law of cosines, then the whole leg swings by the minimal rotation that points the
 * hip -> ankle line at the target, so the plane turns no more than the target asks and the knee does not flip
 * to the other side of it.
 */

/** |(x, y[, z[, w]])| without Math.hypot (slow in V8 hot loops). */
const len = (x: number, y: number, z = 0, w = 0): number => Math.sqrt(x * x + y * y + z * z + w * w);

/** Below this |thigh x shin| / (|thigh| |shin|) (about 0.06 degrees) the leg is straight: use the reference axis. */
const STRAIGHT = 1e-3;

/** Scratch state of one leg solve: inputs and outputs, all world space (cm, quaternions w, x, y, z). */
export interface TwoBoneLeg {
  /** Hip, knee, ankle positions `[3]` each (inputs; `knee` and `ankle` are updated to the solution). */
  hip: Float64Array;
  knee: Float64Array;
  ankle: Float64Array;
  /** World rotations of the thigh (hip joint) and the shin (knee joint) `[4]` (updated to the solution). */
  thigh: Float64Array;
  shin: Float64Array;
  /** The hinge reference axis `[3]` (unit, world): a flexed knee's plane normal points along it. */
  hinge: Float64Array;
  /** Output: the solved knee flexion (radians; < 0 = bent backwards against the hinge). */
  flexion: number;
}

/** A leg's scratch arrays. */
export function twoBoneLeg(): TwoBoneLeg {
  return {
    hip: new Float64Array(3), knee: new Float64Array(3), ankle: new Float64Array(3),
    thigh: new Float64Array(4), shin: new Float64Array(4), hinge: new Float64Array(3), flexion: 0,
  };
}

/** q = r * q (both unit quaternions, r given by components). */
function premul(q: Float64Array, rw: number, rx: number, ry: number, rz: number): void {
  const w = q[0], x = q[1], y = q[2], z = q[3];
  q[0] = rw * w - rx * x - ry * y - rz * z;
  q[1] = rw * x + rx * w + ry * z - rz * y;
  q[2] = rw * y - rx * z + ry * w + rz * x;
  q[3] = rw * z + rx * y - ry * x + rz * w;
}

/** Rotate the vector (x, y, z) by the unit quaternion (w, qx, qy, qz) into out[o..o+2]. */
function rotate(out: Float64Array, o: number, w: number, qx: number, qy: number, qz: number, x: number, y: number, z: number): void {
  const tx = 2 * (qy * z - qz * y), ty = 2 * (qz * x - qx * z), tz = 2 * (qx * y - qy * x);
  out[o] = x + w * tx + (qy * tz - qz * ty);
  out[o + 1] = y + w * ty + (qz * tx - qx * tz);
  out[o + 2] = z + w * tz + (qx * ty - qy * tx);
}

const tmp = new Float64Array(3);

/**
 * Place the ankle at `target` (world, cm) by turning the knee in the leg's plane and swinging the thigh.
 * An unreachable target (farther than thigh + shin, or nearer than their difference) leaves the ankle on the
 * hip -> target line at the nearest reachable distance. `leg` is updated in place (knee, ankle, thigh, shin,
 * flexion).
 * @returns the distance (cm) from the solved ankle to the target (0 when reachable)
 */
export function solveTwoBone(leg: TwoBoneLeg, tx: number, ty: number, tz: number): number {
  const { hip, knee, ankle, thigh, shin, hinge } = leg;
  const ux = knee[0] - hip[0], uy = knee[1] - hip[1], uz = knee[2] - hip[2]; // thigh vector
  const sx = ankle[0] - knee[0], sy = ankle[1] - knee[1], sz = ankle[2] - knee[2]; // shin vector
  const l1 = len(ux, uy, uz), l2 = len(sx, sy, sz);
  if (!(l1 > 0 && l2 > 0)) return len(tx - ankle[0], ty - ankle[1], tz - ankle[2]);
  let nx = uy * sz - uz * sy, ny = uz * sx - ux * sz, nz = ux * sy - uy * sx;
  const nn = len(nx, ny, nz);
  const cosB = (ux * sx + uy * sy + uz * sz) / (l1 * l2);
  let beta: number; // current flexion (angle from the thigh's direction to the shin's about the axis)
  if (nn > STRAIGHT * l1 * l2) {
    const sign = nx * hinge[0] + ny * hinge[1] + nz * hinge[2] >= 0 ? 1 : -1; // < 0: hyperextended
    nx *= sign / nn; ny *= sign / nn; nz *= sign / nn;
    beta = sign * Math.atan2(nn / (l1 * l2), cosB);
  } else {
    // Straight leg: the reference axis, made perpendicular to the thigh.
    const d = (hinge[0] * ux + hinge[1] * uy + hinge[2] * uz) / l1;
    nx = hinge[0] - (d * ux) / l1; ny = hinge[1] - (d * uy) / l1; nz = hinge[2] - (d * uz) / l1;
    const m = len(nx, ny, nz) || 1;
    nx /= m; ny /= m; nz /= m;
    beta = 0;
  }
  const dx = tx - hip[0], dy = ty - hip[1], dz = tz - hip[2];
  const dist = len(dx, dy, dz);
  const reach = Math.min(l1 + l2, Math.max(Math.abs(l1 - l2), dist));
  const c = Math.max(-1, Math.min(1, (reach * reach - l1 * l1 - l2 * l2) / (2 * l1 * l2)));
  // The knee stays on the side of the plane it is on: a knee bent backwards (beta < 0, as noisy captures and
  // some rigs have it) bends further backwards rather than flipping through the straight leg.
  const want = beta < 0 ? -Math.acos(c) : Math.acos(c);
  leg.flexion = want;
  // 1. Knee: rotate the shin about the axis by (want - beta).
  const h = (want - beta) / 2, sh = Math.sin(h);
  const kw = Math.cos(h), kx = nx * sh, ky = ny * sh, kz = nz * sh;
  rotate(tmp, 0, kw, kx, ky, kz, sx, sy, sz);
  premul(shin, kw, kx, ky, kz);
  let ax = ux + tmp[0], ay = uy + tmp[1], az = uz + tmp[2]; // hip -> new ankle
  // 2. Thigh: the minimal rotation taking hip -> ankle onto hip -> target.
  const la = len(ax, ay, az);
  if (dist > 1e-9 && la > 1e-9) {
    const ex = ax / la, ey = ay / la, ez = az / la, fx = dx / dist, fy = dy / dist, fz = dz / dist;
    const dot = ex * fx + ey * fy + ez * fz;
    let qw = 1 + dot, qx = ey * fz - ez * fy, qy = ez * fx - ex * fz, qz = ex * fy - ey * fx;
    if (qw < 1e-9) { qw = 0; qx = nx; qy = ny; qz = nz; } // opposite: half a turn about the hinge
    const qn = len(qw, qx, qy, qz);
    qw /= qn; qx /= qn; qy /= qn; qz /= qn;
    premul(thigh, qw, qx, qy, qz);
    premul(shin, qw, qx, qy, qz);
    rotate(tmp, 0, qw, qx, qy, qz, ux, uy, uz);
    knee[0] = hip[0] + tmp[0]; knee[1] = hip[1] + tmp[1]; knee[2] = hip[2] + tmp[2];
    rotate(tmp, 0, qw, qx, qy, qz, ax, ay, az);
    ax = tmp[0]; ay = tmp[1]; az = tmp[2];
  }
  ankle[0] = hip[0] + ax; ankle[1] = hip[1] + ay; ankle[2] = hip[2] + az;
  return len(tx - ankle[0], ty - ankle[1], tz - ankle[2]);
}
