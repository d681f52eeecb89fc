// DymeshMeshAnimation.js: a three.js GLTFLoader plugin for the glTF extension
// DYMESH_mesh_animation (docs/gltf-extension.md): each clip of the extension
// is a dymesh stream in a bufferView, bound to mesh primitives by group; the
// plugin decodes it with dymesh.js (wasm) and plays it on those primitives.
//
//   import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
//   import { DymeshMeshAnimationPlugin } from './three/DymeshMeshAnimation.js';
//   const loader = new GLTFLoader();
//   loader.register((parser) => new DymeshMeshAnimationPlugin(parser));
//   const gltf = await loader.loadAsync('fox.glb');
//   const mixer = new THREE.AnimationMixer(gltf.scene);
//   mixer.clipAction(gltf.animations.find((c) => c.name === 'Walk')).play();
//   // each frame: mixer.update(dt); renderer.render(scene, camera);
//
// How the mixer drives it: every extension clip becomes a THREE.AnimationClip
// (appended to gltf.animations, its name and `duration`) holding one
// two-component VectorKeyframeTrack `<driver uuid>.dymesh` with the keys
// (0 s: [0, 1]) and (duration: [duration, 1]) (LINEAR). Its target is a
// small Object3D (the clip's "driver", a child of gltf.scene) whose `dymesh`
// property has fromArray/toArray, so PropertyBinding hands it the mixed value
// [w * time, w] at every mixer.update(): the plugin recovers the clip's time
// as the ratio (exact also while an action fades, w < 1) and shows that time
// on the bound meshes at once. When the action stops, the mixer restores the
// original value [0, 0] and the meshes go back to their rest pose (and their
// skin, if the file kept one). Without a mixer, `gltf.userData.dymesh.clips[i]
// .update(time)` does the same (see DymeshAnimation below).
//
// Time: the AnimationClip's time tau (0 .. duration) is the extension's
// `t - start`; frame s = tau * numerator / denominator, clamped to
// [0, frameCount - 1], within 1e-6 of an integer taken as that integer; the
// meshes show frame floor(s) blended linearly with the next by s - floor(s).

import { AnimationClip, BufferAttribute, BufferGeometry, DynamicDrawUsage, InterpolateLinear, Object3D, VectorKeyframeTrack } from 'three';
import * as DymeshModule from '../dymesh.js';

export const EXTENSION_NAME = 'DYMESH_mesh_animation';

/** What the plugin refuses in the extension (a broken rule of the spec, a stream the decoder refuses). */
export class DymeshAnimationError extends Error {
  constructor(message, details = {}) {
    super(message, details.cause !== undefined ? { cause: details.cause } : undefined);
    this.name = 'DymeshAnimationError';
    /** Index of the clip in the extension's `clips`, or -1 for the extension object itself. */
    this.clip = details.clip ?? -1;
    /** The decoder's code (`'DYMESH_CORRUPT'`, ...) when the decoder refused the stream, else 'DYMESH_EXTENSION'. */
    this.code = details.cause?.code ?? 'DYMESH_EXTENSION';
  }
}

const SNAP = 1e-6;
let startCounter = 0;

function isIndex(x) {
  return Number.isInteger(x) && x >= 0;
}

function isLit(material) {
  const list = Array.isArray(material) ? material : [material];
  return list.some((m) => m && !m.isMeshBasicMaterial && !m.isLineBasicMaterial && !m.isPointsMaterial && !m.isSpriteMaterial && !m.flatShading);
}

/**
 * Which vertices share a normal: `rep[v]` is the first vertex with v's rest position and (cosine
 * above 0.999) its rest normal, as the file's normals were smooth there. Exported for the tests.
 */
export function weldMap(position, normal) {
  const n = position.count;
  const rep = new Int32Array(n);
  const seen = new Map();
  for (let i = 0; i < n; i++) {
    rep[i] = i;
    const key = `${position.getX(i)},${position.getY(i)},${position.getZ(i)}`;
    const list = seen.get(key);
    if (!list) { seen.set(key, [i]); continue; }
    for (const j of list) {
      const dot = normal.getX(i) * normal.getX(j) + normal.getY(i) * normal.getY(j) + normal.getZ(i) * normal.getZ(j);
      if (dot > 0.999) { rep[i] = j; break; }
    }
    if (rep[i] === i) list.push(i);
  }
  return rep;
}

