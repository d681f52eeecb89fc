// Bad input stays harmless: truncated, corrupt (with and without the CRCs
// recomputed), wrong-version and wrong-magic streams, the decoder's hostile
// files, and bad arguments give a DymeshError carrying the decoder's code and
// text (or a TypeError for a wrong argument type), never a trap; the
// corruption sweep runs through both builds, which must agree on every
// outcome.
import test from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import * as Dymesh from '../dymesh.js';
import { BUILDS, open, reseal, vectors } from './vectors.mjs';

const builds = Object.keys(BUILDS);

/**
 * Decodes everything a player would: triangles, groups, every frame as f32
 * and grid positions, the means-only level of detail. Returns a summary of
 * the outcome (an error's code and message, or hashes of the output), and
 * checks what a successful decode gives: corners below the vertex count,
 * group ranges inside the counts.
 */
async function outcome(bytes, build) {
  let d;
  try {
    d = await open(bytes, build);
  } catch (e) {
    return failure(e);
  }
  const parts = [d.vertexCount, d.triangleCount, d.frameCount];
  for (const c of d.triangles) assert.ok(c < d.vertexCount, `corner ${c} of ${d.vertexCount}`);
  for (const g of d.groups) {
    assert.ok(g.vertices.start + g.vertices.count <= d.vertexCount);
    assert.ok(g.triangles.start + g.triangles.count <= d.triangleCount);
  }
  const f32 = new Float32Array(3 * d.vertexCount);
  const grid = new Int32Array(3 * d.vertexCount);
  for (let f = 0; f < Math.min(d.frameCount, 16); f++) {
    try {
      d.decodeFrame(f, f32);
      d.decodeGrid(f, grid);
      parts.push(checksum(new Int32Array(f32.buffer)), checksum(grid));
      d.decodeGrid(f, grid, { components: 0 });
      parts.push(checksum(grid));
    } catch (e) {
      parts.push(failure(e));
    }
  }
  return parts.join(' ');
}

const checksum = (words) => {
  let h = 0;
  for (const w of words) h = (Math.imul(h, 31) + w) | 0;
  return h;
};

function failure(e) {
  assert.ok(e instanceof Dymesh.DymeshError, `not a DymeshError: ${e}`);
  assert.notEqual(e.code, 'DYMESH_PANIC', e.message);
  assert.notEqual(e.code, 'DYMESH_UNKNOWN_ERROR', e.message);
  assert.ok(e.message.length > 0);
  return `${e.code}: ${e.message}`;
}

const small = () => vectors().filter((v) => v.bytes.length <= 2500);

test('every truncated prefix is refused with a typed error, on both builds', async () => {
  let n = 0;
  for (const v of small().slice(0, 10)) {
    for (let len = 0; len < v.bytes.length; len += len < 200 ? 1 : 7) {
      for (const build of builds) {
        const got = await outcome(v.bytes.subarray(0, len), build);
        assert.match(got, /^DYMESH_(TRUNCATED|BAD_MAGIC|INVALID_HEADER): /, `${v.name} cut at ${len}`);
        n++;
      }
    }
  }
  assert.ok(n > 1000);
});

test('every corrupted byte is caught by a CRC (the stream is left as it is)', async () => {
  for (const v of small().slice(0, 4)) {
    for (let at = 0; at < v.bytes.length; at++) {
      const bytes = v.bytes.slice();
      bytes[at] ^= 0x5a;
      const got = await outcome(bytes, 'simd');
      assert.match(got, /^DYMESH_[A-Z_]+: /, `${v.name} byte ${at}`);
    }
  }
});

test('corruption with the CRCs recomputed: a typed error or a decode within bounds, the same on both builds', async () => {
  let decoded = 0;
  let refused = 0;
  // Every byte after the magic of two vectors (one with groups and a time
  // base), every 13th of the others, each with one bit flipped.
  const full = ['tube-cube-keep.dym', 'parts-groups-24fps.dym'];
  for (const v of vectors()) {
    const step = full.includes(v.name) ? 1 : 13;
    for (let at = 4; at < v.bytes.length; at += step) {
      const bytes = v.bytes.slice();
      bytes[at] ^= 1 << (at % 8);
      reseal(bytes);
      const [p, s] = [await outcome(bytes, 'portable'), await outcome(bytes, 'simd')];
      assert.equal(s, p, `${v.name} byte ${at}: the builds differ`);
      if (p.startsWith('DYMESH_')) refused++;
      else decoded++;
    }
  }
  // Both kinds of outcome occur: the sweep reaches the chunk decoders.
  assert.ok(decoded > 100 && refused > 100, `${decoded} decoded, ${refused} refused`);
});

