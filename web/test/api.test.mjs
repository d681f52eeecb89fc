// The API beyond the manifest: groups and frame rates as a player reads
// them, normals, the choice of build and the ways to load the module, and
// the SIMD and portable builds agreeing on every frame at every level of
// detail.
import test from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as Dymesh from '../dymesh.js';
import DymeshDefault from '../dymesh.js';
import { BUILDS, open, vectors } from './vectors.mjs';

const byName = (name) => vectors().find((v) => v.name === name).bytes;

test('groups and frame rate of parts-groups-24fps', async () => {
  const d = await Dymesh.decoder(byName('parts-groups-24fps.dym'));
  assert.deepEqual(d.frameRate, { numerator: 24, denominator: 1 });
  assert.equal(d.startTime, 0);
  assert.equal(d.duration, 9 / 24);
  assert.equal(d.frameTime(3), 3 / 24);
  assert.deepEqual(
    d.groups.map((g) => g.name),
    ['sheet — waving', 'cube 1', 'cube 2', 'cube 3'],
  );
  // The groups partition the vertices and the triangles in order, and each
  // group's triangles use its own vertices (the file keeps the order).
  let v = 0;
  let t = 0;
  for (const g of d.groups) {
    assert.equal(g.vertices.start, v);
    assert.equal(g.triangles.start, t);
    v += g.vertices.count;
    t += g.triangles.count;
    const corners = d.triangles.subarray(3 * g.triangles.start, 3 * (g.triangles.start + g.triangles.count));
    for (const c of corners) assert.ok(c >= g.vertices.start && c < g.vertices.start + g.vertices.count);
  }
  assert.equal(v, d.vertexCount);
  assert.equal(t, d.triangleCount);
});

test('an NTSC rate, a file without a time base, a reordered file without vertex ranges', async () => {
  const w = await Dymesh.decoder(byName('weld-seams.dym'));
  assert.deepEqual(w.frameRate, { numerator: 30000, denominator: 1001 });
  assert.equal(w.duration, ((w.frameCount - 1) * 1001) / 30000);
  const plain = await Dymesh.decoder(byName('tube-cube-keep.dym'));
  assert.equal(plain.frameRate, null);
  assert.equal(plain.startTime, null);
  assert.equal(plain.duration, null);
  assert.equal(plain.frameTime(0), null);
  assert.deepEqual(plain.groups, [
    { name: '', vertices: { start: 0, count: plain.vertexCount }, triangles: { start: 0, count: plain.triangleCount } },
  ]);
  const r = await Dymesh.decoder(byName('parts-groups-reorder.dym'));
  assert.equal(r.keepsOrder, false);
  assert.deepEqual(r.groups.map((g) => g.vertices.count), [0, 0, 0]);
  assert.deepEqual(r.groups.map((g) => g.name), ['sheet — waving', 'cube 1', 'cube 2']);
});

test('normals: unit, area-weighted sums of the triangles, outward on closed cubes', async () => {
  const d = await Dymesh.decoder(byName('parts-groups-24fps.dym'));
  const p = d.decodeFrame(4);
  const n = d.normals(p, new Float32Array(3 * d.vertexCount));
  const t = d.triangles;
  for (let i = 0; i < d.vertexCount; i++) {
    // The definition, vertex by vertex, in double precision.
    const sum = [0, 0, 0];
    for (let k = 0; k < t.length; k += 3) {
      if (t[k] !== i && t[k + 1] !== i && t[k + 2] !== i) continue;
      const [a, b, c] = [3 * t[k], 3 * t[k + 1], 3 * t[k + 2]];
      const u = [p[b] - p[a], p[b + 1] - p[a + 1], p[b + 2] - p[a + 2]];
      const v = [p[c] - p[a], p[c + 1] - p[a + 1], p[c + 2] - p[a + 2]];
      sum[0] += u[1] * v[2] - u[2] * v[1];
      sum[1] += u[2] * v[0] - u[0] * v[2];
      sum[2] += u[0] * v[1] - u[1] * v[0];
    }
    const len = Math.hypot(...sum);
    for (let a = 0; a < 3; a++) assert.ok(Math.abs(n[3 * i + a] - sum[a] / len) < 1e-6, `vertex ${i}`);
  }
  // Cube corners: the normal points away from the cube's centre.
  for (const g of d.groups.slice(1)) {
    const { start, count } = g.vertices;
    const centre = [0, 0, 0];
    for (let i = start; i < start + count; i++) for (let a = 0; a < 3; a++) centre[a] += p[3 * i + a] / count;
    for (let i = start; i < start + count; i++) {
      let dot = 0;
      for (let a = 0; a < 3; a++) dot += n[3 * i + a] * (p[3 * i + a] - centre[a]);
      assert.ok(dot > 0, `${g.name} vertex ${i} points inwards`);
    }
  }
  // A vertex in no triangle gets (0, 0, 0).
  const u = await Dymesh.decoder(byName('points.dym'));
  assert.equal(u.triangleCount, 0);
  assert.ok(u.normals(u.decodeFrame(0)).every((x) => x === 0));
});

