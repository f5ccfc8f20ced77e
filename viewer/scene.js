// The 3D view: ground grid, orbit controls, one stick figure per BVH (joint spheres and bone
// cylinders, posed from BVH frame values), joint-name tooltips by raycasting.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { localTransform, worldPositions } from './bvh.js';

const HEIGHT = 1.7; // every figure is scaled to this rest-pose height (metres, as it were)
const COLORS = [0x3b82f6, 0xf59e0b];

// One skeleton: an Object3D per joint (local transforms from the BVH), meshes in world space.
export class Figure {
  constructor(bvh, index) {
    this.bvh = bvh;
    this.root = new THREE.Group(); // placement: scale to HEIGHT, feet on the grid, side by side
    this.nodes = bvh.joints.map((j) => Object.assign(new THREE.Object3D(), { name: j.name }));
    bvh.joints.forEach((j, i) => (j.parent < 0 ? this.root : this.nodes[j.parent]).add(this.nodes[i]));
    this.place();
    const color = COLORS[index % COLORS.length];
    const jointMat = new THREE.MeshStandardMaterial({ color, roughness: 0.5 });
    const boneMat = new THREE.MeshStandardMaterial({ color: 0xd1d5db, roughness: 0.7 });
    const r = 0.018;
    const sphere = new THREE.SphereGeometry(r, 12, 8);
    const cyl = new THREE.CylinderGeometry(r * 0.55, r * 0.55, 1, 8).translate(0, 0.5, 0);
    // Two instanced meshes per figure (joints, bones): two draw calls, cheap even in software GL.
    const n = bvh.joints.length;
    this.joints = new THREE.InstancedMesh(sphere, jointMat, n);
    this.bones = new THREE.InstancedMesh(cyl, boneMat, n); // instance i: parent(i) -> i; the root's is empty
    for (const m of [this.joints, this.bones]) {
      m.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
      m.frustumCulled = false; // instances move outside the geometry's bounds
    }
    this.jointLabels = bvh.joints.map((j) => j.name);
    this.boneLabels = bvh.joints.map((j) => (j.parent < 0 ? j.name : `${bvh.joints[j.parent].name} → ${j.name}`));
    this.meshes = new THREE.Group().add(this.joints, this.bones);
    this.values = bvh.frames.slice(0, bvh.numChannels); // the pose shown
    this.rest = localTransform(bvh.joints[0], this.values).position;
    this.inPlace = false;
    this.setFrame(0);
  }

  // Scale and offset from the first frame so that any unit and root placement looks alike;
  // the figure stands at x = 0 (View.setFigures shifts it).
  place() {
    const p = worldPositions(this.bvh, 0);
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < p.length; i += 3)
      for (let k = 0; k < 3; ++k) (lo[k] = Math.min(lo[k], p[i + k])), (hi[k] = Math.max(hi[k], p[i + k]));
    const s = HEIGHT / Math.max(hi[1] - lo[1], 1e-9);
    this.scale = s;
    this.root.scale.setScalar(s);
    this.width = s * (hi[0] - lo[0]);
    this.root.position.set(-s * p[0], -s * lo[1], -s * p[2]);
  }

  // Values of the frame at index f (clamped).
  frameValues(f) {
    const n = this.bvh.numChannels;
    const k = Math.max(0, Math.min(this.bvh.numFrames - 1, f));
    return this.bvh.frames.subarray(k * n, (k + 1) * n);
  }

  setFrame(f) {
    if (this.bvh.numFrames) this.setValues(this.frameValues(f));
  }

  setValues(v) {
    this.bvh.joints.forEach((j, i) => {
      const t = localTransform(j, v);
      this.nodes[i].position.fromArray(t.position);
      this.nodes[i].quaternion.fromArray(t.quaternion);
    });
    if (this.inPlace) {
      // The root keeps its first-frame ground position (y up): a walk stays in its slot.
      this.nodes[0].position.x = this.rest[0];
      this.nodes[0].position.z = this.rest[2];
    }
    this.root.updateMatrixWorld(true);
    const a = new THREE.Vector3(), b = new THREE.Vector3(), d = new THREE.Vector3();
    const q = new THREE.Quaternion(), one = new THREE.Quaternion(), sc = new THREE.Vector3(), m = new THREE.Matrix4();
    const up = new THREE.Vector3(0, 1, 0);
    this.nodes.forEach((node, i) => {
      const j = this.bvh.joints[i];
      node.getWorldPosition(a);
      this.joints.setMatrixAt(i, m.compose(a, one, sc.setScalar(j.endSite ? 0.6 : 1)));
      if (j.parent < 0) return this.bones.setMatrixAt(i, m.makeScale(0, 0, 0));
      this.nodes[j.parent].getWorldPosition(b);
      const len = d.subVectors(a, b).length();
      q.setFromUnitVectors(up, len > 1e-9 ? d.divideScalar(len) : up);
      this.bones.setMatrixAt(i, m.compose(b, q, sc.set(1, Math.max(len, 1e-6), 1)));
    });
    this.joints.instanceMatrix.needsUpdate = true;
    this.bones.instanceMatrix.needsUpdate = true;
    this.joints.computeBoundingSphere();
    this.bones.computeBoundingSphere();
  }
}

