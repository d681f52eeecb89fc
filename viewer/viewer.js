// Plays a glTF exported by `dymesh export` (or any glTF with a morph-target
// weights animation): `index.html?src=FILE.glb`. The whole animation's
// bounding box frames a fixed camera. `window.viewer` lets a test step
// frames: `await viewer.ready; viewer.setFrame(n)`.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const params = new URLSearchParams(location.search);
const src = params.get('src') || 'model.glb';
const autoplay = params.get('autoplay') !== '0';

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(innerWidth, innerHeight);
document.body.prepend(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x20242b);
scene.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(1, 2, 1.5);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(40, innerWidth / innerHeight, 0.01, 1e5);
const controls = new OrbitControls(camera, renderer.domElement);

const ui = {
  play: document.getElementById('play'),
  frame: document.getElementById('frame'),
  label: document.getElementById('label'),
};

let mixer = null;
let action = null;
let frames = 1;
let fps = 30;
let playing = autoplay;
const follow = params.get('follow') !== '0';
let frameSize = 0;
let offset = new THREE.Vector3(0, 0, 1);
let target = null;

// Points the camera at `center` from `offset`.
function aim(center) {
  camera.position.copy(center).add(offset);
  controls.target.copy(center);
}

// With `follow`, aims at the current frame's bounding box.
function track() {
  if (follow && target) aim(new THREE.Box3().setFromObject(target, true).getCenter(new THREE.Vector3()));
}
ui.play.textContent = playing ? 'pause' : 'play';
let last = performance.now();

function render() {
  controls.update();
  renderer.render(scene, camera);
}

function setFrame(f) {
  f = Math.max(0, Math.min(frames - 1, Math.round(f)));
  if (mixer) mixer.setTime(f / fps);
  track();
  ui.frame.value = String(f);
  ui.label.textContent = `frame ${f} / ${frames - 1}`;
  render();
  return f;
}

const ready = new Promise((resolve, reject) => {
  new GLTFLoader().load(src, (gltf) => {
    const root = gltf.scene;
    scene.add(root);
    let mesh = null;
    root.traverse((o) => {
      if (o.isMesh && !mesh) mesh = o;
      if (o.isMesh) {
        o.material = new THREE.MeshStandardMaterial({
          color: 0xe0b060, roughness: 0.6, metalness: 0.0, flatShading: !o.geometry.attributes.normal,
          side: THREE.DoubleSide,
        });
        o.frustumCulled = false;
      }
    });
    const clip = gltf.animations[0];
    const extras = (gltf.parser.json.extras || {}).dymesh || {};
    if (extras.fps) fps = extras.fps;
    if (clip) {
      mixer = new THREE.AnimationMixer(root);
      action = mixer.clipAction(clip);
      action.play();
      frames = extras.frames || Math.round(clip.duration * fps) + 1;
    }
    // Frame the whole animation: bounding box of a few sampled frames.
    const box = new THREE.Box3();
    const samples = Math.min(frames, 9);
    for (let i = 0; i < samples; i++) {
      if (mixer) mixer.setTime((samples > 1 ? (i * (frames - 1)) / (samples - 1) : 0) / fps);
      root.updateMatrixWorld(true);
      const b1 = new THREE.Box3().setFromObject(root, true);
      box.union(b1);
      frameSize = Math.max(frameSize, b1.getSize(new THREE.Vector3()).length());
    }
    // Look across the longer horizontal extent (a walk is seen from the side),
    // from a distance that fits one frame; the camera follows the mesh
    // (`?follow=0`: fixed on the whole animation's box instead).
    const extent = box.getSize(new THREE.Vector3());
    const side = extent.x >= extent.z ? new THREE.Vector3(0.25, 0.3, 1.0) : new THREE.Vector3(1.0, 0.3, 0.25);
    const size = follow ? frameSize : extent.length();
    offset = side.normalize().multiplyScalar(size * 1.3);
    camera.near = size / 1000;
    camera.far = size * 1000;
    camera.updateProjectionMatrix();
    target = root;
    aim(box.getCenter(new THREE.Vector3()));
    ui.frame.max = String(frames - 1);
    setFrame(0);
    resolve({ frames, fps, targets: mesh && mesh.morphTargetInfluences ? mesh.morphTargetInfluences.length : 0 });
  }, undefined, reject);
});

ui.play.onclick = () => { playing = !playing; ui.play.textContent = playing ? 'pause' : 'play'; };
ui.frame.oninput = () => { playing = false; ui.play.textContent = 'play'; setFrame(Number(ui.frame.value)); };
addEventListener('resize', () => {
  renderer.setSize(innerWidth, innerHeight);
  camera.aspect = innerWidth / innerHeight;
  camera.updateProjectionMatrix();
  render();
});

function loop() {
  requestAnimationFrame(loop);
  const now = performance.now();
  const dt = (now - last) / 1000;
  last = now;
  if (playing && mixer) {
    const t = (mixer.time + dt) % (frames / fps);
    mixer.setTime(t);
    const f = Math.floor(t * fps);
    ui.frame.value = String(f);
    ui.label.textContent = `frame ${f} / ${frames - 1}`;
    track();
  }
  render();
}
ready.then(() => { if (autoplay) loop(); });

window.viewer = { ready, setFrame, get frames() { return frames; } };
