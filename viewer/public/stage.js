// The 3D stage: renderer, lights, a ground grid at y = 0 (native coordinates: Y up,
// metres, right-handed, as three.js), a camera that follows the character (orbit
// with the mouse), floor picking for clicks and a marker for the walk_to goal.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const FLOOR = new THREE.Plane(new THREE.Vector3(0, 1, 0), 0);
const CLICK_SLOP_PX = 5;

export class Stage {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    container.appendChild(this.renderer.domElement);
    this.scene = this.makeScene();
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.05, 200);
    this.camera.position.set(2.5, 2.6, 4.5);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0, 0.9, 0);
    this.marker = this.makeMarker();
    this.resize();
    window.addEventListener('resize', () => this.resize());
  }

  makeScene() {
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0xdfe6ee);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(3, 6, 2);
    scene.add(sun);
    scene.add(this.makeFloor());
    return scene;
  }

  // A 200 m floor with a 1 m grid painted on (a texture: lines render unevenly in
  // software WebGL).
  makeFloor() {
    const canvas = Object.assign(document.createElement('canvas'), { width: 64, height: 64 });
    const g = canvas.getContext('2d');
    g.fillStyle = '#c9d2da';
    g.fillRect(0, 0, 64, 64);
    g.strokeStyle = '#7d8b99';
    g.lineWidth = 2;
    g.strokeRect(0, 0, 64, 64);
    const texture = new THREE.CanvasTexture(canvas);
    texture.wrapS = texture.wrapT = THREE.RepeatWrapping;
    texture.repeat.set(200, 200);
    texture.anisotropy = 8;
    texture.colorSpace = THREE.SRGBColorSpace;
    const floor = new THREE.Mesh(new THREE.PlaneGeometry(200, 200),
      new THREE.MeshStandardMaterial({ map: texture, roughness: 1 }));
    floor.rotation.x = -Math.PI / 2;
    return floor;
  }

  makeMarker() {
    const ring = new THREE.Mesh(new THREE.RingGeometry(0.15, 0.22, 32),
      new THREE.MeshBasicMaterial({ color: 0xd04a20, side: THREE.DoubleSide }));
    ring.rotation.x = -Math.PI / 2;
    ring.position.y = 0.005;
    ring.visible = false;
    this.scene.add(ring);
    return ring;
  }

  resize() {
    const { clientWidth: w, clientHeight: h } = this.container;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  showGoal(x, z) {
    this.marker.position.set(x, 0.005, z);
    this.marker.visible = true;
  }

  // Moves camera and orbit target by how far the character went (smoothed).
  follow(position) {
    const goal = new THREE.Vector3(position.x, 0.9, position.z);
    const delta = goal.sub(this.controls.target).multiplyScalar(0.15);
    this.controls.target.add(delta);
    this.camera.position.add(delta);
  }

  render() {
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }

  // The floor point under a window pixel, or null (a ray above the horizon).
  floorAt(clientX, clientY) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1,
      -((clientY - rect.top) / rect.height) * 2 + 1);
    const ray = new THREE.Raycaster();
    ray.setFromCamera(ndc, this.camera);
    return ray.ray.intersectPlane(FLOOR, new THREE.Vector3());
  }

  // The window pixel showing floor point (x, z) now.
  screenOf(x, z) {
    const p = new THREE.Vector3(x, 0, z).project(this.camera);
    const rect = this.renderer.domElement.getBoundingClientRect();
    return { x: rect.left + (p.x + 1) / 2 * rect.width, y: rect.top + (1 - p.y) / 2 * rect.height };
  }

  // Calls onFloorClick(point) for a click (not an orbit drag) that hits the floor.
  onFloorClick(handler) {
    const canvas = this.renderer.domElement;
    let down = null;
    canvas.addEventListener('pointerdown', (e) => { down = { x: e.clientX, y: e.clientY }; });
    canvas.addEventListener('pointerup', (e) => {
      const moved = down && Math.hypot(e.clientX - down.x, e.clientY - down.y);
      down = null;
      if (e.button !== 0 || moved === null || moved > CLICK_SLOP_PX) return;
      const point = this.floorAt(e.clientX, e.clientY);
      if (point) handler(point);
    });
  }
}
