// Progressive decoding: a file pushed in pieces into a Stream (both
// builds): after each piece exactly the frames of the segments arrived
// decode, bit for bit as from the whole file, and the next one throws
// DYMESH_SEGMENT_NOT_ARRIVED; what a stream can bring (a cut end, bytes past
// the file, a table locating segments past the end, segments out of order, a
// bad first chunk) is a DymeshError; fetchStream reads a Response, a
// ReadableStream and an async iterable.
import test from 'node:test';
import assert from 'node:assert/strict';
import * as Dymesh from '../dymesh.js';
import { BUILDS, open, reseal, vectors } from './vectors.mjs';

const byName = (name) => vectors().find((v) => v.name === name).bytes;
const SEGMENTED = 'tube-cube-segments3.dym';

/** Every frame of the whole file as grid positions. */
async function reference(bytes, build) {
  const d = await open(bytes, build);
  const frames = [];
  for (let f = 0; f < d.frameCount; f++) frames.push(d.decodeGrid(f));
  return { d, frames };
}

/** `bytes` in pieces of `size` bytes. */
function* pieces(bytes, size) {
  for (let at = 0; at < bytes.length; at += size) yield bytes.subarray(at, at + size);
}

const rejects = (f, code) =>
  assert.throws(f, (e) => e instanceof Dymesh.DymeshError && e.code === code, code);

for (const build of Object.keys(BUILDS)) {
  test(`${build}: the segmented vector pushed in pieces plays segment by segment`, async () => {
    const bytes = byName(SEGMENTED);
    const want = await reference(bytes, build);
    assert.equal(want.d.segmentCount, 3);
    assert.equal(want.d.playableFrames, want.d.frameCount);
    for (const size of [1, 7, 100, 1000]) {
      const s = await Dymesh.stream({ wasm: BUILDS[build] });
      assert.equal(s.decoder, null);
      let last = -1;
      let opened = false;
      for (const piece of pieces(bytes, size)) {
        const a = s.push(piece);
        if (!a.opened) {
          assert.ok(a.bytesNeeded > a.bytesHeld, `${size}: ${JSON.stringify(a)}`);
          continue;
        }
        const d = s.decoder;
        opened = true;
        assert.equal(d.playableFrames, a.frames);
        assert.ok(a.frames >= Math.max(last, 0));
        if (a.frames !== last) {
          for (let f = 0; f < a.frames; f++) assert.deepEqual(d.decodeGrid(f), want.frames[f], `${size}: frame ${f}`);
          if (a.frames < d.frameCount) rejects(() => d.decodeFrame(a.frames), 'DYMESH_SEGMENT_NOT_ARRIVED');
          last = a.frames;
        }
        // The mesh comes with the first segment.
        assert.equal(d.triangles.length > 0, a.segments > 0);
      }
      assert.ok(opened);
      const d = s.finish();
      assert.ok(s.arrival.complete);
      assert.deepEqual(d.triangles, want.d.triangles);
      assert.deepEqual(d.groups, want.d.groups);
      assert.equal(d.frameCount, want.d.frameCount);
      for (let f = d.frameCount - 1; f >= 0; f--) assert.deepEqual(d.decodeGrid(f), want.frames[f]);
    }
  });
}

test('a file of one segment plays once whole', async () => {
  const bytes = byName('tube-cube-keep.dym');
  const want = await reference(bytes, 'portable');
  const s = await Dymesh.stream();
  let a;
  for (const piece of pieces(bytes.subarray(0, bytes.length - 1), 50)) a = s.push(piece);
  assert.ok(a.opened);
  assert.equal(a.frames, 0);
  rejects(() => s.decoder.decodeFrame(0), 'DYMESH_SEGMENT_NOT_ARRIVED');
  rejects(() => s.finish(), 'DYMESH_TRUNCATED');
  a = s.push(bytes.subarray(bytes.length - 1));
  assert.equal(a.frames, want.d.frameCount);
  assert.ok(a.complete);
  assert.deepEqual(s.finish().decodeGrid(3), want.frames[3]);
});

