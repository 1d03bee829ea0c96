// One run's bodies in the scene: the exoskeleton and the subject's arm from the run's URDFs
// (urdf-loader), posed from the ground truth's exo_q_<J> and arm_q_<j> [rad] of a row; and the
// task's target pose, the arm at the reference ref_q_<j> [rad]. A ghost run's bodies are the
// same with translucent materials.
import * as THREE from 'three';
import URDFLoader from 'urdf-loader';
import { addBodyVisuals } from './body_visuals.js';

function material(colour, opacity, extra = {}) {
  return new THREE.MeshStandardMaterial({
    color: colour, roughness: 0.55, metalness: 0.2, transparent: opacity < 1, opacity,
    depthWrite: opacity >= 1, ...extra,
  });
}

// Opacities: the main run's exoskeleton opaque, its arm a little translucent (the cuffs and
// the exoskeleton's links run inside it); a ghost run's bodies GHOST_OPACITY and tinted blue.
export const ARM_OPACITY = 0.75;
export const GHOST_OPACITY = 0.3;

export const BODY_STYLES = {
  exoskeleton: (ghost) => ({
    rodRadius: 0.012, drumRadius: 0.035, drumLength: 0.045,
    material: material(ghost ? 0x7d97ff : 0x5b6b7f, ghost ? GHOST_OPACITY : 1),
    jointMaterial: material(ghost ? 0x5a78f0 : 0x2f3b4a, ghost ? GHOST_OPACITY : 1),
    cuffMaterial: material(ghost ? 0x9fb0ff : 0xd08a2c, ghost ? GHOST_OPACITY : 1),
  }),
  arm: (ghost) => ({
    rodRadius: 0.028, drumRadius: 0, jointRadius: 0.034,
    material: material(ghost ? 0xa9c4ff : 0xe0b49a, ghost ? GHOST_OPACITY : ARM_OPACITY),
    jointMaterial: material(ghost ? 0x8fb0f5 : 0xc99a80, ghost ? GHOST_OPACITY : ARM_OPACITY),
  }),
  target: () => ({
    rodRadius: 0.01, drumRadius: 0, jointRadius: 0.014,
    material: material(0x3cb371, 0.3),
    jointMaterial: material(0x3cb371, 0.45),
  }),
};

function loadRobot(text, style) {
  const robot = new URDFLoader().parse(text);
  for (const j of Object.values(robot.joints)) j.ignoreLimits = true;  // show the truth as is
  const meshes = addBodyVisuals(robot, style);
  return { robot, meshes };
}

// The angle [rad] a revolute joint of the scene graph has: its rotation relative to the URDF
// origin, about its axis (what urdf-loader set: origin * AxisAngle(axis, q)).
export function sceneJointAngle(joint) {
  const rel = joint.origQuaternion
    ? joint.origQuaternion.clone().invert().multiply(joint.quaternion) : joint.quaternion.clone();
  const s = rel.x * joint.axis.x + rel.y * joint.axis.y + rel.z * joint.axis.z;
  return 2 * Math.atan2(s, rel.w);
}

export class RunBodies {
  constructor(run, { ghost = false, withTarget = true } = {}) {
    this.run = run;
    this.group = new THREE.Group();
    this.exo = loadRobot(run.exoUrdf, BODY_STYLES.exoskeleton(ghost));
    this.arm = loadRobot(run.armUrdf, BODY_STYLES.arm(ghost));
    this.group.add(this.exo.robot, this.arm.robot);
    this.exoJoints = run.manifest.joints.exoskeleton;
    this.armJoints = run.manifest.joints.arm;
    this.target = null;
    if (withTarget && this.armJoints.every((j) => run.has(`ref_q_${j}`))) {
      this.target = loadRobot(run.armUrdf, BODY_STYLES.target());
      this.group.add(this.target.robot);
    }
  }

  setRow(row) {
    for (const j of this.exoJoints) this.exo.robot.joints[j].setJointValue(this.run.value(`exo_q_${j}`, row));
    for (const j of this.armJoints) this.arm.robot.joints[j].setJointValue(this.run.value(`arm_q_${j}`, row));
    if (this.target) {
      for (const j of this.armJoints) {
        const q = this.run.value(`ref_q_${j}`, row);
        if (Number.isFinite(q)) this.target.robot.joints[j].setJointValue(q);
      }
    }
    this.group.updateMatrixWorld(true);
  }

  jointAngles() {
    const out = { exoskeleton: {}, arm: {} };
    for (const j of this.exoJoints) out.exoskeleton[j] = sceneJointAngle(this.exo.robot.joints[j]);
    for (const j of this.armJoints) out.arm[j] = sceneJointAngle(this.arm.robot.joints[j]);
    return out;
  }

  targetAngles() {
    if (!this.target) return null;
    const out = {};
    for (const j of this.armJoints) out[j] = sceneJointAngle(this.target.robot.joints[j]);
    return out;
  }

  // World position [m] of an exoskeleton link's origin (e.g. 'cuff_ua').
  linkPosition(name) {
    return this.exo.robot.links[name].getWorldPosition(new THREE.Vector3());
  }

  // Material opacity of every mesh, per body (for the test API).
  opacities() {
    return { exoskeleton: this.exo.meshes.map((m) => m.material.opacity),
      arm: this.arm.meshes.map((m) => m.material.opacity) };
  }
}