/** One bound three.js mesh: its file geometry and the copy the clips write. */
class Target {
  constructor(mesh, options) {
    this.mesh = mesh;
    this.restGeometry = mesh.geometry;
    this.skinned = mesh.isSkinnedMesh === true;
    this.players = [];
    this.owner = null;
    const rest = mesh.geometry;
    const g = new BufferGeometry();
    g.name = rest.name;
    if (rest.index) g.setIndex(rest.index);
    for (const name of Object.keys(rest.attributes)) {
      if (name !== 'position' && name !== 'normal') g.setAttribute(name, rest.attributes[name]);
    }
    const p = rest.attributes.position;
    const positions = new Float32Array(3 * p.count);
    for (let i = 0; i < p.count; i++) {
      positions[3 * i] = p.getX(i);
      positions[3 * i + 1] = p.getY(i);
      positions[3 * i + 2] = p.getZ(i);
    }
    g.setAttribute('position', new BufferAttribute(positions, 3).setUsage(DynamicDrawUsage));
    const normal = rest.attributes.normal;
    const mode = options.normals ?? 'auto';
    this.computeNormals = mode === 'always' || (mode === 'auto' && normal !== undefined && isLit(mesh.material));
    if (this.computeNormals) {
      const normals = new Float32Array(3 * p.count);
      if (normal) for (let i = 0; i < p.count; i++) normals.set([normal.getX(i), normal.getY(i), normal.getZ(i)], 3 * i);
      this.restNormals = normals.slice();
      g.setAttribute('normal', new BufferAttribute(normals, 3).setUsage(DynamicDrawUsage));
      this.weld = normal ? weldMap(p, normal) : Int32Array.from({ length: p.count }, (_, i) => i);
      this.triangles = rest.index ? rest.index.array : Uint32Array.from({ length: p.count }, (_, i) => i);
      this.sums = new Float64Array(3 * p.count);
    } else if (normal) {
      g.setAttribute('normal', normal);
    }
    for (const group of rest.groups) g.addGroup(group.start, group.count, group.materialIndex);
    g.setDrawRange(rest.drawRange.start, rest.drawRange.count);
    g.userData = rest.userData;
    this.geometry = g;
  }

  /** Shows `frame` (a whole stream's positions) from output vertex `first` on. */
  write(frame, first) {
    const pos = this.geometry.attributes.position;
    pos.array.set(frame.subarray(3 * first, 3 * (first + pos.count)));
    pos.needsUpdate = true;
    if (this.computeNormals) this.normals();
    this.geometry.computeBoundingBox();
    this.geometry.computeBoundingSphere();
    if (this.mesh.geometry !== this.geometry) {
      this.mesh.geometry = this.geometry;
      if (this.skinned) this.mesh.isSkinnedMesh = false; // drawn in the node's space, without the skin
    }
  }

  /** Area-weighted vertex normals of the primitive's triangles, shared across welded vertices. */
  normals() {
    const p = this.geometry.attributes.position.array;
    const out = this.geometry.attributes.normal;
    const s = this.sums;
    const rep = this.weld;
    const t = this.triangles;
    s.fill(0);
    for (let i = 0; i + 2 < t.length; i += 3) {
      const a = 3 * t[i], b = 3 * t[i + 1], c = 3 * t[i + 2];
      const ux = p[b] - p[a], uy = p[b + 1] - p[a + 1], uz = p[b + 2] - p[a + 2];
      const vx = p[c] - p[a], vy = p[c + 1] - p[a + 1], vz = p[c + 2] - p[a + 2];
      const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      for (const v of [3 * rep[t[i]], 3 * rep[t[i + 1]], 3 * rep[t[i + 2]]]) {
        s[v] += nx; s[v + 1] += ny; s[v + 2] += nz;
      }
    }
    const n = out.array;
    for (let v = 0; v < out.count; v++) {
      const r = 3 * rep[v];
      const len = Math.hypot(s[r], s[r + 1], s[r + 2]);
      if (len > 0) {
        n[3 * v] = s[r] / len; n[3 * v + 1] = s[r + 1] / len; n[3 * v + 2] = s[r + 2] / len;
      } else {
        n[3 * v] = this.restNormals[3 * v]; n[3 * v + 1] = this.restNormals[3 * v + 1]; n[3 * v + 2] = this.restNormals[3 * v + 2];
      }
    }
    out.needsUpdate = true;
  }

  /** Back to the file's geometry (rest pose, morph targets, skin). */
  release() {
    this.mesh.geometry = this.restGeometry;
    if (this.skinned) this.mesh.isSkinnedMesh = true;
  }

