// The three.js GLTFLoader plugin (three/DymeshMeshAnimation.js) in Node.js:
// GLTFLoader.parse on extension files built by fixtures.mjs (Fox.glb, CC BY
// 4.0: low poly fox by PixelMannen, rigging and animation by @tomkranis, glTF
// conversion by @AsoboStudio and @scurest; tests/fixtures/three-primitives.glb),
// played through an AnimationMixer and update(t), against the decoder's own
// decodeFrame. Node has no image decoding, so a test plugin (`loadTexture`)
// stands in for the textures: a THREE.Texture carrying the image's bytes.
//
// Needs `npm ci` (three) and the CLI (target/release/dymesh or $DYMESH) with
// ../shared/data/Fox.glb; without them the tests are skipped, and fail under CI=true.
import test from 'node:test';
import assert from 'node:assert/strict';
import { readFile } from 'node:fs/promises';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import * as Dymesh from '../dymesh.js';
import { DymeshMeshAnimationPlugin, DymeshAnimationError, dymeshAnimations, EXTENSION_NAME, weldMap } from '../three/DymeshMeshAnimation.js';
import { cleanup, fixtures, missing, foxSource } from './fixtures.mjs';
import { readGlb, writeGlb } from './make-extension-glb.mjs';

const why = missing();
if (why && process.env.CI === 'true') throw new Error(`plugin tests cannot run under CI: ${why}`);
const skip = why ?? false;
test.after(cleanup);

class TextureStub {
  constructor(parser) {
    this.name = 'TEST_texture_stub';
    this.parser = parser;
  }
  async loadTexture(index) {
    const json = this.parser.json;
    const image = json.images[json.textures[index].source];
    const bytes = await this.parser.getDependency('bufferView', image.bufferView);
    const texture = new THREE.Texture();
    texture.userData = { mimeType: image.mimeType, byteLength: bytes.byteLength };
    texture.flipY = false;
    return texture;
  }
}

async function load(bytes, { plugin = true, options = {} } = {}) {
  const loader = new GLTFLoader();
  loader.register((parser) => new TextureStub(parser));
  if (plugin) loader.register((parser) => new DymeshMeshAnimationPlugin(parser, options));
  const b = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
  const ab = b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
  return loader.parseAsync(ab, '');
}

function meshes(gltf) {
  const list = [];
  gltf.scene.traverse((o) => { if (o.isMesh) list.push(o); });
  return list;
}