// The GL renderer's name, where the browser tells it (Chromium does; others may mask it).
let glName = null;
export function rendererName() {
  if (glName !== null) return glName;
  const gl = document.createElement('canvas').getContext('webgl2') || document.createElement('canvas').getContext('webgl');
  if (!gl) return (glName = '');
  const ext = gl.getExtension('WEBGL_debug_renderer_info');
  glName = String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER) || '');
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return glName;
}

// Antialiasing doubles a software renderer's draw time, and in Live mode every draw delays the
// pose shown, so it is off there unless asked for: `aa=1` forces it on, `aa=0` off.
export function wantAntialias(search = location.search) {
  const aa = new URLSearchParams(search).get('aa');
  if (aa === '0' || aa === '1') return aa === '1';
  return !/swiftshader|llvmpipe|softpipe|software/i.test(rendererName());
}

export class View {
  constructor(container, tooltip) {
    this.container = container;
    this.tooltip = tooltip;
    this.renderer = new THREE.WebGLRenderer({ antialias: wantAntialias(), preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xf3f4f6);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
    this.camera.position.set(0.5, 1.4, 3.6);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0.5, 1.0, 0);
    this.controls.update();
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(2, 4, 3);
    this.scene.add(sun);
    this.scene.add(new THREE.GridHelper(10, 40, 0x9ca3af, 0xd1d5db));
    this.figures = [];
    this.inPlace = true;
    this.raycaster = new THREE.Raycaster();
    this.pointer = null;
    this.renderer.domElement.addEventListener('pointermove', (e) => this.hover(e));
    this.renderer.domElement.addEventListener('pointerleave', () => (this.tooltip.hidden = true));
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  // Replaces the figures (one or two BVHs); the camera frames them.
  setFigures(bvhs) {
    for (const f of this.figures) this.scene.remove(f.root, f.meshes);
    this.figures = bvhs.map((b, i) => new Figure(b, i));
    const gap = Math.max(0.9, ...this.figures.map((f) => f.width + 0.25));
    this.figures.forEach((f, i) => {
      f.inPlace = this.inPlace;
      f.root.position.x += i * gap;
      f.setValues(f.values);
      this.scene.add(f.root, f.meshes);
    });
    const cx = ((this.figures.length - 1) * gap) / 2;
    this.controls.target.set(cx, HEIGHT * 0.55, 0);
    const dist = 3.6 + (this.figures.length - 1) * gap * 1.1;
    this.camera.position.set(cx + 0.35 * dist, HEIGHT * 0.95, 0.95 * dist);
    this.controls.update();
    return this.figures;
  }

  // Page coordinates of a joint of figure f as drawn now (null when unknown): for tests.
  jointOnScreen(f, name) {
    const fig = this.figures[f];
    const i = fig ? fig.jointLabels.indexOf(name) : -1;
    if (i < 0) return null;
    const m = new THREE.Matrix4();
    fig.joints.getMatrixAt(i, m);
    const p = new THREE.Vector3().setFromMatrixPosition(m).project(this.camera);
    const r = this.renderer.domElement.getBoundingClientRect();
    return { x: r.left + ((p.x + 1) / 2) * r.width, y: r.top + ((1 - p.y) / 2) * r.height };
  }

  setInPlace(on) {
    this.inPlace = on;
    for (const f of this.figures) f.inPlace = on;
  }

  hover(e) {
    const r = this.renderer.domElement.getBoundingClientRect();
    const p = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
    this.raycaster.setFromCamera(p, this.camera);
    // Joints win over the bones that meet in them.
    const label = (meshes, labels) => {
      const hit = this.raycaster.intersectObjects(meshes, false)[0];
      return hit && this.figures.find((f) => f[labels] && (f.joints === hit.object || f.bones === hit.object))[labels][hit.instanceId];
    };
    const text = label(this.figures.map((f) => f.joints), 'jointLabels') || label(this.figures.map((f) => f.bones), 'boneLabels');
    this.tooltip.hidden = !text;
    if (!text) return;
    this.tooltip.textContent = text;
    this.tooltip.style.left = `${e.clientX - r.left + 12}px`;
    this.tooltip.style.top = `${e.clientY - r.top + 12}px`;
  }

  render() {
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }
}
