// dymesh.js: the dymesh decoder for the web and Node.js, an ES module over
// dymesh.wasm (the no_std Rust decoder, no allocator, no imports) or
// dymesh-simd.wasm (the same with the SIMD128 kernel, the same bits). No
// bundler, no dependencies. See README.md for the API; dymesh.d.ts has the
// types.
//
//   import * as Dymesh from './dymesh.js';
//   const d = await Dymesh.decoder(bytes);
//   const positions = d.decodeFrame(0);
//
// Progressive decoding (frames play as their segments arrive):
//   const s = await Dymesh.stream();
//   for await (const chunk of response.body) s.push(chunk); // s.decoder, s.arrival.frames
//   s.finish();

/** Error codes: the C ABI's numbers (include/dymesh.h), and 105 (wasm). */
const CODES = {
  1: 'DYMESH_BAD_MAGIC',
  2: 'DYMESH_UNSUPPORTED_VERSION',
  3: 'DYMESH_TRUNCATED',
  4: 'DYMESH_TRAILING_BYTES',
  5: 'DYMESH_CHECKSUM_MISMATCH',
  6: 'DYMESH_INVALID_HEADER',
  7: 'DYMESH_MISSING_CHUNK',
  8: 'DYMESH_CORRUPT',
  9: 'DYMESH_WORK_TOO_SMALL',
  10: 'DYMESH_OUTPUT_TOO_SMALL',
  11: 'DYMESH_FRAME_OUT_OF_RANGE',
  12: 'DYMESH_SEGMENT_NOT_LOADED',
  13: 'DYMESH_SEGMENT_NOT_ARRIVED',
  14: 'DYMESH_STREAM_CHANGED',
  102: 'DYMESH_NOT_INITIALISED',
  104: 'DYMESH_OUT_OF_RANGE',
  105: 'DYMESH_OUT_OF_MEMORY',
  198: 'DYMESH_UNKNOWN_ERROR',
  199: 'DYMESH_PANIC',
};

/** A decoding error: `message` is the decoder's text, `code` its name
 * (`'DYMESH_CORRUPT'`, ...), `errno` the C ABI's number. */
export class DymeshError extends Error {
  constructor(message, errno) {
    super(message);
    this.name = 'DymeshError';
    this.errno = errno;
    this.code = CODES[errno] ?? 'DYMESH_UNKNOWN_ERROR';
  }
}

// The module's outputs (web/wasm/lib.rs).
const OUT_TRIANGLES = 0;
const OUT_POSITIONS = 1;
const OUT_GRID = 2;
const OUT_GROUP = 3;
const OUT_MESSAGE = 4;
const ALL_COMPONENTS = 0xffffffff;
const FORMAT_VERSION = 7;

// The smallest module using i32x4.dot_i16x8_s, the instruction of the
// SIMD128 kernel: () -> v128 { i32x4.dot_i16x8_s(i32x4.splat(0), i32x4.splat(0)) }.
const SIMD_PROBE = new Uint8Array([
  0, 97, 115, 109, 1, 0, 0, 0, 1, 5, 1, 96, 0, 1, 123, 3, 2, 1, 0, 10, 15, 1, 13, 0, 65, 0, 253,
  17, 65, 0, 253, 17, 253, 186, 1, 11,
]);

/** True if this engine runs WebAssembly SIMD128 (the `dymesh-simd.wasm` build). */
export function simdSupported() {
  return WebAssembly.validate(SIMD_PROBE);
}

/** The default module files, beside this one. */
const DEFAULT_WASM = {
  simd: new URL('./dymesh-simd.wasm', import.meta.url),
  portable: new URL('./dymesh.wasm', import.meta.url),
};

const compiled = new Map();

async function compile(source) {
  if (source instanceof WebAssembly.Module) return source;
  if (source instanceof ArrayBuffer || ArrayBuffer.isView(source)) {
    return WebAssembly.compile(source);
  }
  if (typeof Response !== 'undefined' && source instanceof Response) {
    return compileResponse(source);
  }
  const url = source instanceof URL ? source : new URL(String(source), import.meta.url);
  if (url.protocol === 'file:') {
    // Node.js: fetch() does not read files.
    const { readFile } = await import('node:fs/promises');
    return WebAssembly.compile(await readFile(url));
  }
  return compileResponse(await fetch(url));
}