test('wrong magic, other format versions, empty and random input', async () => {
  const v = vectors()[0];
  for (const build of builds) {
    for (const version of [0, 1, 2, 3, 4, 5, 6, 8, 255]) {
      const bytes = v.bytes.slice();
      bytes[4] = version;
      reseal(bytes);
      await assert.rejects(open(bytes, build), {
        name: 'DymeshError',
        code: 'DYMESH_UNSUPPORTED_VERSION',
        errno: 2,
        message: `unsupported dymesh format version ${version}`,
      });
    }
    const bad = v.bytes.slice();
    bad[0] = 0x41;
    await assert.rejects(open(bad, build), { code: 'DYMESH_BAD_MAGIC', message: 'not a dymesh file (bad magic)' });
    await assert.rejects(open(new Uint8Array(0), build), { code: 'DYMESH_TRUNCATED', message: 'the data is truncated' });
    let seed = 12345;
    const random = new Uint8Array(4096).map(() => (seed = (Math.imul(seed, 1103515245) + 12345) >>> 0) >>> 24);
    random.set(v.bytes.subarray(0, 8));
    await assert.rejects(open(random, build), { name: 'DymeshError' });
  }
});

test("the decoder's hostile files give the error files.txt names", async () => {
  const dir = new URL('../../decoder/tests/vectors/hostile/', import.meta.url);
  const list = readFileSync(new URL('files.txt', dir), 'utf8');
  let n = 0;
  for (const line of list.split('\n')) {
    const m = /^file (\S+) (.+)$/.exec(line);
    if (!m) continue;
    const bytes = readFileSync(new URL(m[1], dir));
    for (const build of builds) {
      const got = await outcome(bytes, build);
      assert.match(got, /^DYMESH_/, m[1]);
      assert.equal(got.replace(/^[A-Z_]+: /, ''), m[2], m[1]);
    }
    n++;
  }
  assert.ok(n >= 1);
});

test('bad arguments: frames, outputs, components, the file', async () => {
  const v = vectors().find((x) => x.name === 'parts-groups-24fps.dym');
  const d = await Dymesh.decoder(v.bytes);
  const frames = d.frameCount;
  for (const frame of [frames, frames + 1, 2 ** 32 - 1]) {
    assert.throws(() => d.decodeFrame(frame), {
      code: 'DYMESH_FRAME_OUT_OF_RANGE',
      errno: 11,
      message: `frame ${frame} out of range (the file has ${frames} frames)`,
    });
  }
  for (const frame of [-1, 2 ** 32, 2 ** 53]) {
    assert.throws(() => d.decodeGrid(frame), { code: 'DYMESH_FRAME_OUT_OF_RANGE' });
  }
  for (const frame of [0.5, NaN, '1', undefined]) assert.throws(() => d.decodeFrame(frame), TypeError);
  assert.throws(() => d.decodeFrame(0, new Float32Array(3 * d.vertexCount - 1)), {
    code: 'DYMESH_OUTPUT_TOO_SMALL',
    message: `output buffer too small: ${3 * d.vertexCount} elements needed, ${3 * d.vertexCount - 1} given`,
  });
  assert.throws(() => d.decodeFrame(0, new Float64Array(3 * d.vertexCount)), TypeError);
  assert.throws(() => d.decodeGrid(0, new Float32Array(3 * d.vertexCount)), TypeError);
  assert.throws(() => d.decodeFrame(0, undefined, { components: -1 }), TypeError);
  assert.throws(() => d.normals(new Float32Array(2)), TypeError);
  assert.throws(() => d.frameTime(frames), { code: 'DYMESH_FRAME_OUT_OF_RANGE' });
  // Still usable after every refusal.
  assert.equal(d.decodeFrame(frames - 1).length, 3 * d.vertexCount);
  await assert.rejects(Dymesh.decoder('not bytes'), TypeError);
  await assert.rejects(Dymesh.decoder(null), TypeError);
});

test('a trap in the module becomes DYMESH_PANIC and retires the decoder', () => {
  const memory = new WebAssembly.Memory({ initial: 1 });
  let calls = 0;
  const exports = {
    memory,
    dym_format_version: () => 7,
    dym_file: () => 1024,
    dym_open: () => {
      calls++;
      throw new WebAssembly.RuntimeError('unreachable');
    },
  };
  assert.throws(() => new Dymesh.Decoder(exports, new Uint8Array(8)), {
    name: 'DymeshError',
    code: 'DYMESH_PANIC',
    errno: 199,
    message: 'the decoder trapped: unreachable',
  });
  assert.equal(calls, 1);
});
