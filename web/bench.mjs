// Throughput of the wasm decoder in Node.js, SIMD128 and portable builds,
// against meshoptimizer's own wasm decodeVertexBuffer (npm `meshoptimizer`,
// a devDependency: `npm install` first) on the same animation, in one run.
//
//   node bench.mjs FILE.dym ORIGINAL.pc2 [--repeats N] [--json]
//
// e.g. with chicken (BENCHMARKS.md, "wasm decoder"):
//   dymesh encode chicken.obj chicken.pc2 --kg 0.1 -o /tmp/chicken.dym
//   node bench.mjs /tmp/chicken.dym chicken.pc2
//
// dymesh: `decodeFrame(f, out)` of every frame into one reused Float32Array
// (the API a player calls: the decode and the copy out of wasm memory, as
// meshopt's decodeVertexBuffer copies its output out of its memory), and,
// as a separate "zero-copy" row, `decodeFrameView(f)` (the decode only: a
// view of the module's output, valid until the next call); one random
// frame, the median of 2,000 single decodes, against the per-frame average
// of the best pass; setup (`Dymesh.decoder(bytes)`: header, CRCs, chunk
// decoding, the triangles), best of 5.
//
// Every timed pass decodes all frames once; the passes of all rows take
// turns, round after round (N rounds), and each row keeps its best pass, so
// that a change of load on a shared machine hits every row alike; each row
// has its best wall time and its best CPU time (the process's own, which
// leaves out the waits for a core on a loaded machine).
//
// meshoptimizer: each original frame quantised over the animation's bounding
// box (as bench/src/lib.rs's Quantised: 16 bits, and the finest grid whose KG
// error is still at least dymesh's: "equal or larger KG error"), encoded by
// MeshoptEncoder.encodeVertexBuffer as [x, y, z, 0] u16 (stride 8), plain or
// as wrapping differences to the previous frame. Decoding is
// MeshoptDecoder.decodeVertexBuffer into one reused buffer, the prefix sum
// for deltas, and the dequantisation to the same Float32Array output
// ("f32 out"), or only the first two ("codec only"). MeshoptDecoder picks its
// SIMD build where the engine has SIMD128.
import { readFileSync } from 'node:fs';
import os from 'node:os';
import * as Dymesh from './dymesh.js';

const args = process.argv.slice(2);
const flag = (name) => {
  const i = args.indexOf(name);
  if (i < 0) return undefined;
  const [, value] = args.splice(i, 2);
  return value;
};
const json = args.includes('--json');
if (json) args.splice(args.indexOf('--json'), 1);
const repeats = Number(flag('--repeats') ?? 20);
const [dymPath, pc2Path] = args;
if (!dymPath || !pc2Path || !(repeats >= 1)) {
  console.error('usage: node bench.mjs FILE.dym ORIGINAL.pc2 [--repeats N] [--json]');
  process.exit(2);
}

const now = () => performance.now();
const median = (xs) => {
  const s = xs.slice().sort((a, b) => a - b);
  return s[s.length >> 1];
};

/** The PC2 point cache: frames of x, y, z f32 per point. */
function readPc2(path) {
  const b = readFileSync(path);
  if (b.toString('latin1', 0, 11) !== 'POINTCACHE2') throw new Error(`${path}: not a PC2 file`);
  const v = b.readInt32LE(16);
  const frames = b.readInt32LE(28);
  const positions = new Float32Array(v * frames * 3);
  for (let i = 0; i < positions.length; i++) positions[i] = b.readFloatLE(32 + 4 * i);
  return { vertices: v, frames, positions };
}

/** KG error in percent (encoder/src/metrics.rs's kg_error): frame-major arrays. */
function kgError(anim, decoded) {
  const { vertices: v, frames, positions: a } = anim;
  let den = 0;
  for (let f = 0; f < frames; f++) {
    const c = [0, 0, 0];
    for (let i = 0; i < v; i++) for (let k = 0; k < 3; k++) c[k] += a[(f * v + i) * 3 + k];
    for (let k = 0; k < 3; k++) c[k] /= v;
    for (let i = 0; i < v; i++) for (let k = 0; k < 3; k++) den += (a[(f * v + i) * 3 + k] - c[k]) ** 2;
  }
  let sq = 0;
  for (let i = 0; i < a.length; i++) sq += (a[i] - decoded[i]) ** 2;
  return (100 * Math.sqrt(sq)) / Math.max(Math.sqrt(den), 1e-300);
}

