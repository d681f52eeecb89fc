#!/usr/bin/env node
// Builds a DYMESH_mesh_animation glb (docs/gltf-extension.md) from a glb and
// .dym streams made by the CLI (`dymesh encode in.glb --animation N -o
// clipN.dym`), for the plugin's tests while `dymesh encode in.glb -o out.glb`
// does not exist yet. It appends each stream to the BIN chunk as a bufferView
// (4-byte aligned), writes the clips (name: the source animation N's name;
// frameRate, start, frameCount, duration: the stream's own, read with
// web/dymesh.js) and the bindings, lists the extension in extensionsUsed,
// and (without --keep-skin) removes the bound nodes' skins, the primitives'
// JOINTS_n/WEIGHTS_n and the animation channels the clips replace (the
// bound nodes' transforms and weights, the removed skins' joints), dropping
// animations left without channels.
//
//   node make-extension-glb.mjs IN.glb -o OUT.glb --clip N=clipN.dym ...
//        [--bind MESH:PRIMITIVE:GROUP:NODE ...] [--keep-skin]
//   node make-extension-glb.mjs --prepare-local IN.glb -o OUT.glb --node NODE
//
// --bind defaults to 0:0:0:1 (Fox.glb: mesh 0, primitive 0, group 0, node 1).
// The CLI encodes world-space positions; the extension wants the node's local
// space, so the bound node's world transform must be the identity (it is in
// Fox.glb). --prepare-local makes such an input: it clears the transforms of
// NODE and its ancestors and drops the channels that move them.
import { readFile, writeFile } from 'node:fs/promises';
import * as Dymesh from '../dymesh.js';

export function readGlb(bytes) {
  const b = Buffer.from(bytes);
  if (b.readUInt32LE(0) !== 0x46546c67 || b.readUInt32LE(4) !== 2) throw new Error('not a glTF 2.0 binary');
  let offset = 12;
  let json = null;
  let bin = Buffer.alloc(0);
  while (offset < b.length) {
    const length = b.readUInt32LE(offset);
    const type = b.readUInt32LE(offset + 4);
    const chunk = b.subarray(offset + 8, offset + 8 + length);
    if (type === 0x4e4f534a) json = JSON.parse(chunk.toString('utf8'));
    else if (type === 0x004e4942) bin = Buffer.from(chunk);
    offset += 8 + length;
  }
  return { json, bin };
}

export function writeGlb(json, bin) {
  const pad = (buf, byte) => Buffer.concat([buf, Buffer.alloc((4 - (buf.length % 4)) % 4, byte)]);
  const j = pad(Buffer.from(JSON.stringify(json), 'utf8'), 0x20);
  const parts = [Buffer.alloc(12), Buffer.alloc(8), j];
  const hasBin = bin && bin.length > 0;
  const b = hasBin ? pad(bin, 0) : null;
  if (hasBin) parts.push(Buffer.alloc(8), b);
  const total = 12 + 8 + j.length + (hasBin ? 8 + b.length : 0);
  parts[0].writeUInt32LE(0x46546c67, 0);
  parts[0].writeUInt32LE(2, 4);
  parts[0].writeUInt32LE(total, 8);
  parts[1].writeUInt32LE(j.length, 0);
  parts[1].writeUInt32LE(0x4e4f534a, 4);
  if (hasBin) {
    parts[3].writeUInt32LE(b.length, 0);
    parts[3].writeUInt32LE(0x004e4942, 4);
  }
  return Buffer.concat(parts);
}

function parents(json) {
  const parent = new Map();
  (json.nodes ?? []).forEach((n, i) => (n.children ?? []).forEach((c) => parent.set(c, i)));
  return parent;
}

/** Drops the channels for which `drop(channel)` holds, then the animations left empty (samplers renumbered). */
function dropChannels(json, drop) {
  if (!json.animations) return;
  json.animations = json.animations
    .map((a) => {
      const channels = a.channels.filter((c) => !drop(c));
      const used = [...new Set(channels.map((c) => c.sampler))];
      return { ...a, channels: channels.map((c) => ({ ...c, sampler: used.indexOf(c.sampler) })), samplers: used.map((s) => a.samplers[s]) };
    })
    .filter((a) => a.channels.length > 0);
  if (json.animations.length === 0) delete json.animations;
}

/** Clears the transforms of `node` and its ancestors and drops the channels that move them. */
export function prepareLocal(json, node) {
  const parent = parents(json);
  const chain = new Set();
  for (let n = node; n !== undefined; n = parent.get(n)) chain.add(n);
  for (const n of chain) for (const k of ['translation', 'rotation', 'scale', 'matrix']) delete json.nodes[n][k];
  dropChannels(json, (c) => chain.has(c.target.node) && c.target.path !== 'weights');
  return json;
}

/**
 * The extension file: `clips` [{ animation, bytes }], `bindings` [{ mesh, primitive, group, node }].
 * Returns { json, bin }.
 */
