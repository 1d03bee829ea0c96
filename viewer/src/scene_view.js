// The 3D view: renderer, camera, lights, floor grid, orbit controls and the label layer.
// World frame as the URDFs' (docs/models.md): origin at the sternoclavicular joint, x anterior,
// y left, z up; metres. The camera's up is +z and it looks at the right arm from front right.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { CSS2DRenderer } from 'three/examples/jsm/renderers/CSS2DRenderer.js';

export class SceneView {
  constructor(container) {
    this.container = container;
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf4f5f7);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 20);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(1.05, -1.0, 0.05);
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    container.appendChild(this.renderer.domElement);
    this.labels = new CSS2DRenderer();
    this.labels.domElement.className = 'label-layer';
    container.appendChild(this.labels.domElement);
    this.controls = new OrbitControls(this.camera, this.labels.domElement);
    this.controls.target.set(0.05, -0.2, -0.33);
    this.controls.addEventListener('change', () => this.render());
    this.controls.update();

    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8899aa, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(1.5, -1, 2);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(2, 20, 0xb0b6c0, 0xd6dae0);
    grid.rotation.x = Math.PI / 2;  // GridHelper lies in x-z; ours is the x-y floor
    grid.position.z = -0.9;          // about hip height below the SC joint [m]
    this.scene.add(grid);
    this.scene.add(new THREE.AxesHelper(0.1));
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  add(object) { this.scene.add(object); }

  // Frames a second body set `offset_m` to the subject's right (-y): the view's centre moves
  // half way there and the camera backs off along its line of sight.
  widenForGhost(offsetM) {
    const shift = new THREE.Vector3(0, -offsetM / 2, 0);
    const back = new THREE.Vector3().subVectors(this.camera.position, this.controls.target)
      .multiplyScalar(1 + offsetM);
    this.controls.target.add(shift);
    this.camera.position.copy(this.controls.target).add(back);
    this.controls.update();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h);
    this.labels.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
    this.labels.render(this.scene, this.camera);
  }
}