// ---- dymesh ------------------------------------------------------------------
const file = new Uint8Array(readFileSync(dymPath));
const anim = readPc2(pc2Path);
const rows = [];
// The timed passes: { row, pass, codecOnly? }, run in turns at the end.
const timed = [];
// The dymesh rows' random-frame measurements, run after the rounds.
const randoms = [];
let dymeshKg = null;
for (const build of ['simd', 'portable']) {
  const options = { wasm: new URL(build === 'simd' ? './dymesh-simd.wasm' : './dymesh.wasm', import.meta.url) };
  await Dymesh.init(options);
  let d = null;
  let setup = Infinity;
  for (let i = 0; i < 5; i++) {
    const s = now();
    d = await Dymesh.decoder(file, options);
    setup = Math.min(setup, now() - s);
  }
  const { vertexCount: v, frameCount: frames } = d;
  if (v !== anim.vertices || frames !== anim.frames) throw new Error('the .dym is not of this PC2 animation');
  const out = new Float32Array(3 * v);
  const all = () => {
    for (let f = 0; f < frames; f++) d.decodeFrame(f, out);
  };
  const allViews = () => {
    for (let f = 0; f < frames; f++) d.decodeFrameView(f);
  };
  all();
  allViews();
  // One random frame, after the rounds (the module has tiered up by then).
  const randomFrame = () => {
    let seed = 1;
    const random = [];
    for (let i = 0; i < 2000; i++) {
      seed = (Math.imul(seed, 1103515245) + 12345) >>> 0;
      const f = seed % frames;
      const s = now();
      d.decodeFrame(f, out);
      random.push(now() - s);
    }
    return 1e3 * median(random);
  };
  if (dymeshKg === null && d.keepsOrder) {
    const decoded = new Float32Array(anim.positions.length);
    for (let f = 0; f < frames; f++) decoded.set(d.decodeFrame(f, out), f * 3 * v);
    dymeshKg = kgError(anim, decoded);
  }
  const name = `dymesh wasm ${build === 'simd' ? 'SIMD128' : 'portable'}`;
  const row = {
    codec: name,
    bytes: file.length,
    kg: dymeshKg,
    codecOnlyMvfs: null,
    randomUs: null,
    setupMs: setup,
    memoryBytes: d.workBytes,
  };
  rows.push(row);
  timed.push({ row, pass: all });
  randoms.push({ row, randomFrame });
  const view = { ...row, codec: `${name} zero-copy (decodeFrameView)`, randomUs: null, setupMs: null, memoryBytes: null };
  rows.push(view);
  timed.push({ row: view, pass: allViews });
}

// ---- meshoptimizer -------------------------------------------------------------
let meshopt = null;
try {
  meshopt = await import('meshoptimizer');
} catch {
  console.error('meshoptimizer is not installed (npm install in web/): dymesh only');
}

/** bench/src/lib.rs's Quantised. */
function quantise(bits) {
  const { vertices: v, frames, positions: p } = anim;
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < p.length; i += 3) {
    for (let k = 0; k < 3; k++) {
      lo[k] = Math.min(lo[k], p[i + k]);
      hi[k] = Math.max(hi[k], p[i + k]);
    }
  }
  const levels = 2 ** bits - 1;
  const step = [1, 1, 1].map((s, k) => (hi[k] > lo[k] ? Math.fround(Math.fround(hi[k] - lo[k]) / levels) : 1));
  const q = new Uint16Array(p.length);
  for (let i = 0; i < p.length; i++) {
    const k = i % 3;
    q[i] = Math.min(Math.max(Math.round((p[i] - lo[k]) / step[k]), 0), levels);
  }
  const origin = lo.map(Math.fround);
  const deq = new Float32Array(p.length);
  for (let i = 0; i < p.length; i++) deq[i] = Math.fround(origin[i % 3] + Math.fround(step[i % 3] * q[i]));
  return { bits, v, frames, q, origin, step, kg: kgError(anim, deq) };
}