async function compileResponse(response) {
  if (!response.ok) throw new Error(`dymesh: cannot load ${response.url}: HTTP ${response.status}`);
  const type = response.headers.get('content-type') ?? '';
  if (typeof WebAssembly.compileStreaming === 'function' && type.startsWith('application/wasm')) {
    return WebAssembly.compileStreaming(response);
  }
  return WebAssembly.compile(await response.arrayBuffer());
}

/**
 * Compiles (once, then from a cache) the module that `decoder` uses:
 * `options.wasm` (a URL, a path relative to this file, bytes, a Response or a
 * WebAssembly.Module), else dymesh-simd.wasm where `simdSupported()` (or
 * `options.simd` is true) and dymesh.wasm otherwise.
 */
export function init(options = {}) {
  const simd = options.simd ?? simdSupported();
  const source = options.wasm ?? (simd ? DEFAULT_WASM.simd : DEFAULT_WASM.portable);
  const key = source instanceof URL || typeof source === 'string' ? String(source) : source;
  let module = compiled.get(key);
  if (module === undefined) {
    module = compile(source);
    compiled.set(key, module);
    module.catch(() => compiled.delete(key));
  }
  return module;
}

/**
 * Sets a decoder up over a .dym file (`Uint8Array`, `ArrayBuffer` or any
 * typed array view of its bytes): checks the header and every chunk, decodes
 * the triangles and groups. Throws a `DymeshError` for a file the decoder
 * refuses. `options` as for `init`.
 */
export async function decoder(bytes, options = {}) {
  const module = await init(options);
  const instance = await WebAssembly.instantiate(module, {});
  return new Decoder(instance.exports, bytes);
}

const asBytes = (b) => {
  if (b instanceof Uint8Array) return b;
  if (b instanceof ArrayBuffer) return new Uint8Array(b);
  if (ArrayBuffer.isView(b)) return new Uint8Array(b.buffer, b.byteOffset, b.byteLength);
  throw new TypeError('dymesh: the file must be a Uint8Array, an ArrayBuffer or a typed array');
};

const decodeName = (() => {
  const utf8 = new TextDecoder('utf-8');
  return (bytes) => utf8.decode(bytes);
})();

/** Marks a module a `Stream` has opened (the `Decoder` constructor's `bytes`). */
const OPENED = Symbol('dymesh stream opened');
/** Per decoder of a stream: reads the triangles and groups once they have arrived. */
const READ_MESH = new WeakMap();

const checkVersion = (x) => {
  if (x.dym_format_version() !== FORMAT_VERSION) {
    throw new Error(`dymesh: the module decodes format ${x.dym_format_version()}, this script ${FORMAT_VERSION}`);
  }
};

/**
 * The calls into one wasm instance: a trap (a decoder bug) fails that call
 * and every later one; a negative result is thrown as a `DymeshError` with
 * the module's message.
 */
class Guard {
  #x;
  #trapped = false;

  constructor(exports) {
    this.#x = exports;
  }

  call(f) {
    if (this.#trapped) this.fail(199, 'the decoder trapped earlier and cannot be used');
    try {
      return f();
    } catch (e) {
      if (e instanceof WebAssembly.RuntimeError) {
        this.#trapped = true;
        this.fail(199, `the decoder trapped: ${e.message}`);
      }
      throw e;
    }
  }

  check(r) {
    if (r < 0) this.fail(-r);
    return r;
  }

  fail(errno, message) {
    if (message === undefined) {
      const x = this.#x;
      message = decodeName(new Uint8Array(x.memory.buffer, x.dym_output(OUT_MESSAGE), x.dym_message_len()));
    }
    throw new DymeshError(message, errno);
  }
}

/** A decoder over one file, with its own wasm instance (from `decoder`, or a `Stream`'s). */
export class Decoder {
  #x;
  #guard;
  #scratch = null;
  /** Views of the module's outputs by output number, made again when the memory grows. */
  #views = [];

