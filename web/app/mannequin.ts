/**
 * A mannequin for a skeleton: one capsule per bone, a sphere per joint, a head and hands, in one colour.
 * Built once per skeleton (bone lengths fixed), posed per frame from world joint positions in cm.
 *
 * ```ts
 * const m = new Mannequin(skeleton, { color: 0x5b9dff });
 * stage.world.add(m.object);
 * m.pose(positions, frame, offsetX);   // positions [F, J, 3] from forwardKinematics
 * m.dispose();
 * ```
 */
import * as THREE from 'three/webgpu';

export interface MannequinSkeleton {
  names: string[];
  parents: ArrayLike<number>;
  /** `[J, 3]` rest offsets in cm. */
  offsets: ArrayLike<number>;
}

export interface MannequinOptions {
  /** Body colour. */
  color: number;
  /** Joint sphere colour (default: the body colour, darkened). */
  jointColor?: number;
  /** Opacity below 1 makes a ghost: transparent, no depth writes, no shadows (default 1). */
  opacity?: number;
  /** Multiplies every radius (default 1). */
  thickness?: number;
}

/** The same value for the `Left` and the `Right` joint of each name. */
const bothSides = (bySide: Record<string, number>): Record<string, number> =>
  Object.fromEntries(Object.entries(bySide).flatMap(([name, v]) => [[`Left${name}`, v], [`Right${name}`, v]]));

/** Bone radius per canonical joint name, as a fraction of the leg length. */
const BONE_RADIUS: Record<string, number> = {
  Spine: 0.1, Spine1: 0.105, Spine2: 0.11, Neck: 0.045, Head: 0.05,
  ...bothSides({ UpLeg: 0.07, Leg: 0.065, Foot: 0.05, ToeBase: 0.04, Shoulder: 0.05, Arm: 0.05, ForeArm: 0.042, Hand: 0.035 }),
};
const DEFAULT_RADIUS = 0.045;
const HEAD_RADIUS = 0.13;
const HAND_RADIUS = 0.055;

interface Bone { joint: number; parent: number; mesh: THREE.Mesh }

const UP = new THREE.Vector3(0, 1, 0);
const tmpA = new THREE.Vector3();
const tmpB = new THREE.Vector3();
const tmpDir = new THREE.Vector3();

export class Mannequin {
  /** Add this to the scene (under a cm -> m group). */
  readonly object = new THREE.Group();
  readonly jointCount: number;
  private readonly bones: Bone[] = [];
  private readonly joints: THREE.Mesh[] = [];
  private readonly head: { mesh: THREE.Mesh; joint: number; parent: number; radius: number } | null = null;
  private readonly geometries: THREE.BufferGeometry[] = [];
  private readonly materials: THREE.Material[] = [];

