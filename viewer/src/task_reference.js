// The task's reference where the scenario has one (docs/scenarios.md): for the hand tasks
// (slider_track, trace_*, punch, fast_circle) the hand reference ref_p_x/y/z [m, arm base frame
// = world] as the whole path (the slider track, the traced shape) plus a marker at the current
// reference, and the hand's actual point hand_p_* as a marker; the target pose (the arm at
// ref_q_*) is drawn by RunBodies.
import * as THREE from 'three';

export class TaskReference {
  constructor(run) {
    this.run = run;
    this.group = new THREE.Group();
    this.path = null;
    if (!run.manifest.has_hand_reference) return;
    const x = run.column('ref_p_x'); const y = run.column('ref_p_y'); const z = run.column('ref_p_z');
    const points = [];
    for (let i = 0; i < run.rows; ++i) {
      if (Number.isFinite(x[i]) && run.value('task_t_s', i) >= 0) points.push(new THREE.Vector3(x[i], y[i], z[i]));
    }
    this.path = new THREE.Line(new THREE.BufferGeometry().setFromPoints(points),
      new THREE.LineBasicMaterial({ color: 0x2e8b57 }));
    this.path.name = 'hand reference path';
    this.marker = new THREE.Mesh(new THREE.SphereGeometry(0.012, 16, 12),
      new THREE.MeshBasicMaterial({ color: 0x2e8b57 }));
    this.hand = new THREE.Mesh(new THREE.SphereGeometry(0.01, 16, 12),
      new THREE.MeshBasicMaterial({ color: 0xaa3377 }));
    this.group.add(this.path, this.marker, this.hand);
  }

  get pathPoints() { return this.path ? this.path.geometry.attributes.position.count : 0; }

  // For the test API: the path's point count and the markers' positions [m] (null: hidden).
  state() {
    const at = (m) => (m && m.visible ? m.position.toArray() : null);
    return { pathPoints: this.pathPoints, reference: at(this.marker), hand: at(this.hand) };
  }

  setRow(row) {
    if (!this.path) return;
    const v = (n) => this.run.value(n, row);
    this.marker.visible = Number.isFinite(v('ref_p_x'));
    if (this.marker.visible) this.marker.position.set(v('ref_p_x'), v('ref_p_y'), v('ref_p_z'));
    this.hand.visible = Number.isFinite(v('hand_p_x'));
    if (this.hand.visible) this.hand.position.set(v('hand_p_x'), v('hand_p_y'), v('hand_p_z'));
  }
}