  /** Gives the mesh to the playing clip started last, or back to the rest pose. */
  elect() {
    let best = null;
    for (const p of this.players) if (p.playing && (!best || p.startedAt > best.startedAt)) best = p;
    this.owner = best;
    if (best) best.show(this);
    else this.release();
  }
}

/**
 * One clip of the extension, bound to its meshes: `update(time)` shows the
 * clip at `time` seconds of the AnimationClip (0 .. duration, that is the
 * extension's t - start), `stop()` gives the meshes back to the rest pose
 * (or to another playing clip). The mixer calls these through the clip's
 * track; call them yourself to play without a mixer (not both on one clip).
 */
export class DymeshAnimation {
  constructor(index, def, decoder, bindings, clip) {
    this.index = index;
    this.name = clip.name;
    this.decoder = decoder;
    this.frameRate = { numerator: def.frameRate[0], denominator: def.frameRate[1] };
    this.start = def.start;
    this.frameCount = def.frameCount;
    this.duration = clip.duration;
    /** [{ target, mesh, first, count, binding }] */
    this.bindings = bindings;
    this.clip = clip;
    this.playing = false;
    this.startedAt = 0;
    this.time = null;
    /** The blended positions of the whole stream at `time` (3 per output vertex). */
    this.positions = new Float32Array(3 * decoder.vertexCount);
    this.slots = [{ frame: -1, data: new Float32Array(3 * decoder.vertexCount) }, { frame: -1, data: new Float32Array(3 * decoder.vertexCount) }];
    this.decodes = 0;
  }

  /** The frame position s (fractional) at `time` seconds of the clip. */
  frameAt(time) {
    let s = (time * this.frameRate.numerator) / this.frameRate.denominator;
    if (!(s > 0)) s = 0; // also NaN
    if (s > this.frameCount - 1) s = this.frameCount - 1;
    const r = Math.round(s);
    return Math.abs(s - r) < SNAP ? r : s;
  }

  /** Frame `f` decoded, from the two-frame cache when it is there. */
  frame(f, keep) {
    for (const slot of this.slots) if (slot.frame === f) return slot.data;
    const slot = this.slots[0].frame === keep ? this.slots[1] : this.slots[0];
    slot.frame = -1;
    this.decoder.decodeFrame(f, slot.data);
    this.decodes++;
    slot.frame = f;
    return slot.data;
  }

  /** Shows the clip at `time` seconds on its meshes (those it owns: the clip started last plays on a shared mesh). */
  update(time) {
    const s = this.frameAt(time);
    const f = Math.floor(s);
    const w = s - f;
    const a = this.frame(f, -1);
    if (w === 0) {
      this.positions.set(a);
    } else {
      const b = this.frame(f + 1, f);
      const out = this.positions;
      for (let i = 0; i < out.length; i++) out[i] = a[i] + (b[i] - a[i]) * w;
    }
    this.time = time;
    const starting = !this.playing;
    if (starting) {
      this.playing = true;
      this.startedAt = ++startCounter;
    }
    for (const b of this.bindings) {
      if (starting) b.target.elect();
      else if (b.target.owner === this) b.target.write(this.positions, b.first);
    }
    return this;
  }

  /** Writes this clip's current positions into `target` (its owner now). */
  show(target) {
    for (const b of this.bindings) if (b.target === target) target.write(this.positions, b.first);
  }

  /** Stops showing the clip: its meshes go back to the rest pose, or to the other clip playing on them. */
  stop() {
    if (!this.playing) return this;
    this.playing = false;
    this.time = null;
    for (const b of this.bindings) if (b.target.owner === this) b.target.elect();
    return this;
  }
}

/** The property the clip's track drives (PropertyBinding's fromArray/toArray form). */
class Driver {
  constructor(player) {
    this.player = player;
  }
  fromArray(array, offset = 0) {
    const v = array[offset];
    const w = array[offset + 1];
    if (w > 1e-9) this.player.update(v / w);
    else this.player.stop();
    return this;
  }
  toArray(array = [], offset = 0) {
    array[offset] = 0;
    array[offset + 1] = 0;
    return array;
  }
}

/**
 * The GLTFLoader plugin: `loader.register((parser) => new DymeshMeshAnimationPlugin(parser, options))`.
 * Options: `Dymesh` (the dymesh.js module to use; default ../dymesh.js),
 * `wasm`, `simd` (passed to Dymesh.decoder), `normals` ('auto': recompute
 * per frame when the primitive has NORMAL and a lit, smooth-shaded
 * material; 'always'; 'never'), `strict` (default false: a clip the plugin
 * refuses is left out, its error listed in gltf.userData.dymesh.errors and
 * logged with console.warn, and the rest of the asset loads; true: it fails
 * the load).
 */