test('a stream refuses what it cannot decode', async () => {
  const bytes = byName(SEGMENTED);
  // Cut before it opens, and in the last segment.
  let s = await Dymesh.stream();
  s.push(bytes.subarray(0, 20));
  rejects(() => s.finish(), 'DYMESH_TRUNCATED');
  s = await Dymesh.stream();
  s.push(bytes.subarray(0, bytes.length - 10));
  assert.equal(s.arrival.segments, 2);
  rejects(() => s.finish(), 'DYMESH_TRUNCATED');
  // One byte past the file.
  s.push(bytes.subarray(bytes.length - 10));
  rejects(() => s.push(new Uint8Array([0])), 'DYMESH_TRAILING_BYTES');
  assert.ok(s.finish());
  // Not a dymesh file, from the first bytes.
  s = await Dymesh.stream();
  rejects(() => s.push(new Uint8Array([68, 88])), 'DYMESH_BAD_MAGIC');
});

test('a table locating segments past the end, and segments out of order', async () => {
  const bytes = byName(SEGMENTED);
  const d = await open(bytes, 'portable');
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  // SEGT is the last table entry; its body starts after the header.
  const flags = bytes[5];
  const blocks = (flags & 2 ? 12 : 0) + (flags & 4 ? 4 : 0) + (flags & 8 ? 16 : 0) + (flags & 16 ? 8 : 0);
  const count = view.getUint16(6, true);
  const table = 72 + blocks;
  let segt = table + 12 * count + 4;
  for (let i = 0; i < count - 1; i++) segt += view.getUint32(table + 12 * i + 4, true);
  const entry = (s, w) => segt + 56 * s + 4 * w;
  const segLen = (s) => [6, 8, 10, 12].reduce((n, w) => n + view.getUint32(entry(s, w), true), 0);
  // The last segment's COEF 100 bytes longer: it never arrives.
  const past = bytes.slice();
  const pv = new DataView(past.buffer);
  pv.setUint32(entry(2, 12), pv.getUint32(entry(2, 12), true) + 100, true);
  reseal(past);
  let s = await Dymesh.stream();
  const a = s.push(past);
  assert.equal(a.segments, 2);
  assert.equal(a.bytesNeeded, past.length + 100);
  rejects(() => s.finish(), 'DYMESH_TRUNCATED');
  // Segments 1 and 2 swapped, the table as it was: their CRCs fail.
  const start1 = segt + 56 * 3 + segLen(0);
  const s1 = bytes.subarray(start1, start1 + segLen(1));
  const s2 = bytes.subarray(start1 + segLen(1));
  const swapped = new Uint8Array(bytes.length);
  swapped.set(bytes.subarray(0, start1));
  swapped.set(s2, start1);
  swapped.set(s1, start1 + s2.length);
  s = await Dymesh.stream();
  s.push(swapped);
  assert.deepEqual(s.decoder.decodeGrid(0), d.decodeGrid(0));
  rejects(() => s.decoder.decodeFrame(12), 'DYMESH_CHECKSUM_MISMATCH');
  rejects(() => s.decoder.decodeFrame(35), 'DYMESH_CHECKSUM_MISMATCH');
});

test('fetchStream reads a Response, a ReadableStream and an async iterable', async () => {
  const bytes = byName(SEGMENTED);
  const want = await reference(bytes, 'portable');
  const seen = [];
  const onArrival = (d, a) => seen.push(a.frames);
  async function* chunks() {
    yield* pieces(bytes, 333);
  }
  const readable = () =>
    new ReadableStream({
      start(c) {
        for (const p of pieces(bytes, 500)) c.enqueue(p);
        c.close();
      },
    });
  for (const source of [new Response(bytes), readable(), chunks()]) {
    seen.length = 0;
    const d = await Dymesh.fetchStream(source, { onArrival });
    assert.equal(seen.at(-1), d.frameCount);
    for (let i = 1; i < seen.length; i++) assert.ok(seen[i] >= seen[i - 1]);
    // Chunks of 333 or 500 bytes: the segments arrive one by one (a
    // Response may hand the body in one chunk).
    if (!(source instanceof Response)) assert.ok(seen.includes(12) && seen.includes(24), JSON.stringify(seen));
    assert.deepEqual(d.decodeGrid(20), want.frames[20]);
  }
  await assert.rejects(
    Dymesh.fetchStream(new Response(bytes.subarray(0, 3000))),
    (e) => e.code === 'DYMESH_TRUNCATED',
  );
});