  /** Use `decoder(bytes)`; this takes a dymesh module instance's exports. */
  constructor(exports, bytes) {
    const x = exports;
    this.#x = x;
    this.#guard = new Guard(x);
    checkVersion(x);
    if (bytes !== OPENED) {
      const file = asBytes(bytes);
      const at = this.#guard.call(() => x.dym_file(file.length));
      if (at === 0) this.#guard.fail(105);
      new Uint8Array(x.memory.buffer, at, file.length).set(file);
      this.#guard.check(this.#guard.call(() => x.dym_open()));
    }
    const info = (what) => x.dym_info(what) >>> 0;
    /** Output vertices of every frame. */
    this.vertexCount = info(0);
    /** Triangles. */
    this.triangleCount = info(1);
    /** Frames. */
    this.frameCount = info(2);
    /** Clusters of the PCA model. */
    this.clusterCount = info(4);
    /** Most basis vectors of a cluster (levels of detail: 0 to this). */
    this.maxComponents = info(9);
    /** True if vertices come back in the input's order. */
    this.keepsOrder = info(5) === 1;
    /** Bytes of working memory the decoder holds. */
    this.workBytes = info(10);
    /** True if this decoder runs the SIMD128 build. */
    this.simd = x.dym_simd() === 1;
    const timed = info(6) === 1;
    /** The exact frame rate in frames per second, or null if the file has no time base. */
    this.frameRate = timed ? { numerator: info(7), denominator: info(8) } : null;
    /** Frame 0's time in seconds, or null. */
    this.startTime = timed ? x.dym_time(0, 0) : null;
    /** Seconds from the first to the last frame, or null. */
    this.duration = timed ? x.dym_time(1, 0) : null;
    /** Temporal segments of the file (1 for a file without). */
    this.segmentCount = x.dym_arrival(5) >>> 0;
    /** The triangles: output vertex indices, three per triangle, grouped (empty in a stream until its first segment arrives). */
    this.triangles = new Uint32Array(0);
    /** The groups: name, and ranges of output vertices and of triangles (`triangles` in triangles, not indices); empty in a stream until its first segment arrives. */
    this.groups = [];
    if (bytes !== OPENED) this.#readMesh();
    else READ_MESH.set(this, () => this.#readMesh());
  }

  /** Reads the triangles and groups (they need the first segment). */
  #readMesh() {
    const x = this.#x;
    if (this.groups.length > 0 || x.dym_arrival(0) === 0) return;
    const info = (what) => x.dym_info(what) >>> 0;
    this.#guard.check(this.#guard.call(() => x.dym_triangles()));
    const triangles = new Uint32Array(x.memory.buffer, x.dym_output(OUT_TRIANGLES), 3 * this.triangleCount).slice();
    const groups = [];
    for (let g = 0, n = info(3); g < n; g++) {
      this.#guard.check(this.#guard.call(() => x.dym_group(g)));
      const w = new Uint32Array(x.memory.buffer, x.dym_output(OUT_GROUP), 6).slice();
      groups.push({
        name: decodeName(new Uint8Array(x.memory.buffer, w[4], w[5])),
        vertices: { start: w[0], count: w[1] - w[0] },
        triangles: { start: w[2], count: w[3] - w[2] },
      });
    }
    this.triangles = triangles;
    this.groups = groups;
  }

  /**
   * Frames that decode now: `0 .. playableFrames` (every frame of a whole
   * file; in a stream, the frames of the segments arrived).
   */
  get playableFrames() {
    return this.#x.dym_arrival(1) >>> 0;
  }

  /** Frame `frame`'s time in seconds, or null without a time base. */
  frameTime(frame) {
    this.#frame(frame, true);
    if (this.frameRate === null) return null;
    return this.#x.dym_time(2, frame);
  }

  /**
   * Decodes frame `frame` into `out` (a Float32Array of at least
   * 3 * vertexCount; a new one if omitted) as x, y, z per vertex and returns
   * it. `options.components` limits the basis vectors per cluster (a coarser
   * level of detail).
   */
  decodeFrame(frame, out, options = {}) {
    return this.#decode(frame, out ?? new Float32Array(3 * this.vertexCount), Float32Array, OUT_POSITIONS, 0, options);
  }

  /**
   * As `decodeFrame`, without the copy: decodes frame `frame` and returns a
   * Float32Array of 3 * vertexCount values that views the module's own
   * output (the same array object each time while the memory stays the
   * same). The view holds this frame until the next decode call on this
   * decoder (`decodeFrame`, `decodeFrameView`, `decodeGrid`), which
   * overwrites it, and is detached (length 0) if the module's memory grows
   * (`decodeGrid`'s first call grows it): read or upload it at once, or copy
   * it (`.slice()`) to keep it.
   */
  decodeFrameView(frame, options = {}) {
    this.#run(frame, 0, options);
    return this.#output(OUT_POSITIONS, Float32Array);
  }

  /** As `decodeFrame`, into an Int32Array: the integer grid positions. */
  decodeGrid(frame, out, options = {}) {
    return this.#decode(frame, out ?? new Int32Array(3 * this.vertexCount), Int32Array, OUT_GRID, 1, options);
  }