export class DymeshMeshAnimationPlugin {
  constructor(parser, options = {}) {
    this.name = EXTENSION_NAME;
    this.parser = parser;
    this.options = options;
  }

  async afterRoot(gltf) {
    const json = this.parser.json;
    const ext = json.extensions?.[EXTENSION_NAME];
    if (ext === undefined) return;
    const state = { clips: [], errors: [] };
    gltf.userData.dymesh = state;
    const fail = (error) => {
      if (this.options.strict === true) throw error;
      state.errors.push(error);
      console.warn(`THREE.GLTFLoader: ${EXTENSION_NAME}: ${error.message}`);
    };
    if (!ext || !Array.isArray(ext.clips) || ext.clips.length === 0) {
      fail(new DymeshAnimationError(`${EXTENSION_NAME}: the extension object needs a non-empty 'clips' array`));
      return;
    }
    const targets = new Map();
    // A clip's morph-target fallback (its `fallbackAnimation`, docs/gltf-extension.md "Fallback") is
    // left out of gltf.animations once the clip itself loads: the stream plays instead, and the
    // fallback's weights stay at the mesh's default 0. A clip that fails keeps its fallback.
    const original = gltf.animations.length;
    const replaced = new Set();
    for (let i = 0; i < ext.clips.length; i++) {
      try {
        const player = await this.loadClip(i, ext.clips[i], gltf, targets);
        state.clips.push(player);
        gltf.animations.push(player.clip);
        if (isIndex(ext.clips[i].fallbackAnimation)) replaced.add(ext.clips[i].fallbackAnimation);
      } catch (e) {
        fail(e instanceof DymeshAnimationError ? e : new DymeshAnimationError(`clip ${i}: ${e.message}`, { clip: i, cause: e }));
      }
    }
    for (let i = original - 1; i >= 0; i--) if (replaced.has(i)) gltf.animations.splice(i, 1);
  }

