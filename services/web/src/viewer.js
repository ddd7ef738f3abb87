// The 3D view: up to two skeletons (motions A and B) side by side on a ground grid, one clock for
// both so they stay in step, bones coloured by effort region and brightened by the region's
// measured peak against the typical one.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

export const REGION_COLOURS = ['#f2c14e', '#4f9dff', '#ff7b54', '#9be564', '#c77dff', '#2ec4b6', '#f15bb5', '#bbbbbb'];
const SLOT_X = { A: -0.9, B: 0.9 };

export class Viewer {
  constructor(canvas, onFrame) {
    this.canvas = canvas;
    this.onFrame = onFrame;
    // preserveDrawingBuffer keeps the last image readable (screenshots, the browser test's pixel checks).
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color('#1b1e24');
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.05, 100);
    this.camera.position.set(0, 1.6, 5.2);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 0.9, 0);
    this.controls.update();
    this.scene.add(new THREE.HemisphereLight('#ffffff', '#445', 1.2));
    const sun = new THREE.DirectionalLight('#ffffff', 1.4);
    sun.position.set(3, 6, 4);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(12, 24, '#556070', '#303640');
    this.scene.add(grid);
    // One geometry for every bone and one for every joint, shared by both slots (never disposed).
    this.boneGeo = new THREE.CylinderGeometry(0.022, 0.022, 1, 8);
    this.boneGeo.translate(0, 0.5, 0);
    this.jointGeo = new THREE.SphereGeometry(0.032, 12, 8);
    this.slots = {};
    this.frame = 0;
    this.playing = true;
    this.speed = 1;
    this.clock = 0;
    this.last = performance.now();
    this.skeleton = null;
    this.follow = true;  // the camera keeps the skeletons' mean root in view as they travel
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
    const tick = (now) => {
      this.advance(now);
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  resize() {
    const w = this.canvas.clientWidth || 640, h = this.canvas.clientHeight || 400;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  /// The skeleton from ModelInfo: joints, parents and the region of each joint.
  setSkeleton(skeleton, regionCount) {
    this.skeleton = skeleton;
    this.regionCount = regionCount;
  }

  get frames() {
    return Math.max(0, ...Object.values(this.slots).map((s) => s.motion.frames));
  }

  /// Shows a Motion in slot 'A' or 'B'; `ratios` is the measured/typical peak per region index.
  show(slot, motion, ratios) {
    if (!this.skeleton) throw new Error('the model info (skeleton) has not arrived yet');
    this.clear(slot);
    const group = new THREE.Group();
    const { parents, joint_regions: regions } = this.skeleton;
    const joints = parents.length;
    const bones = [], spheres = [];
    const boneGeo = this.boneGeo, jointGeo = this.jointGeo;
    for (let j = 0; j < joints; ++j) {
      const r = regions[j] >= 0 ? regions[j] : REGION_COLOURS.length - 1;
      const base = new THREE.Color(REGION_COLOURS[r % REGION_COLOURS.length]);
      const ratio = ratios && Number.isFinite(ratios[r]) ? ratios[r] : 1;
      // Dim at rest, the region's own colour at typical effort, towards white above it.
      const tint = ratio <= 1 ? base.clone().multiplyScalar(0.35 + 0.65 * ratio) : base.clone().lerp(new THREE.Color('#ffffff'), Math.min(1, (ratio - 1) * 0.6));
      const mat = new THREE.MeshStandardMaterial({ color: tint, emissive: tint, emissiveIntensity: 0.35, roughness: 0.6 });
      const sphere = new THREE.Mesh(jointGeo, mat);
      group.add(sphere);
      spheres.push(sphere);
      if (parents[j] >= 0) {
        const bone = new THREE.Mesh(boneGeo, mat);
        group.add(bone);
        bones.push({ mesh: bone, joint: j, parent: parents[j] });
      }
    }
    // Each motion starts over its slot's mark: its first root position is moved there.
    const p = motion.positions;
    const offset = new THREE.Vector3(SLOT_X[slot] - p[0], 0, -p[2]);
    this.scene.add(group);
    this.slots[slot] = { motion, group, bones, spheres, offset };
    this.update();
  }

  clear(slot) {
    const s = this.slots[slot];
    if (!s) return;
    this.scene.remove(s.group);
    s.group.traverse((o) => o.material && o.material.dispose());
    delete this.slots[slot];
  }

  setFrame(f) {
    this.frame = Math.max(0, Math.min(this.frames - 1, Math.floor(f)));
    this.clock = this.frame;
    this.update();
  }

  advance(now) {
    const dt = Math.min(0.1, (now - this.last) / 1000);
    this.last = now;
    const total = this.frames;
    if (this.playing && total > 1) {
      this.clock = (this.clock + dt * 20 * this.speed) % total;
      const f = Math.floor(this.clock);
      if (f !== this.frame) {
        this.frame = f;
        this.update();
        return;
      }
    }
    this.render();
  }

  update() {
    const v = new THREE.Vector3(), w = new THREE.Vector3(), up = new THREE.Vector3(0, 1, 0);
    for (const s of Object.values(this.slots)) {
      // The shorter motion holds its last frame while the longer one plays on.
      const f = Math.min(this.frame, s.motion.frames - 1);
      const p = s.motion.positions, base = f * 66;
      const at = (j, out) => out.set(p[base + j * 3], p[base + j * 3 + 1], p[base + j * 3 + 2]).add(s.offset);
      s.spheres.forEach((m, j) => at(j, m.position));
      for (const b of s.bones) {
        at(b.parent, v);
        at(b.joint, w);
        const d = w.clone().sub(v);
        const len = d.length();
        b.mesh.position.copy(v);
        b.mesh.scale.set(1, Math.max(len, 1e-4), 1);
        b.mesh.quaternion.setFromUnitVectors(up, len > 1e-6 ? d.divideScalar(len) : up);
      }
    }
    if (this.follow) this.followRoots();
    this.render();
    if (this.onFrame) this.onFrame(this.frame, this.frames);
  }

  followRoots() {
    const slots = Object.values(this.slots);
    if (!slots.length) return;
    const mean = new THREE.Vector3();
    for (const s of slots) mean.add(s.spheres[0].position);
    mean.divideScalar(slots.length);
    // Only the ground-plane position moves the camera: the view's angle and distance are the user's.
    const shift = new THREE.Vector3(mean.x - this.controls.target.x, 0, mean.z - this.controls.target.z);
    this.controls.target.add(shift);
    this.camera.position.add(shift);
    this.controls.update();
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}
