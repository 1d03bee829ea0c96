// Visuals for URDFs that carry none (urdf/exoskeleton.urdf and the generated arms have only
// kinematics and inertia): each link gets a rod from its origin to each child joint's origin,
// each revolute joint a drum along its axis, each cuff a ring. All in the link's own frame, so
// the visuals move with the joint values urdf-loader applies. Lengths in metres.
import * as THREE from 'three';

const UP = new THREE.Vector3(0, 1, 0);  // CylinderGeometry's own axis

function rodBetween(a, b, radius, material) {
  const d = new THREE.Vector3().subVectors(b, a);
  const length = d.length();
  const mesh = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, length, 16), material);
  mesh.position.copy(a).addScaledVector(d, 0.5);
  mesh.quaternion.setFromUnitVectors(UP, d.normalize());
  return mesh;
}

function drumAlong(position, axis, radius, length, material) {
  const mesh = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, length, 24), material);
  mesh.position.copy(position);
  mesh.quaternion.setFromUnitVectors(UP, axis.clone().normalize());
  return mesh;
}

// style: { rodRadius, drumRadius, drumLength, jointRadius, material, cuffMaterial }
export function addBodyVisuals(robot, style) {
  const meshes = [];
  const add = (parent, mesh) => { parent.add(mesh); meshes.push(mesh); };
  for (const link of Object.values(robot.links)) {
    const joints = link.children.filter((c) => c.isURDFJoint);
    for (const joint of joints) {
      const end = joint.position.clone();
      if (end.length() > 1e-4) add(link, rodBetween(new THREE.Vector3(), end, style.rodRadius, style.material));
      if (joint.jointType === 'revolute' || joint.jointType === 'continuous') {
        const axis = joint.axis.clone().applyQuaternion(joint.quaternion);
        if (style.drumRadius > 0) {
          add(link, drumAlong(end, axis, style.drumRadius, style.drumLength, style.jointMaterial));
        } else {
          const ball = new THREE.Mesh(new THREE.SphereGeometry(style.jointRadius, 16, 12), style.jointMaterial);
          ball.position.copy(end);
          add(link, ball);
        }
      }
    }
    if (style.cuffMaterial && /^cuff_/.test(link.name)) {
      // The strap cuff: a ring about the limb axis (the cuff frame's x, docs/models.md).
      const ring = new THREE.Mesh(new THREE.TorusGeometry(0.055, 0.008, 8, 32), style.cuffMaterial);
      ring.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), new THREE.Vector3(1, 0, 0));
      add(link, ring);
    }
  }
  return meshes;
}