/** acc += d, wrapping (Uint16Array stores wrap). */
function prefixSum(acc, d) {
  for (let i = 0; i < acc.length; i++) acc[i] = acc[i] + d[i];
}

/** [x, y, z, 0] u16 grid values to x, y, z f32 positions, `origin + step * q`. */
function dequantise(q, out, origin, step) {
  const [ox, oy, oz] = origin;
  const [sx, sy, sz] = step;
  for (let i = 0, j = 0; i < out.length; i += 3, j += 4) {
    out[i] = ox + sx * q[j];
    out[i + 1] = oy + sy * q[j + 1];
    out[i + 2] = oz + sz * q[j + 2];
  }
}

if (meshopt) {
  const { MeshoptEncoder, MeshoptDecoder } = meshopt;
  await MeshoptEncoder.ready;
  await MeshoptDecoder.ready;
  const grids = [quantise(16)];
  if (dymeshKg !== null) {
    for (let bits = 15; bits >= 8; bits--) {
      const g = quantise(bits);
      if (g.kg >= dymeshKg) {
        grids.push(g);
        break;
      }
    }
  }
  for (const g of grids) {
    const { v, frames, q } = g;
    for (const delta of [false, true]) {
      const encoded = [];
      const vb = new Uint16Array(4 * v);
      for (let f = 0; f < frames; f++) {
        for (let i = 0; i < v; i++) {
          for (let k = 0; k < 3; k++) {
            const j = (f * v + i) * 3 + k;
            vb[4 * i + k] = delta && f > 0 ? q[j] - q[j - 3 * v] : q[j];
          }
        }
        encoded.push(MeshoptEncoder.encodeVertexBuffer(new Uint8Array(vb.buffer), v, 8));
      }
      const frame = new Uint8Array(8 * v);
      const words = new Uint16Array(frame.buffer);
      const acc = new Uint16Array(4 * v);
      const out = new Float32Array(3 * v);
      const decode = (f32) => () => {
        for (let f = 0; f < frames; f++) {
          MeshoptDecoder.decodeVertexBuffer(frame, v, 8, encoded[f]);
          let cur = words;
          if (delta) {
            if (f === 0) acc.set(words);
            else prefixSum(acc, words);
            cur = acc;
          }
          if (f32) dequantise(cur, out, g.origin, g.step);
        }
      };
      decode(true)();
      const row = {
        codec: `meshopt ${g.bits}-bit ${delta ? 'delta' : 'plain'}`,
        bytes: encoded.reduce((n, e) => n + e.length, 0),
        kg: g.kg,
        randomUs: null,
        setupMs: null,
        memoryBytes: null,
      };
      rows.push(row);
      timed.push({ row, pass: decode(true) }, { row, pass: decode(false), codecOnly: true });
    }
  }
}