export async function makeExtension({ json, bin }, clips, bindings, { keepSkin = false } = {}) {
  json = structuredClone(json);
  let data = Buffer.from(bin);
  const out = [];
  for (const { animation, bytes } of clips) {
    const d = await Dymesh.decoder(bytes);
    if (!d.frameRate) throw new Error(`clip of animation ${animation}: the stream has no time base`);
    for (const b of bindings) {
      const count = json.accessors[json.meshes[b.mesh].primitives[b.primitive].attributes.POSITION].count;
      if (d.groups[b.group]?.vertices.count !== count) {
        throw new Error(`animation ${animation}: group ${b.group} has ${d.groups[b.group]?.vertices.count} vertices, mesh ${b.mesh} primitive ${b.primitive} ${count}`);
      }
    }
    data = Buffer.concat([data, Buffer.alloc((4 - (data.length % 4)) % 4)]);
    json.bufferViews.push({ buffer: 0, byteOffset: data.length, byteLength: bytes.length, name: `dymesh clip ${out.length}` });
    data = Buffer.concat([data, Buffer.from(bytes)]);
    const { numerator, denominator } = d.frameRate;
    out.push({
      name: json.animations?.[animation]?.name ?? `animation ${animation}`,
      bufferView: json.bufferViews.length - 1,
      frameRate: [numerator, denominator],
      start: d.startTime ?? 0,
      frameCount: d.frameCount,
      duration: ((d.frameCount - 1) * denominator) / numerator,
      primitives: bindings.map((b) => ({ ...b })),
    });
  }
  json.buffers[0].byteLength = data.length;
  json.extensions = { ...json.extensions, DYMESH_mesh_animation: { clips: out } };
  json.extensionsUsed = [...new Set([...(json.extensionsUsed ?? []), 'DYMESH_mesh_animation'])];
  if (!keepSkin) {
    const bound = new Set(bindings.map((b) => b.node));
    const joints = new Set();
    for (const n of bound) {
      const node = json.nodes[n];
      if (node.skin !== undefined) {
        for (const j of json.skins[node.skin].joints) joints.add(j);
        delete node.skin;
      }
    }
    for (const b of bindings) {
      const attrs = json.meshes[b.mesh].primitives[b.primitive].attributes;
      for (const k of Object.keys(attrs)) if (/^(JOINTS|WEIGHTS)_\d+$/.test(k)) delete attrs[k];
    }
    const stillSkinned = (json.nodes ?? []).some((n) => n.skin !== undefined);
    if (!stillSkinned) delete json.skins;
    dropChannels(json, (c) => bound.has(c.target.node) || (!stillSkinned && joints.has(c.target.node) && c.target.path !== 'weights'));
  }
  return { json, bin: data };
}

async function main(argv) {
  const args = { clips: [], bindings: [], keepSkin: false, input: null, output: null, prepare: false, node: null };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '-o') args.output = argv[++i];
    else if (a === '--keep-skin') args.keepSkin = true;
    else if (a === '--prepare-local') args.prepare = true;
    else if (a === '--node') args.node = Number(argv[++i]);
    else if (a === '--clip') {
      const [n, path] = argv[++i].split(/=(.*)/);
      args.clips.push({ animation: Number(n), path });
    } else if (a === '--bind') {
      const [mesh, primitive, group, node] = argv[++i].split(':').map(Number);
      args.bindings.push({ mesh, primitive, group, node });
    } else args.input = a;
  }
  if (!args.input || !args.output) throw new Error('usage: make-extension-glb.mjs IN.glb -o OUT.glb --clip N=clip.dym ... [--bind M:P:G:N ...] [--keep-skin] | --prepare-local IN.glb -o OUT.glb --node N');
  const glb = readGlb(await readFile(args.input));
  if (args.prepare) {
    await writeFile(args.output, writeGlb(prepareLocal(glb.json, args.node ?? 0), glb.bin));
    return;
  }
  const clips = [];
  for (const c of args.clips) clips.push({ animation: c.animation, bytes: new Uint8Array(await readFile(c.path)) });
  if (args.bindings.length === 0) args.bindings.push({ mesh: 0, primitive: 0, group: 0, node: 1 });
  const made = await makeExtension(glb, clips, args.bindings, { keepSkin: args.keepSkin });
  await writeFile(args.output, writeGlb(made.json, made.bin));
  for (const c of made.json.extensions.DYMESH_mesh_animation.clips) {
    console.log(`${args.output}: clip '${c.name}' ${c.frameCount} frames at ${c.frameRate.join('/')} fps, ${c.duration.toFixed(4)} s`);
  }
}

if (import.meta.url === `file://${process.argv[1]}`) {
  main(process.argv.slice(2)).catch((e) => {
    console.error(`make-extension-glb: ${e.message}`);
    process.exit(1);
  });
}
