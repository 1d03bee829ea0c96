// The three strap wrenches of the ground truth (strap_<S>_fx..tz: N and N m, world axes, about
// the cuff origin, docs/simulator.md) as arrows at the exoskeleton's cuff frames (cuff_ua,
// cuff_fa, cuff_ha): force in red, torque in blue (right-hand rule: the arrow is the axis),
// lengths scaled by the constants below, each with a label carrying the values.
import * as THREE from 'three';
import { CSS2DObject } from 'three/examples/jsm/renderers/CSS2DRenderer.js';

export const FORCE_SCALE_M_PER_N = 0.02;     // 10 N -> 20 cm
export const TORQUE_SCALE_M_PER_NM = 0.5;    // 1 N m -> 50 cm
const MIN_SHOWN_M = 1e-4;                     // shorter arrows are hidden (zero wrench)

function headFor(length) {
  const head = Math.min(0.03, 0.25 * length);
  return [head, 0.6 * head];
}

export class WrenchArrows {
  constructor(run, bodies, { ghost = false } = {}) {
    this.run = run;
    this.bodies = bodies;
    this.group = new THREE.Group();
    this.cuffs = Object.keys(run.manifest.cuffs).filter((c) => run.has(`strap_${c}_fx`));
    this.items = this.cuffs.map((cuff) => {
      const force = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1,
        ghost ? 0xff9f9f : 0xe0302a);
      const torque = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1,
        ghost ? 0x9fb8ff : 0x2a5ae0);
      for (const a of [force, torque]) {
        // Drawn over the bodies (the cuffs sit inside the arm's segments).
        for (const m of [a.line.material, a.cone.material]) {
          m.depthTest = false; m.transparent = true; m.opacity = ghost ? 0.5 : 1;
        }
        a.renderOrder = 10;
      }
      this.group.add(force, torque);
      let label = null;
      if (!ghost) {
        const div = document.createElement('div');
        div.className = 'wrench-label';
        label = new CSS2DObject(div);
        this.group.add(label);
      }
      return { cuff, link: run.manifest.cuffs[cuff].link, force, torque, label, state: null };
    });
  }

  setRow(row) {
    for (const item of this.items) {
      const v = (a) => this.run.value(`strap_${item.cuff}_${a}`, row);
      const f = new THREE.Vector3(v('fx'), v('fy'), v('fz'));
      const t = new THREE.Vector3(v('tx'), v('ty'), v('tz'));
      const at = this.bodies.linkPosition(item.link);
      const fLen = f.length() * FORCE_SCALE_M_PER_N;
      const tLen = t.length() * TORQUE_SCALE_M_PER_NM;
      this.place(item.force, at, f, fLen);
      this.place(item.torque, at, t, tLen);
      if (item.label) {
        item.label.position.copy(at).add(new THREE.Vector3(0, -0.06, 0.04));
        item.label.element.textContent =
          `${item.cuff} ${f.length().toFixed(1)} N, ${t.length().toFixed(2)} N m`;
      }
      item.state = { cuff: item.cuff, origin: at.toArray(), force_n: f.toArray(), torque_nm: t.toArray() };
    }
  }

  place(arrow, at, vector, length) {
    arrow.position.copy(at);
    arrow.visible = Number.isFinite(length) && length > MIN_SHOWN_M;
    if (!arrow.visible) return;
    arrow.setDirection(vector.clone().normalize());
    const [head, width] = headFor(length);
    arrow.setLength(length, head, width);
  }

  // What the scene holds, for the test API: the arrows' drawn lengths [m] (ArrowHelper puts its
  // cone's tip at `length` along its axis) next to the wrench they stand for.
  state() {
    return this.items.map((item) => ({
      ...item.state,
      force_length_m: item.force.visible ? item.force.cone.position.y : 0,
      torque_length_m: item.torque.visible ? item.torque.cone.position.y : 0,
      force_visible: item.force.visible,
      torque_visible: item.torque.visible,
      label: item.label ? item.label.element.textContent : null,
    }));
  }
}
