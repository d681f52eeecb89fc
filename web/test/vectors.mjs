// Shared by the tests: the conformance vectors and their manifests, the two
// builds of the module, SHA-256 and a CRC "reseal" for corruption tests.
import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import * as Dymesh from '../dymesh.js';

const root = new URL('../../', import.meta.url);

/** The two vector sets of tests/cross/run.sh. */
export const VECTOR_SETS = ['tests/vectors/', 'decoder/tests/vectors/'];

/** The two builds, by name. */
export const BUILDS = {
  portable: new URL('../dymesh.wasm', import.meta.url),
  simd: new URL('../dymesh-simd.wasm', import.meta.url),
};

/** A decoder over `bytes` with build `build` ('portable' or 'simd'). */
export function open(bytes, build) {
  return Dymesh.decoder(bytes, { wasm: BUILDS[build] });
}

export const sha256 = (view) =>
  createHash('sha256')
    .update(new Uint8Array(view.buffer, view.byteOffset, view.byteLength))
    .digest('hex');

/**
 * Every vector of both sets with its manifest lines:
 * { name, bytes, fields: [...'vector' line], lines: [[...fields], ...] }.
 */
export function vectors() {
  const out = [];
  for (const set of VECTOR_SETS) {
    const dir = new URL(set, root);
    const manifest = readFileSync(new URL('manifest.txt', dir), 'utf8');
    let current = null;
    for (const line of manifest.split('\n')) {
      if (line === '' || line.startsWith('#')) continue;
      const f = line.split(' ');
      if (f[0] === 'format') {
        if (f[1] !== '7') throw new Error(`${set}manifest.txt is for format ${f[1]}`);
      } else if (f[0] === 'vector') {
        current = { name: f[1], path: fileURLToPath(new URL(f[1], dir)), fields: f, lines: [] };
        current.bytes = new Uint8Array(readFileSync(current.path));
        out.push(current);
      } else {
        current.lines.push(f);
      }
    }
  }
  if (out.length < 20) throw new Error(`only ${out.length} vectors found`);
  return out;
}

const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let n = 0; n < 256; n++) {
    let c = n;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[n] = c >>> 0;
  }
  return t;
})();

/** CRC-32/ISO-HDLC, as FORMAT.md's. */
export function crc32(bytes) {
  let c = 0xffffffff;
  for (const b of bytes) c = CRC_TABLE[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

/** The segment table's tag, "SEGT" as a little-endian u32. */
const SEGT = 0x54474553;

/**
 * Recomputes every CRC of a (corrupted) file, as tests/corruption.rs's
 * `reseal` (src/lib.rs), so that the chunk decoders see the corruption.
 */
export function reseal(bytes) {
  if (bytes.length < 8) return;
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const flags = bytes[5];
  const count = view.getUint16(6, true);
  const blocks =
    (flags & 2 ? 12 : 0) + (flags & 4 ? 4 : 0) + (flags & 8 ? 16 : 0) + (flags & 16 ? 8 : 0);
  const table = 72 + blocks;
  const end = table + 12 * count + 4;
  if (bytes.length < end) return;
  let offset = end;
  for (let i = 0; i < count; i++) {
    const e = table + 12 * i;
    const stop = Math.min(offset + view.getUint32(e + 4, true), bytes.length);
    if (flags & 16 && view.getUint32(e, true) === SEGT) {
      // A segmented file's segments follow the segment table (56-byte
      // entries, the length and CRC of CLUS, BASI, MEAN and COEF at words
      // 6 to 13): their CRCs first.
      let at = stop;
      for (let s = Math.min(offset, stop); s + 56 <= stop; s += 56) {
        for (let k = 0; k < 4; k++) {
          const w = s + 4 * (6 + 2 * k);
          const to = Math.min(at + view.getUint32(w, true), bytes.length);
          view.setUint32(w + 4, crc32(bytes.subarray(Math.min(at, to), to)), true);
          at = to;
        }
      }
    }
    view.setUint32(e + 8, crc32(bytes.subarray(Math.min(offset, stop), stop)), true);
    offset = stop;
  }
  view.setUint32(end - 4, crc32(bytes.subarray(0, end - 4)), true);
}