// meshopt's own float path: the exponential filter (EXT_meshopt_compression's
// EXPONENTIAL), whose decoder writes the f32 positions itself, in wasm, with
// one exponent per component and frame (SharedComponent) or per vertex
// (SharedVector): the finest mantissa whose KG error is still at least
// dymesh's, and for reference the next finer one (below dymesh's error).
if (meshopt && dymeshKg !== null) {
  const { MeshoptEncoder, MeshoptDecoder } = meshopt;
  const { vertices: v, frames, positions } = anim;
  const encodeAll = (bits, mode) => {
    const encoded = [];
    for (let f = 0; f < frames; f++) {
      const frame = positions.subarray(f * 3 * v, (f + 1) * 3 * v);
      const filtered = MeshoptEncoder.encodeFilterExp(frame, v, 12, bits, mode);
      encoded.push(MeshoptEncoder.encodeVertexBuffer(filtered, v, 12));
    }
    return encoded;
  };
  const out = new Uint8Array(12 * v);
  const decodeAll = (encoded, all) => {
    for (let f = 0; f < frames; f++) {
      MeshoptDecoder.decodeVertexBuffer(out, v, 12, encoded[f], 'EXPONENTIAL');
      if (all) all.set(new Float32Array(out.buffer), f * 3 * v);
    }
  };
  const measure = (bits, mode, note) => {
    const encoded = encodeAll(bits, mode);
    const all = new Float32Array(positions.length);
    decodeAll(encoded, all);
    const kg = kgError(anim, all);
    const row = {
      codec: `meshopt exp ${mode} ${bits}-bit${note}`,
      bytes: encoded.reduce((n, e) => n + e.length, 0),
      kg,
      codecOnlyMvfs: null,
      randomUs: null,
      setupMs: null,
      memoryBytes: null,
    };
    return { row, pass: () => decodeAll(encoded) };
  };
  for (const mode of ['SharedComponent', 'SharedVector']) {
    for (let bits = 8; bits <= 23; bits++) {
      const finer = measure(bits + 1, mode, ' (KG below dymesh: reference only)');
      if (finer.row.kg >= dymeshKg) continue;
      const at = measure(bits, mode, '');
      rows.push(at.row, finer.row);
      timed.push(at, finer);
      break;
    }
  }
}

// The rounds: every pass once per round, in turn.
// A pass's wall time, and its CPU time (process.cpuUsage: the time the
// process ran, which leaves out the time it waited for a core while other
// work had it; the figure to compare on a loaded machine).
for (const t of timed) {
  t.best = Infinity;
  t.bestCpu = Infinity;
}
for (let r = 0; r < repeats; r++) {
  for (const t of timed) {
    const c = process.cpuUsage();
    const s = now();
    t.pass();
    t.best = Math.min(t.best, now() - s);
    const u = process.cpuUsage(c);
    t.bestCpu = Math.min(t.bestCpu, (u.user + u.system) / 1e3);
  }
}
for (const { row, randomFrame } of randoms) row.randomUs = randomFrame();
for (const { row, best: ms, bestCpu: cpuMs, codecOnly } of timed) {
  if (codecOnly) {
    row.codecOnlyMvfs = (anim.vertices * anim.frames) / ms / 1e3;
  } else {
    Object.assign(row, {
      ms,
      cpuMs,
      mvfs: (anim.vertices * anim.frames) / ms / 1e3,
      fps: (1e3 * anim.frames) / ms,
      averageUs: (1e3 * ms) / anim.frames,
    });
  }
}

const machine = `${os.cpus().length} x ${os.cpus()[0]?.model ?? '?'}, Node.js ${process.version}, load ${os
  .loadavg()
  .map((x) => x.toFixed(2))
  .join(' ')}`;
if (json) {
  console.log(JSON.stringify({ machine, repeats, vertices: anim.vertices, frames: anim.frames, rows }, null, 2));
} else {
  const simd = rows[0];
  const f = (x, d) => (x === null ? '' : x.toFixed(d));
  console.log(`${anim.vertices} vertices x ${anim.frames} frames; best of ${repeats} rounds (every row's pass once a round, in turn); ${machine}`);
  console.log('| codec | bytes | KG % | all frames ms | M vf/s (f32 out) | frames/s | M vf/s codec only | dymesh SIMD128 speed / this | CPU ms | the same in CPU time |');
  console.log('|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|');
  for (const r of rows) {
    console.log(`| ${r.codec} | ${r.bytes} | ${f(r.kg, 4)} | ${f(r.ms, 3)} | ${f(r.mvfs, 1)} | ${f(r.fps, 0)} | ${f(r.codecOnlyMvfs, 1)} | ${f(r.ms / simd.ms, 2)} | ${f(r.cpuMs, 3)} | ${f(r.cpuMs / simd.cpuMs, 2)} |`);
  }
  for (const r of rows.filter((x) => x.randomUs !== null)) {
    console.log(`${r.codec}: setup ${f(r.setupMs, 2)} ms, random frame ${f(r.randomUs, 2)} us median against ${f(r.averageUs, 2)} us average (${f(r.randomUs / r.averageUs, 2)}), working memory ${r.memoryBytes} bytes`);
  }
}