  /**
   * Per-vertex normals of a decoded frame (`positions`, x, y, z per vertex),
   * into `out` (a Float32Array of 3 * vertexCount; a new one if omitted):
   * each vertex's normal is the unit sum of its triangles' area-weighted
   * normals (counter-clockwise corners face the viewer), (0, 0, 0) for a
   * vertex in no triangle or whose triangles have no area.
   */
  normals(positions, out) {
    const v = this.vertexCount;
    const n = 3 * v;
    if (!(positions?.length >= n)) throw new TypeError(`dymesh: positions need ${n} values`);
    out ??= new Float32Array(n);
    if (!(out.length >= n)) throw new TypeError(`dymesh: normals need ${n} values`);
    if (this.#scratch === null) this.#scratch = new Float64Array(n);
    const acc = this.#scratch;
    acc.fill(0);
    const t = this.triangles;
    const p = positions;
    for (let i = 0; i < t.length; i += 3) {
      const a = 3 * t[i];
      const b = 3 * t[i + 1];
      const c = 3 * t[i + 2];
      const ux = p[b] - p[a];
      const uy = p[b + 1] - p[a + 1];
      const uz = p[b + 2] - p[a + 2];
      const vx = p[c] - p[a];
      const vy = p[c + 1] - p[a + 1];
      const vz = p[c + 2] - p[a + 2];
      const nx = uy * vz - uz * vy;
      const ny = uz * vx - ux * vz;
      const nz = ux * vy - uy * vx;
      acc[a] += nx; acc[a + 1] += ny; acc[a + 2] += nz;
      acc[b] += nx; acc[b + 1] += ny; acc[b + 2] += nz;
      acc[c] += nx; acc[c + 1] += ny; acc[c + 2] += nz;
    }
    for (let i = 0; i < n; i += 3) {
      const x = acc[i];
      const y = acc[i + 1];
      const z = acc[i + 2];
      const len = Math.sqrt(x * x + y * y + z * z);
      const s = len > 0 && Number.isFinite(len) ? 1 / len : 0;
      out[i] = x * s;
      out[i + 1] = y * s;
      out[i + 2] = z * s;
    }
    return out;
  }

  #decode(frame, out, Type, output, grid, options) {
    const n = 3 * this.vertexCount;
    if (!(out instanceof Type)) throw new TypeError(`dymesh: the output must be a ${Type.name}`);
    if (out.length < n) {
      this.#guard.fail(10, `output buffer too small: ${n} elements needed, ${out.length} given`);
    }
    this.#run(frame, grid, options);
    out.set(this.#output(output, Type));
    return out;
  }

  /** A frame output of the module (`OUT_POSITIONS`, `OUT_GRID`) as a view of its memory. */
  #output(output, Type) {
    const buffer = this.#x.memory.buffer;
    const v = this.#views[output];
    if (v !== undefined && v.buffer === buffer) return v;
    const view = new Type(buffer, this.#x.dym_output(output), 3 * this.vertexCount);
    this.#views[output] = view;
    return view;
  }

  /** Decodes a frame into the module's output (`grid` 1: the integer one). */
  #run(frame, grid, options) {
    this.#frame(frame);
    const c = options.components ?? ALL_COMPONENTS;
    if (!Number.isInteger(c) || c < 0) throw new TypeError('dymesh: components must be an integer >= 0');
    const components = Math.min(c, ALL_COMPONENTS) | 0;
    const x = this.#x;
    this.#guard.check(this.#guard.call(() => x.dym_decode(frame, components, grid)));
  }

  /**
   * Checks a frame index: an integer, below 2^32 (the decoder checks the
   * rest), below the frame count too if `all`.
   */
  #frame(frame, all = false) {
    if (!Number.isInteger(frame)) throw new TypeError('dymesh: the frame must be an integer');
    if (frame < 0 || frame > 0xffffffff || (all && frame >= this.frameCount)) {
      this.#guard.fail(11, `frame ${frame} out of range (the file has ${this.frameCount} frames)`);
    }
  }

}

/**
 * Progressive decoding: a file fed in pieces as they arrive (from `stream`).
 * `push` appends the next bytes; once the header, the global chunks and the
 * segment table are in, `decoder` is a `Decoder` whose frames decode as
 * their temporal segments arrive (`decoder.playableFrames`; a frame not
 * arrived throws `DYMESH_SEGMENT_NOT_ARRIVED`), and its triangles and
 * groups come with the first segment. A file without segments decodes once
 * whole. `finish` ends the stream.
 */