  async loadClip(index, def, gltf, targets) {
    const json = this.parser.json;
    const label = `clip ${index}${typeof def?.name === 'string' ? ` '${def.name}'` : ''}`;
    const refuse = (why, cause) => new DymeshAnimationError(`${label}: ${why}`, { clip: index, cause });
    if (!def || typeof def !== 'object') throw refuse('not an object');
    const bv = json.bufferViews?.[def.bufferView];
    if (!isIndex(def.bufferView) || !bv) throw refuse(`bufferView ${def.bufferView} does not exist`);
    const buffer = json.buffers?.[bv.buffer];
    const begin = bv.byteOffset ?? 0;
    if (!buffer || !isIndex(begin) || !isIndex(bv.byteLength) || begin + bv.byteLength > buffer.byteLength) {
      throw refuse(`bufferView ${def.bufferView} lies outside its buffer`);
    }
    const rate = def.frameRate;
    if (!Array.isArray(rate) || rate.length !== 2 || !rate.every((x) => Number.isInteger(x) && x >= 1)) {
      throw refuse(`frameRate must be two integers >= 1, not ${JSON.stringify(rate)}`);
    }
    if (typeof def.start !== 'number' || !Number.isFinite(def.start)) throw refuse("'start' must be a number");
    if (!Number.isInteger(def.frameCount) || def.frameCount < 1) throw refuse("'frameCount' must be an integer >= 1");
    if (typeof def.duration !== 'number' || !(def.duration >= 0)) throw refuse("'duration' must be a number >= 0");
    const expected = ((def.frameCount - 1) * rate[1]) / rate[0];
    if (Math.abs(def.duration - expected) > 1e-4 * Math.max(1, expected)) {
      throw refuse(`duration ${def.duration} s is not (frameCount - 1) / frameRate = ${expected} s`);
    }
    if (!Array.isArray(def.primitives) || def.primitives.length === 0) throw refuse("'primitives' must be a non-empty array");

    const bytes = await this.parser.getDependency('bufferView', def.bufferView);
    if (bytes.byteLength !== bv.byteLength) throw refuse(`bufferView ${def.bufferView}: ${bytes.byteLength} bytes in the buffer, ${bv.byteLength} stated`);
    const Dymesh = this.options.Dymesh ?? DymeshModule;
    let decoder;
    try {
      decoder = await Dymesh.decoder(new Uint8Array(bytes), { wasm: this.options.wasm, simd: this.options.simd });
    } catch (e) {
      throw refuse(`the decoder refuses the stream: ${e.message}`, e);
    }
    if (decoder.frameCount !== def.frameCount) throw refuse(`frameCount ${def.frameCount}, the stream has ${decoder.frameCount} frames`);
    const own = decoder.frameRate;
    if (own && own.numerator * rate[1] !== own.denominator * rate[0]) {
      throw refuse(`frameRate ${rate[0]}/${rate[1]}, the stream's own is ${own.numerator}/${own.denominator}`);
    }

    const bindings = [];
    for (let k = 0; k < def.primitives.length; k++) {
      const b = def.primitives[k];
      const where = `binding ${k} (mesh ${b?.mesh}, primitive ${b?.primitive}, group ${b?.group}, node ${b?.node})`;
      if (!b || !isIndex(b.mesh) || !isIndex(b.primitive) || !isIndex(b.group) || !isIndex(b.node)) throw refuse(`${where}: mesh, primitive, group and node must be indices`);
      const primDef = json.meshes?.[b.mesh]?.primitives?.[b.primitive];
      if (!primDef) throw refuse(`${where}: no such mesh primitive`);
      const nodeDef = json.nodes?.[b.node];
      if (!nodeDef || nodeDef.mesh !== b.mesh) throw refuse(`${where}: node ${b.node} does not instantiate mesh ${b.mesh}`);
      const group = decoder.groups[b.group];
      if (!group) throw refuse(`${where}: the stream has ${decoder.groups.length} group(s)`);
      const count = json.accessors?.[primDef.attributes?.POSITION]?.count;
      if (group.vertices.count !== count) {
        throw refuse(`${where}: group ${b.group}${group.name ? ` '${group.name}'` : ''} has ${group.vertices.count} vertices, the primitive's POSITION has ${count} (the extension's Vertices rule)`);
      }
      if (!decoder.keepsOrder && decoder.groups.length > 1) {
        throw refuse(`${where}: the stream reordered its vertices (no KEEPS_ORDER), so its groups are not the primitives' vertices (the extension's Vertices rule)`);
      }
      const mesh = await this.findMesh(b);
      if (!mesh) throw refuse(`${where}: no three.js mesh of that primitive under node ${b.node}`);
      if (mesh.geometry.attributes.position?.count !== count) throw refuse(`${where}: the loaded geometry has ${mesh.geometry.attributes.position?.count} vertices, POSITION ${count}`);
      if (bindings.some((x) => x.mesh === mesh)) throw refuse(`${where}: the primitive is bound twice in one clip`);
      let target = targets.get(mesh);
      if (!target) {
        target = new Target(mesh, this.options);
        targets.set(mesh, target);
      }
      bindings.push({ target, mesh, first: group.vertices.start, count, binding: b });
    }

    const name = typeof def.name === 'string' ? def.name : `dymesh_${index}`;
    const driverObject = new Object3D();
    driverObject.name = `DYMESH_clip_${index}`;
    const times = def.frameCount > 1 ? [0, def.duration] : [0];
    const values = def.frameCount > 1 ? [0, 1, def.duration, 1] : [0, 1];
    const track = new VectorKeyframeTrack(`${driverObject.uuid}.dymesh`, times, values, InterpolateLinear);
    const clip = new AnimationClip(name, def.duration, [track]);
    clip.userData.dymesh = { extension: EXTENSION_NAME, clip: index };
    const player = new DymeshAnimation(index, def, decoder, bindings, clip);
    driverObject.dymesh = new Driver(player);
    player.driver = driverObject;
    if (gltf.scene) gltf.scene.add(driverObject);
    for (const b of bindings) b.target.players.push(player);
    return player;
  }

  /** The Mesh of binding `b`: the node's object itself (one primitive) or its child (several). */
  async findMesh(b) {
    const parser = this.parser;
    const node = await parser.getDependency('node', b.node);
    const candidates = [node, ...node.children];
    for (const o of candidates) {
      const a = parser.associations.get(o);
      if (o.isMesh && a && a.meshes === b.mesh && a.primitives === b.primitive) return o;
    }
    return null;
  }
}

/** The clips of a loaded file (gltf.userData.dymesh.clips), [] without the extension. */
export function dymeshAnimations(gltf) {
  return gltf?.userData?.dymesh?.clips ?? [];
}

export default DymeshMeshAnimationPlugin;