test('the SIMD and portable builds give the same bits on every frame at every level of detail', async () => {
  let frames = 0;
  for (const v of vectors()) {
    const [p, s] = [await open(v.bytes, 'portable'), await open(v.bytes, 'simd')];
    assert.equal(p.simd, false);
    assert.equal(s.simd, true);
    assert.deepEqual(s.triangles, p.triangles);
    for (let f = 0; f < p.frameCount; f++) {
      for (let c = 0; c <= p.maxComponents + 1; c++) {
        const options = { components: c === p.maxComponents + 1 ? 2 ** 32 - 1 : c };
        assert.deepEqual(s.decodeGrid(f, undefined, options), p.decodeGrid(f, undefined, options));
        const [a, b] = [p.decodeFrame(f, undefined, options), s.decodeFrame(f, undefined, options)];
        assert.deepEqual(new Uint32Array(b.buffer), new Uint32Array(a.buffer), `${v.name} frame ${f}`);
        frames++;
      }
    }
  }
  assert.ok(frames > 1000);
});

test('build choice and module sources', async () => {
  const bytes = byName('tube-cube-keep.dym');
  assert.equal(Dymesh.simdSupported(), true, 'Node.js 20 runs SIMD128');
  assert.equal((await Dymesh.decoder(bytes)).simd, Dymesh.simdSupported());
  assert.equal((await Dymesh.decoder(bytes, { simd: false })).simd, false);
  assert.equal(DymeshDefault.decoder, Dymesh.decoder);
  const wasm = readFileSync(BUILDS.portable);
  const module = await WebAssembly.compile(wasm);
  for (const source of [wasm, wasm.buffer.slice(wasm.byteOffset, wasm.byteOffset + wasm.length), module,
    BUILDS.portable, './dymesh.wasm']) {
    const d = await Dymesh.decoder(bytes, { wasm: source });
    assert.equal(d.simd, false);
    assert.equal(d.decodeFrame(0).length, 3 * d.vertexCount);
  }
  // The same module is compiled once.
  assert.equal(await Dymesh.init({ simd: true }), await Dymesh.init({ simd: true }));
  // Neither build imports anything (no allocator, no host calls).
  for (const url of Object.values(BUILDS)) {
    assert.deepEqual(WebAssembly.Module.imports(await WebAssembly.compile(readFileSync(url))), []);
  }
  await assert.rejects(Dymesh.decoder(bytes, { wasm: new Uint8Array([0, 97, 115, 109]) }), WebAssembly.CompileError);
});

test('decodeFrame fills and returns the given array; one decoder per file', async () => {
  const a = await Dymesh.decoder(byName('tube-cube-keep.dym'));
  const b = await Dymesh.decoder(byName('torus-basis3.dym'));
  const out = new Float32Array(3 * a.vertexCount + 5).fill(7);
  assert.equal(a.decodeFrame(2, out), out);
  assert.deepEqual(out.subarray(0, 3 * a.vertexCount), a.decodeFrame(2));
  assert.deepEqual(Array.from(out.subarray(3 * a.vertexCount)), [7, 7, 7, 7, 7]);
  // Two decoders at once do not disturb each other.
  const before = b.decodeFrame(1);
  a.decodeFrame(3);
  assert.deepEqual(b.decodeFrame(1), before);
});

test('no stale output: a frame is the same after any other frame and into any prefilled array', async () => {
  for (const v of vectors()) {
    for (const build of Object.keys(BUILDS)) {
      const fresh = await open(v.bytes, build);
      const last = fresh.frameCount - 1;
      const want = new Uint32Array(fresh.decodeFrame(last, new Float32Array(3 * fresh.vertexCount).fill(NaN)).buffer);
      const used = await open(v.bytes, build);
      for (let f = 0; f < used.frameCount; f++) used.decodeFrame(f, undefined, { components: f % 3 });
      used.decodeGrid(0);
      const got = new Uint32Array(used.decodeFrame(last, new Float32Array(3 * used.vertexCount).fill(-1)).buffer);
      assert.deepEqual(got, want, `${v.name} ${build}`);
    }
  }
});

test('decodeFrameView: the frame without the copy, the same bits, valid until the next decode call', async () => {
  for (const v of vectors()) {
    for (const build of Object.keys(BUILDS)) {
      const d = await open(v.bytes, build);
      const bits = (a) => Array.from(new Uint32Array(a.buffer, a.byteOffset, a.length));
      const n = 3 * d.vertexCount;
      let view = null;
      for (let f = 0; f < d.frameCount; f++) {
        for (const components of [undefined, 1]) {
          const options = components === undefined ? {} : { components };
          const want = d.decodeFrame(f, undefined, options);
          const got = d.decodeFrameView(f, options);
          assert.equal(got.length, n);
          assert.deepEqual(bits(got), bits(want), `${v.name} ${build} frame ${f}`);
          // The same view each time while the memory stays.
          if (view !== null) assert.equal(got, view);
          view = got;
        }
      }
      // The next decode call overwrites the view's frame.
      const last = d.frameCount - 1;
      const first = bits(d.decodeFrame(0));
      d.decodeFrameView(0);
      d.decodeFrame(last);
      assert.deepEqual(bits(view), bits(d.decodeFrame(last)));
      // decodeGrid's first call grows the memory: the old view is detached,
      // a new one holds the frame.
      d.decodeGrid(0);
      const fresh = d.decodeFrameView(0);
      if (n > 0) {
        assert.equal(view.length, 0, `${v.name}: the old view is detached`);
        assert.notEqual(fresh, view);
      }
      assert.deepEqual(bits(fresh), first);
      assert.throws(() => d.decodeFrameView(d.frameCount), { name: 'DymeshError', code: 'DYMESH_FRAME_OUT_OF_RANGE' });
      assert.throws(() => d.decodeFrameView(0, { components: -1 }), TypeError);
    }
  }
});
