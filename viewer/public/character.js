// The character: a bone hierarchy built from SessionStarted.skeleton (one Object3D per
// joint at its rest offset from its parent), posed by each Frame (local quaternions,
// the root placed at root_position), and drawn as a capsule per bone.
import * as THREE from 'three';

const BONE_RADIUS = 0.022;
const UP = new THREE.Vector3(0, 1, 0);
const material = new THREE.MeshStandardMaterial({ color: 0x3a6fb0, roughness: 0.6 });
const jointMaterial = new THREE.MeshStandardMaterial({ color: 0x22354f, roughness: 0.5 });

function vec(v) {
  return new THREE.Vector3(v.x, v.y, v.z);
}

// A capsule from the joint's origin to `offset` (in the joint's frame).
function boneMesh(offset) {
  const length = offset.length();
  const mesh = new THREE.Mesh(new THREE.CapsuleGeometry(BONE_RADIUS, length, 4, 8), material);
  mesh.position.copy(offset).multiplyScalar(0.5);
  mesh.quaternion.setFromUnitVectors(UP, offset.clone().normalize());
  return mesh;
}

export class Character {
  constructor(skeleton) {
    this.group = new THREE.Group();
    this.joints = skeleton.joints.map((joint) => {
      const node = new THREE.Object3D();
      node.name = joint.name;
      node.position.copy(vec(joint.rest_offset));
      return node;
    });
    skeleton.joints.forEach((joint, i) => this.attach(i, joint.parent, skeleton));
  }

  attach(i, parent, skeleton) {
    const node = this.joints[i];
    (parent < 0 ? this.group : this.joints[parent]).add(node);
    if (parent >= 0 && node.position.length() > 1e-4) {
      this.joints[parent].add(boneMesh(node.position));
    }
    const end = skeleton.end_offsets && skeleton.end_offsets[i];
    if (end && vec(end).length() > 1e-4) node.add(boneMesh(vec(end)));
    const size = node.name === 'head' ? 0.09 : BONE_RADIUS * 1.4;
    node.add(new THREE.Mesh(new THREE.SphereGeometry(size, 12, 8), jointMaterial));
  }

  // Poses the character from a Frame.
  apply(frame) {
    const root = this.joints[0];
    const r = frame.root_position;
    root.position.set(r.x, r.y, r.z);
    frame.joint_rotations.forEach((q, i) => {
      if (this.joints[i]) this.joints[i].quaternion.set(q.x, q.y, q.z, q.w);
    });
    const rq = frame.root_rotation;
    root.quaternion.set(rq.x, rq.y, rq.z, rq.w);
    this.group.updateMatrixWorld(true);
  }

  rootPosition() {
    return this.joints[0].getWorldPosition(new THREE.Vector3());
  }

  // Every joint's world position, [x, y, z] each, for tests and readouts.
  worldPositions() {
    return this.joints.map((node) => node.getWorldPosition(new THREE.Vector3()).toArray());
  }

  dispose() {
    this.group.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
    this.group.removeFromParent();
  }
}
