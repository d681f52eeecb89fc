// Plays a glTF with the DYMESH_mesh_animation extension (docs/gltf-extension.md)
// through GLTFLoader and the dymesh plugin (web/three/DymeshMeshAnimation.js):
// dymesh.html?src=FILE.glb (&autoplay=0, &clip=N). The file's own materials and
// textures, a clip selector, play/pause and a time slider; the clips play
// through an AnimationMixer. `window.dymeshViewer` lets a test drive it.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { DymeshMeshAnimationPlugin, dymeshAnimations } from 'dymesh/three/DymeshMeshAnimation.js';

const params = new URLSearchParams(location.search);
const src = params.get('src') || 'model.glb';
let playing = params.get('autoplay') !== '0';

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
  clip: document.getElementById('clip'),
  play: document.getElementById('play'),
  time: document.getElementById('time'),
  label: document.getElementById('label'),
  credit: document.getElementById('credit'),
};

let gltf = null;
let mixer = null;
let action = null;
let current = -1;
let reference = null;

function clips() {
  return dymeshAnimations(gltf);
}

function render() {
  controls.update();
  renderer.render(scene, camera);
}

function show() {
  const c = clips()[current];
  ui.time.value = String(action.time);
  const frame = c.frameAt(action.time);
  ui.label.textContent = `${c.name}: ${action.time.toFixed(3)} s / ${c.duration.toFixed(3)} s, frame ${frame.toFixed(2)} of ${c.frameCount - 1}`;
  ui.play.textContent = playing ? 'pause' : 'play';
}

/** Plays clip `i` (an index into the extension's clips) from its start. */
function setClip(i) {
  if (action) action.stop();
  current = i;
  const c = clips()[i];
  action = mixer.clipAction(c.clip);
  action.reset().play();
  mixer.update(0);
  ui.clip.value = String(i);
  ui.time.max = String(c.duration);
  show();
  render();
  return i;
}

/** Shows the current clip at `t` seconds (of the clip). */
function setTime(t) {
  action.time = Math.max(0, Math.min(clips()[current].duration, t));
  mixer.update(0);
  show();
  render();
  return action.time;
}

/** Draws a plain mesh with `positions` (e.g. the decoder's own frame) in place of binding `binding`'s mesh: a reference render. */
function showReference(positions, binding = 0) {
  const mesh = clips()[current].bindings[binding].mesh;
  clearReference();
  const g = new THREE.BufferGeometry();
  g.setIndex(mesh.geometry.index);
  for (const [name, attr] of Object.entries(mesh.geometry.attributes)) if (name !== 'position') g.setAttribute(name, attr);
  g.setAttribute('position', new THREE.BufferAttribute(Float32Array.from(positions), 3));
  reference = new THREE.Mesh(g, mesh.material);
  reference.matrixAutoUpdate = false;
  reference.matrix.copy(mesh.matrixWorld);
  reference.frustumCulled = false;
  scene.add(reference);
  mesh.visible = false;
  reference.userData.hidden = mesh;
  render();
}

function clearReference() {
  if (!reference) return;
  scene.remove(reference);
  reference.userData.hidden.visible = true;
  reference = null;
  render();
}

const ready = new Promise((resolve, reject) => {
  const loader = new GLTFLoader();
  loader.register((parser) => new DymeshMeshAnimationPlugin(parser));
  loader.load(src, (loaded) => {
    gltf = loaded;
    scene.add(gltf.scene);
    mixer = new THREE.AnimationMixer(gltf.scene);
    const list = clips();
    if (list.length === 0) { reject(new Error(`${src}: no DYMESH_mesh_animation clips`)); return; }
    for (const [i, c] of list.entries()) ui.clip.add(new Option(`${c.name} (${c.duration.toFixed(2)} s)`, String(i)));
    ui.credit.textContent = gltf.asset.copyright || (src.toLowerCase().includes('fox')
      ? 'Fox: CC BY 4.0, low poly fox by PixelMannen, rigging and animation by @tomkranis, glTF conversion by @AsoboStudio and @scurest' : '');
    // Frame the rest pose from the side.
    gltf.scene.updateMatrixWorld(true);
    const box = new THREE.Box3().setFromObject(gltf.scene, true);
    const size = box.getSize(new THREE.Vector3()).length();
    const side = box.getSize(new THREE.Vector3()).x >= box.getSize(new THREE.Vector3()).z ? new THREE.Vector3(0.35, 0.3, 1) : new THREE.Vector3(1, 0.3, 0.35);
    camera.near = size / 1000;
    camera.far = size * 100;
    camera.updateProjectionMatrix();
    const center = box.getCenter(new THREE.Vector3());
    // Far enough that the box's height and its wider side fit the view, with a margin.
    const extent = box.getSize(new THREE.Vector3());
    const tan = Math.tan(THREE.MathUtils.degToRad(camera.fov / 2));
    const wide = Math.max(extent.x, extent.z);
    const distance = 1.15 * Math.max(extent.y / 2 / tan, wide / 2 / (tan * camera.aspect)) + Math.min(extent.x, extent.z) / 2;
    camera.position.copy(center).add(side.normalize().multiplyScalar(distance));
    controls.target.copy(center);
    setClip(Math.min(list.length - 1, Number(params.get('clip') || 0)));
    const mesh = list[0].bindings[0].mesh;
    const map = mesh.material.map;
    resolve({
      clips: list.map((c) => ({ name: c.name, duration: c.duration, frameCount: c.frameCount, frameRate: [c.frameRate.numerator, c.frameRate.denominator] })),
      texture: map && map.image ? { width: map.image.width, height: map.image.height } : null,
      uv: Boolean(mesh.geometry.attributes.uv),
      material: mesh.material.type,
    });
  }, undefined, reject);
});

ui.play.onclick = () => { playing = !playing; show(); };
ui.time.oninput = () => { playing = false; setTime(Number(ui.time.value)); };
ui.clip.onchange = () => setClip(Number(ui.clip.value));
addEventListener('resize', () => {
  renderer.setSize(innerWidth, innerHeight);
  camera.aspect = innerWidth / innerHeight;
  camera.updateProjectionMatrix();
  render();
});

let last = performance.now();
function loop() {
  requestAnimationFrame(loop);
  const now = performance.now();
  const dt = (now - last) / 1000;
  last = now;
  if (playing && mixer) {
    mixer.update(dt);
    show();
  }
  render();
}
ready.then(loop);

window.dymeshViewer = {
  ready,
  setClip,
  setTime,
  showReference,
  clearReference,
  play() { playing = true; show(); },
  pause() { playing = false; show(); },
  /** The positions of binding `binding`'s mesh now. */
  positions(binding = 0) {
    const mesh = clips()[current].bindings[binding].mesh;
    return Array.from(mesh.geometry.attributes.position.array);
  },
  state() {
    const c = clips()[current];
    return { clip: current, name: c.name, time: action.time, playing, frame: c.frameAt(action.time), skinned: c.bindings[0].mesh.isSkinnedMesh === true, bindings: c.bindings.length };
  },
};