  constructor(skeleton: MannequinSkeleton, options: MannequinOptions) {
    const { names, parents, offsets } = skeleton;
    const J = names.length;
    this.jointCount = J;
    const opacity = options.opacity ?? 1;
    const ghost = opacity < 1;
    const thickness = options.thickness ?? 1;
    const unit = legLength(skeleton) * thickness;

    const makeMaterial = (color: number, roughness: number): THREE.MeshStandardMaterial => {
      const m = new THREE.MeshStandardMaterial({ color, roughness, metalness: 0.05 });
      if (ghost) { m.transparent = true; m.opacity = opacity; m.depthWrite = false; }
      this.materials.push(m);
      return m;
    };
    const body = makeMaterial(options.color, 0.55);
    const jointColor = options.jointColor ?? new THREE.Color(options.color).multiplyScalar(0.6).getHex();
    const jointMat = makeMaterial(jointColor, 0.4);
    const sphere = new THREE.SphereGeometry(1, 20, 14);
    this.geometries.push(sphere);

    const radiusOf = (j: number): number => (BONE_RADIUS[names[j]] ?? DEFAULT_RADIUS) * unit;
    for (let j = 1; j < J; j++) {
      const p = parents[j];
      if (p < 0) continue;
      const len = Math.hypot(offsets[j * 3], offsets[j * 3 + 1], offsets[j * 3 + 2]);
      if (len < 1e-3) continue;
      const r = Math.min(radiusOf(j), len * 0.45);
      const geo = new THREE.CapsuleGeometry(r, len, 6, 14);
      this.geometries.push(geo);
      const mesh = new THREE.Mesh(geo, body);
      mesh.castShadow = !ghost;
      mesh.renderOrder = ghost ? 2 : 0;
      this.object.add(mesh);
      this.bones.push({ joint: j, parent: p, mesh });
    }
    for (let j = 0; j < J; j++) {
      let r = radiusOf(j) * 1.12;
      const name = names[j];
      if (name === 'Hips') r = 0.1 * unit;
      if (name === 'LeftHand' || name === 'RightHand') r = HAND_RADIUS * unit;
      const mesh = new THREE.Mesh(sphere, jointMat);
      mesh.scale.setScalar(r);
      mesh.castShadow = !ghost;
      mesh.renderOrder = ghost ? 2 : 0;
      this.object.add(mesh);
      this.joints.push(mesh);
    }
    const headJoint = names.indexOf('Head');
    if (headJoint > 0) {
      const radius = HEAD_RADIUS * unit;
      const mesh = new THREE.Mesh(sphere, body);
      mesh.scale.set(radius * 0.85, radius, radius * 0.92);
      mesh.castShadow = !ghost;
      mesh.renderOrder = ghost ? 2 : 0;
      this.object.add(mesh);
      this.head = { mesh, joint: headJoint, parent: parents[headJoint], radius };
    }
  }

  /** Pose from world positions `[F, J, 3]` (cm) at `frame`, shifted by `offset` (cm). */
  pose(positions: ArrayLike<number>, frame: number, offset: THREE.Vector3Like = { x: 0, y: 0, z: 0 }): void {
    const J = this.jointCount;
    const base = frame * J * 3;
    const at = (j: number, out: THREE.Vector3): THREE.Vector3 =>
      out.set(positions[base + j * 3] + offset.x, positions[base + j * 3 + 1] + offset.y, positions[base + j * 3 + 2] + offset.z);
    for (const bone of this.bones) {
      at(bone.parent, tmpA);
      at(bone.joint, tmpB);
      tmpDir.subVectors(tmpB, tmpA);
      const len = tmpDir.length();
      bone.mesh.position.addVectors(tmpA, tmpB).multiplyScalar(0.5);
      if (len > 1e-6) bone.mesh.quaternion.setFromUnitVectors(UP, tmpDir.multiplyScalar(1 / len));
    }
    for (let j = 0; j < J; j++) at(j, this.joints[j].position);
    if (this.head) {
      at(this.head.parent, tmpA);
      at(this.head.joint, tmpB);
      tmpDir.subVectors(tmpB, tmpA);
      const len = tmpDir.length();
      if (len > 1e-6) tmpDir.multiplyScalar(1 / len); else tmpDir.copy(UP);
      this.head.mesh.position.copy(tmpB).addScaledVector(tmpDir, this.head.radius * 0.9);
      this.head.mesh.quaternion.setFromUnitVectors(UP, tmpDir);
    }
  }

  set visible(v: boolean) { this.object.visible = v; }
  get visible(): boolean { return this.object.visible; }

  dispose(): void {
    this.object.removeFromParent();
    for (const g of this.geometries) g.dispose();
    for (const m of this.materials) m.dispose();
  }
}

/** Leg length (hip to ankle) of a skeleton in cm, used to size the mannequin; falls back to 90 cm. */
function legLength(s: MannequinSkeleton): number {
  const len = (name: string): number => {
    const j = s.names.indexOf(name);
    return j < 0 ? 0 : Math.hypot(s.offsets[j * 3], s.offsets[j * 3 + 1], s.offsets[j * 3 + 2]);
  };
  const leg = len('LeftLeg') + len('LeftFoot');
  return leg > 1 ? leg : 90;
}