function maxDiff(a, b) {
  assert.equal(a.length, b.length);
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

/** What the plugin must show at frame position s: the lerp of floor(s) and the next, from the decoder. */
function expected(frames, s, first, count) {
  const f = Math.floor(s);
  const w = s - f;
  const a = frames[f].subarray(3 * first, 3 * (first + count));
  if (w === 0) return a;
  const b = frames[f + 1].subarray(3 * first, 3 * (first + count));
  return a.map((x, i) => x + (b[i] - x) * w);
}

async function allFrames(bytes) {
  const d = await Dymesh.decoder(bytes);
  return Array.from({ length: d.frameCount }, (_, f) => d.decodeFrame(f));
}

const FOX = [
  { name: 'Survey', duration: 3.4167, frames: 83 },
  { name: 'Walk', duration: 0.7083, frames: 18 },
  { name: 'Run', duration: 1.125, frames: 28 },
];

test('Fox: three clips with their names and durations, the textured plain mesh', { skip }, async () => {
  const f = await fixtures();
  const gltf = await load(await readFile(f.fox));
  assert.deepEqual(gltf.animations.map((c) => c.name), FOX.map((c) => c.name));
  for (const [i, c] of FOX.entries()) {
    assert.ok(Math.abs(gltf.animations[i].duration - c.duration) < 1e-4, `${c.name}: ${gltf.animations[i].duration} s`);
    assert.equal(dymeshAnimations(gltf)[i].frameCount, c.frames);
    assert.deepEqual(gltf.animations[i].userData.dymesh, { extension: EXTENSION_NAME, clip: i });
  }
  const [mesh, ...rest] = meshes(gltf);
  assert.equal(rest.length, 0);
  assert.equal(mesh.type, 'Mesh', 'the skin is gone from the file');
  assert.ok(mesh.material.map?.userData.mimeType === 'image/png', 'the base colour texture is assigned');
  assert.ok(mesh.geometry.attributes.uv, 'TEXCOORD_0 reaches three.js');
  assert.equal(mesh.material.flatShading, true, 'Fox has no NORMAL: flat shading, no normals to compute');
  assert.deepEqual(gltf.userData.dymesh.errors, []);
});

test('Fox: the mixer shows the decoder frames at k / rate and their lerp between', { skip }, async () => {
  const f = await fixtures();
  const gltf = await load(await readFile(f.fox));
  const [mesh] = meshes(gltf);
  const rest = mesh.geometry.attributes.position.array.slice();
  const mixer = new THREE.AnimationMixer(gltf.scene);
  for (const [i, clip] of gltf.animations.entries()) {
    const frames = await allFrames(f.foxClips[i].bytes);
    const n = frames.length;
    const action = mixer.clipAction(clip);
    action.play();
    for (let k = 0; k < n - 1; k++) {
      mixer.setTime(k / 24);
      const got = mesh.geometry.attributes.position.array;
      assert.equal(maxDiff(got, frames[k]), 0, `${clip.name} frame ${k} exactly`);
    }
    let moved = 0;
    for (const k of [0, Math.floor(n / 3), n - 2]) {
      for (const w of [0.25, 0.5, 0.875]) {
        mixer.setTime((k + w) / 24);
        const got = mesh.geometry.attributes.position.array;
        const want = expected(frames, ((k + w) / 24) * 24, 0, 1728);
        assert.ok(maxDiff(got, want) < 1e-4, `${clip.name} at frame ${k} + ${w}: ${maxDiff(got, want)}`);
        moved = Math.max(moved, maxDiff(got, frames[k]));
      }
    }
    assert.ok(moved > 0.01, `${clip.name}: the blend is not one of the frames (moved ${moved})`);
    // The last frame: a LoopOnce action clamped at its end.
    action.stop();
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.reset().play();
    mixer.setTime(clip.duration);
    assert.equal(maxDiff(mesh.geometry.attributes.position.array, frames[n - 1]), 0, `${clip.name}: last frame at the clip's end`);
    assert.ok(mesh.geometry.boundingSphere.containsPoint(new THREE.Vector3().fromArray(frames[n - 1], 3 * 100)), 'bounds follow the frame');
    // Stopped: the rest pose again (the file's own geometry).
    action.stop();
    mixer.update(0);
    assert.equal(maxDiff(mesh.geometry.attributes.position.array, rest), 0, `${clip.name}: rest pose after stop`);
  }
});

test('Fox: update(t) without a mixer; the clip started last owns the mesh; the cache of two frames', { skip }, async () => {
  const f = await fixtures();
  const gltf = await load(await readFile(f.fox));
  const [mesh] = meshes(gltf);
  const [survey, walk] = dymeshAnimations(gltf);
  const sf = await allFrames(f.foxClips[0].bytes);
  const wf = await allFrames(f.foxClips[1].bytes);
  survey.update(10 / 24);
  assert.equal(maxDiff(mesh.geometry.attributes.position.array, sf[10]), 0);
  walk.update(3 / 24);
  assert.equal(maxDiff(mesh.geometry.attributes.position.array, wf[3]), 0, 'Walk, started last, shows');
  survey.update(11 / 24);
  assert.equal(maxDiff(mesh.geometry.attributes.position.array, wf[3]), 0, 'Survey updates do not take the mesh back');
  walk.stop();
  assert.equal(maxDiff(mesh.geometry.attributes.position.array, sf[11]), 0, 'Survey shows again when Walk stops');
  // Stepping forward through the blends decodes each frame once.
  const before = survey.decodes;
  for (let k = 20; k < 30; k++) for (const w of [0, 0.3, 0.6]) survey.update((k + w) / 24);
  assert.equal(survey.decodes - before, 11, 'frames 20..30, each decoded once');
  // Clamped to the clip.
  survey.update(-1);
  assert.equal(maxDiff(mesh.geometry.attributes.position.array, sf[0]), 0);
  survey.update(99);
  assert.equal(maxDiff(mesh.geometry.attributes.position.array, sf[82]), 0);
  survey.stop();
});

test('a clip whose start is not 0: the AnimationClip runs from the extension\'s start (tau = t - start)', { skip }, async () => {
  const f = await fixtures();
  const base = readGlb(await readFile(f.fox));
  const frames = await allFrames(f.foxClips[0].bytes);
  const n = frames.length;
  for (const start of [2.5, -1.25]) {
    const g = { json: structuredClone(base.json), bin: Buffer.from(base.bin) };
    g.json.extensions[EXTENSION_NAME].clips[0].start = start;
    const gltf = await load(writeGlb(g.json, g.bin), { options: { strict: true } });
    const [mesh] = meshes(gltf);
    const clip = gltf.animations[0];
    const survey = dymeshAnimations(gltf)[0];
    // The clip lasts the extension's duration (not start + duration) and keeps its start.
    assert.ok(Math.abs(clip.duration - FOX[0].duration) < 1e-4, `start ${start}: duration ${clip.duration}`);
    assert.equal(survey.start, start);
    // The mixer: clip time tau shows frame tau * rate, whatever the start.
    const mixer = new THREE.AnimationMixer(gltf.scene);
    const action = mixer.clipAction(clip).play();
    for (const k of [0, 1, 10, n - 2]) {
      mixer.setTime(k / 24);
      assert.equal(maxDiff(mesh.geometry.attributes.position.array, frames[k]), 0, `start ${start}: clip time ${k}/24 shows frame ${k}`);
      mixer.setTime((k + 0.5) / 24);
      const want = expected(frames, k + 0.5, 0, 1728);
      assert.ok(maxDiff(mesh.geometry.attributes.position.array, want) < 1e-4, `start ${start}: frame ${k} + 0.5`);
    }
    action.stop();
    mixer.update(0);
    // On the extension's own timeline t: update(t - start) shows s = (t - start) * rate,
    // clamped to the clip (frame 0 before start, the last frame after start + duration).
    for (const k of [0, 7, 40, n - 1]) {
      const t = start + k / 24;
      survey.update(t - survey.start);
      assert.equal(maxDiff(mesh.geometry.attributes.position.array, frames[k]), 0, `start ${start}: t = ${t} s shows frame ${k}`);
    }
    survey.update(start - 0.5 - survey.start);
    assert.equal(maxDiff(mesh.geometry.attributes.position.array, frames[0]), 0, `start ${start}: before the start, frame 0`);
    survey.update(start + clip.duration + 1 - survey.start);
    assert.equal(maxDiff(mesh.geometry.attributes.position.array, frames[n - 1]), 0, `start ${start}: after the end, the last frame`);
    survey.stop();
  }
});

test('Fox with the skin kept: a SkinnedMesh drawn without its skin while a clip plays', { skip }, async () => {
  const f = await fixtures();
  const gltf = await load(await readFile(f.foxKeepSkin));
  assert.deepEqual(gltf.animations.map((c) => c.name), [...FOX.map((c) => c.name), ...FOX.map((c) => c.name)]);
  const [mesh] = meshes(gltf);
  assert.equal(mesh.isSkinnedMesh, true);
  const restGeometry = mesh.geometry;
  const frames = await allFrames(f.foxClips[2].bytes);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(gltf.animations[5]).play();
  mixer.setTime(7 / 24);
  assert.equal(mesh.isSkinnedMesh, false, 'plain rendering while Run plays');
  assert.equal(maxDiff(mesh.geometry.attributes.position.array, frames[7]), 0);
  action.stop();
  mixer.update(0);
  assert.equal(mesh.isSkinnedMesh, true, 'skinned again');
  assert.equal(mesh.geometry, restGeometry);
});

test('two primitives bound to two groups, lit: positions and per-frame normals', { skip }, async () => {
  const f = await fixtures();
  const gltf = await load(await readFile(f.prims));
  assert.deepEqual(gltf.animations.map((c) => c.name), ['Idle', 'Idle', 'Wave'], 'the source Wave only moved Body: it left the file; Idle keeps its Eyes channel');
  const body = gltf.scene.getObjectByName('Body');
  const [skin, cloth] = body.children.filter((o) => o.isMesh);
  const eyes = meshes(gltf).find((m) => m !== skin && m !== cloth);
  const eyesRest = eyes.geometry.attributes.position.array.slice();
  const d = await Dymesh.decoder(f.primsClips[1].bytes);
  const wave = gltf.animations[2];
  assert.equal(wave.duration, 3.5);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  mixer.clipAction(wave).play();
  let turned = 0;
  for (const s of [0, 40, 52.5, 80]) {
    mixer.setTime(s / 30);
    const frames = [d.decodeFrame(Math.floor(s)), d.decodeFrame(Math.min(Math.floor(s) + 1, d.frameCount - 1))];
    const local = s - Math.floor(s);
    for (const [mesh, g] of [[skin, d.groups[0]], [cloth, d.groups[1]]]) {
      const want = expected({ [Math.floor(s)]: frames[0], [Math.floor(s) + 1]: frames[1] }, Math.floor(s) + local, g.vertices.start, g.vertices.count);
      assert.ok(maxDiff(mesh.geometry.attributes.position.array, want) < 1e-6, `group ${g.name} at frame ${s}`);
      // Normals: unit, and where no other vertex shares the position, the area-weighted
      // normal of the decoded frame (the decoder's own `normals`, over the same triangles).
      const n = mesh.geometry.attributes.normal.array;
      const p = mesh.geometry.attributes.position.array;
      const full = new Float32Array(3 * d.vertexCount);
      full.set(p, 3 * g.vertices.start);
      const ref = d.normals(full).subarray(3 * g.vertices.start, 3 * (g.vertices.start + g.vertices.count));
      const keys = new Map();
      for (let v = 0; v < g.vertices.count; v++) {
        assert.ok(Math.abs(Math.hypot(n[3 * v], n[3 * v + 1], n[3 * v + 2]) - 1) < 1e-5, 'unit normal');
        const key = `${p[3 * v]},${p[3 * v + 1]},${p[3 * v + 2]}`;
        keys.set(key, (keys.get(key) ?? 0) + 1);
      }
      let checked = 0;
      for (let v = 0; v < g.vertices.count; v++) {
        if (keys.get(`${p[3 * v]},${p[3 * v + 1]},${p[3 * v + 2]}`) !== 1) continue;
        checked++;
        for (let c = 0; c < 3; c++) assert.ok(Math.abs(n[3 * v + c] - ref[3 * v + c]) < 1e-4, `normal of vertex ${v}`);
      }
      assert.ok(checked > g.vertices.count / 2, `most vertices checked (${checked})`);
      if (s > 0) turned = Math.max(turned, maxDiff(n, mesh.userData.firstNormals));
      else mesh.userData.firstNormals = n.slice();
    }
  }
  assert.ok(turned > 0.05, `the normals follow the motion (${turned})`);
  assert.equal(maxDiff(eyes.geometry.attributes.position.array, eyesRest), 0, 'the unbound Eyes keep their geometry');
});

test('normals are shared by vertices at one rest position with one rest normal, not across hard edges', () => {
  // A seam: vertices 0 and 3 coincide with the same normal (smooth), 1 and 4 coincide with
  // different normals (a hard edge), 2 and 5 coincide with normals 0.9995 apart in cosine.
  const p = new THREE.BufferAttribute(new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0]), 3);
  const c = Math.sqrt(1 - 0.9995 ** 2);
  const n = new THREE.BufferAttribute(new Float32Array([0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, c, 0.9995]), 3);
  assert.deepEqual(Array.from(weldMap(p, n)), [0, 1, 2, 0, 4, 2]);
});