export class Stream {
  #x;
  #held = 0;
  #needed = 8;
  #decoder = null;
  #guard;

  /** Use `stream()`; this takes a dymesh module instance's exports. */
  constructor(exports) {
    this.#x = exports;
    this.#guard = new Guard(exports);
    checkVersion(exports);
  }

  /** The decoder, once the stream has opened; null before. */
  get decoder() {
    return this.#decoder;
  }

  /**
   * What has arrived: `opened` (the decoder exists), `segments` and
   * `frames` held whole (frames `0 .. frames` decode), `bytesHeld`,
   * `bytesNeeded` (for the stream to open, then for the next segment; the
   * file's size once whole), `complete`.
   */
  get arrival() {
    const x = this.#x;
    if (this.#decoder === null) {
      return { opened: false, segments: 0, frames: 0, bytesHeld: this.#held, bytesNeeded: this.#needed, complete: false };
    }
    const a = (what) => x.dym_arrival(what) >>> 0;
    return { opened: true, segments: a(0), frames: a(1), bytesHeld: a(2), bytesNeeded: a(3), complete: a(4) === 1 };
  }

  /**
   * Appends `chunk` (a Uint8Array, an ArrayBuffer or a view) to the bytes
   * arrived, opens the decoder or hands it the longer prefix, and returns
   * `arrival`. Throws a `DymeshError` for bytes the decoder refuses (a bad
   * header or segment table, more bytes than the file: DYMESH_TRAILING_BYTES).
   */
  push(chunk) {
    const bytes = asBytes(chunk);
    const x = this.#x;
    const end = this.#held + bytes.length;
    const at = this.#guard.call(() => x.dym_stream_reserve(end));
    if (at === 0) this.#guard.fail(x.dym_last_code());
    new Uint8Array(x.memory.buffer, at + this.#held, bytes.length).set(bytes);
    this.#held = end;
    if (this.#decoder === null) {
      const r = this.#guard.call(() => x.dym_stream_open(end));
      this.#guard.check(r);
      if (r > 0) {
        this.#needed = r;
        return this.arrival;
      }
      this.#decoder = new Decoder(x, OPENED);
    } else {
      const r = this.#guard.call(() => x.dym_stream_feed(end));
      this.#guard.check(r);
    }
    READ_MESH.get(this.#decoder)();
    return this.arrival;
  }

  /**
   * The stream has ended: returns the decoder, or throws DYMESH_TRUNCATED if
   * the file did not arrive whole (the frames that arrived still decode).
   */
  finish() {
    if (this.#decoder === null) {
      this.#guard.fail(3, `the stream ended after ${this.#held} bytes, before the header, the global chunks and the segment table (${this.#needed} bytes)`);
    }
    const r = this.#guard.call(() => this.#x.dym_stream_finish());
    this.#guard.check(r);
    return this.#decoder;
  }
}

/** A `Stream` with its own wasm instance (`options` as for `init`). */
export async function stream(options = {}) {
  const module = await init(options);
  const instance = await WebAssembly.instantiate(module, {});
  return new Stream(instance.exports);
}

/**
 * Decodes a file as it downloads: `source` is a URL or string (fetched), a
 * `Response`, a `ReadableStream` or any (async) iterable of byte chunks.
 * Calls `options.onArrival(decoder, arrival)` after each chunk once the
 * decoder has opened (play `0 .. arrival.frames` then), and resolves with
 * the decoder once the whole file has arrived (rejects with a `DymeshError`
 * for a refused or truncated file). `options` as for `init`, too.
 */
export async function fetchStream(source, options = {}) {
  const s = await stream(options);
  let body = source;
  if (typeof source === 'string' || source instanceof URL) body = await fetch(source);
  if (typeof Response !== 'undefined' && body instanceof Response) {
    if (!body.ok) throw new Error(`dymesh: cannot load ${body.url}: HTTP ${body.status}`);
    body = body.body;
  }
  const chunks = typeof body?.getReader === 'function' && !(Symbol.asyncIterator in body) ? readAll(body) : body;
  for await (const chunk of chunks) {
    const a = s.push(chunk);
    if (a.opened) options.onArrival?.(s.decoder, a);
  }
  return s.finish();
}

/** The chunks of a ReadableStream without async iteration. */
async function* readAll(readable) {
  const reader = readable.getReader();
  for (;;) {
    const { done, value } = await reader.read();
    if (done) return;
    yield value;
  }
}

export default { decoder, init, simdSupported, stream, fetchStream, Decoder, Stream, DymeshError };