test('the Vertices rule: a group whose vertex count is not the primitive\'s is refused', { skip }, async () => {
  const f = await fixtures();
  const glb = readGlb(await readFile(f.prims));
  glb.json.extensions[EXTENSION_NAME].clips[1].primitives[0].group = 1; // 401 vertices onto 405
  const bytes = writeGlb(glb.json, glb.bin);
  await assert.rejects(load(bytes, { options: { strict: true } }), (e) => {
    assert.ok(e instanceof DymeshAnimationError, String(e));
    assert.match(e.message, /clip 1 'Wave': binding 0 .*group 1 'Body\/Cloth' has 401 vertices, the primitive's POSITION has 405 \(the extension's Vertices rule\)/);
    assert.equal(e.clip, 1);
    return true;
  });
  // By default (not strict): the clip is left out, the rest loads.
  const warn = console.warn;
  console.warn = () => {};
  try {
    const gltf = await load(bytes);
    assert.deepEqual(gltf.animations.map((c) => c.name), ['Idle', 'Idle']);
    assert.equal(gltf.userData.dymesh.errors.length, 1);
    assert.equal(gltf.userData.dymesh.errors[0].clip, 1);
  } finally {
    console.warn = warn;
  }
});

test('bad streams and bad extension objects give a DymeshAnimationError', { skip }, async () => {
  const f = await fixtures();
  const base = readGlb(await readFile(f.fox));
  const variants = {
    corrupt: (g) => { const bv = g.json.bufferViews[g.json.extensions[EXTENSION_NAME].clips[0].bufferView]; g.bin[bv.byteOffset + 100] ^= 0x55; return /DYMESH_CHECKSUM_MISMATCH|DYMESH_CORRUPT/; },
    outside: (g) => { g.json.bufferViews[g.json.extensions[EXTENSION_NAME].clips[0].bufferView].byteOffset = g.bin.length - 8; return /lies outside its buffer/; },
    frames: (g) => { g.json.extensions[EXTENSION_NAME].clips[0].frameCount = 84; g.json.extensions[EXTENSION_NAME].clips[0].duration = 83 / 24; return /frameCount 84, the stream has 83 frames/; },
    rate: (g) => { const c = g.json.extensions[EXTENSION_NAME].clips[0]; c.frameRate = [30, 1]; c.duration = 82 / 30; return /frameRate 30\/1, the stream's own is 24\/1/; },
    node: (g) => { g.json.extensions[EXTENSION_NAME].clips[0].primitives[0].node = 0; return /node 0 does not instantiate mesh 0/; },
    clips: (g) => { g.json.extensions[EXTENSION_NAME] = { clips: [] }; return /non-empty 'clips'/; },
  };
  for (const [name, make] of Object.entries(variants)) {
    const g = { json: structuredClone(base.json), bin: Buffer.from(base.bin) };
    const pattern = make(g);
    const bytes = writeGlb(g.json, g.bin);
    await assert.rejects(load(bytes, { options: { strict: true } }), (e) => e instanceof DymeshAnimationError && pattern.test(`${e.code} ${e.message}`), name);
    const warn = console.warn;
    console.warn = () => {};
    try {
      const gltf = await load(bytes);
      assert.equal(meshes(gltf).length, 1, `${name}: the scene still loads`);
      assert.ok(gltf.userData.dymesh.errors.length >= 1);
    } finally {
      console.warn = warn;
    }
  }
});

test('a morph-target fallback plays without the plugin and is left out with it', { skip }, async () => {
  const f = await fixtures();
  const bytes = await readFile(f.foxFallback);
  const ext = readGlb(bytes).json.extensions[EXTENSION_NAME];
  const fallbacks = ext.clips.map((c) => c.fallbackAnimation);
  assert.ok(fallbacks.every((i) => Number.isInteger(i)), 'every clip names its fallback');

  // Without the plugin: the fallback's weights animations, one per clip, on a morphed mesh.
  const plain = await load(bytes, { plugin: false });
  assert.deepEqual(plain.animations.map((c) => c.name), FOX.map((c) => c.name));
  const [plainMesh] = meshes(plain);
  const targets = plainMesh.geometry.morphAttributes.position?.length ?? 0;
  assert.ok(targets > 0 && targets <= 255, `${targets} morph targets`);
  const mixer = new THREE.AnimationMixer(plain.scene);
  mixer.clipAction(plain.animations[1]).play();
  mixer.update(0.3);
  assert.ok(plainMesh.morphTargetInfluences.some((w) => w !== 0), 'the fallback moves the mesh');

  // With it: the three extension clips only, and the fallback weights stay at 0 while a clip plays.
  const gltf = await load(bytes);
  assert.deepEqual(gltf.userData.dymesh.errors, []);
  assert.deepEqual(gltf.animations.map((c) => c.name), FOX.map((c) => c.name));
  assert.ok(gltf.animations.every((c) => c.userData.dymesh?.extension === EXTENSION_NAME));
  const [mesh] = meshes(gltf);
  const frames = await allFrames(f.foxClips[1].bytes);
  const m = new THREE.AnimationMixer(gltf.scene);
  m.clipAction(gltf.animations[1]).play();
  m.update(0);
  assert.ok((mesh.morphTargetInfluences ?? []).every((w) => w === 0), 'fallback weights at 0');
  const shown = mesh.geometry.attributes.position.array;
  assert.equal(maxDiff(shown, frames[0]), 0, 'the stream plays frame 0');
});

test('a file without the extension loads as without the plugin', { skip }, async () => {
  const bytes = await readFile(foxSource);
  const a = await load(bytes);
  const b = await load(bytes, { plugin: false });
  assert.equal(a.userData.dymesh, undefined);
  assert.deepEqual(a.animations.map((c) => [c.name, c.duration, c.tracks.length]), b.animations.map((c) => [c.name, c.duration, c.tracks.length]));
  const [ma] = meshes(a);
  const [mb] = meshes(b);
  assert.equal(ma.isSkinnedMesh, true);
  assert.equal(maxDiff(ma.geometry.attributes.position.array, mb.geometry.attributes.position.array), 0);
  let count = 0;
  a.scene.traverse(() => count++);
  let countB = 0;
  b.scene.traverse(() => countB++);
  assert.equal(count, countB, 'no objects added');
});
