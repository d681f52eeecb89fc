// Types of dymesh.js: the dymesh decoder for the web and Node.js.

/** The C ABI's error names (include/dymesh.h), and DYMESH_OUT_OF_MEMORY (wasm). */
export type DymeshErrorCode =
  | 'DYMESH_BAD_MAGIC'
  | 'DYMESH_UNSUPPORTED_VERSION'
  | 'DYMESH_TRUNCATED'
  | 'DYMESH_TRAILING_BYTES'
  | 'DYMESH_CHECKSUM_MISMATCH'
  | 'DYMESH_INVALID_HEADER'
  | 'DYMESH_MISSING_CHUNK'
  | 'DYMESH_CORRUPT'
  | 'DYMESH_WORK_TOO_SMALL'
  | 'DYMESH_OUTPUT_TOO_SMALL'
  | 'DYMESH_FRAME_OUT_OF_RANGE'
  | 'DYMESH_SEGMENT_NOT_LOADED'
  | 'DYMESH_SEGMENT_NOT_ARRIVED'
  | 'DYMESH_STREAM_CHANGED'
  | 'DYMESH_NOT_INITIALISED'
  | 'DYMESH_OUT_OF_RANGE'
  | 'DYMESH_OUT_OF_MEMORY'
  | 'DYMESH_UNKNOWN_ERROR'
  | 'DYMESH_PANIC';

/** A file or request the decoder refuses; `message` is the decoder's text. */
export class DymeshError extends Error {
  readonly name: 'DymeshError';
  /** The error's name, e.g. `'DYMESH_CORRUPT'`. */
  readonly code: DymeshErrorCode;
  /** The C ABI's number of the error, e.g. 8. */
  readonly errno: number;
  constructor(message: string, errno: number);
}

/** Where the wasm module comes from. */
export type WasmSource =
  | URL
  | string
  | ArrayBuffer
  | ArrayBufferView
  | Response
  | WebAssembly.Module;

export interface Options {
  /** The module: a URL, a path relative to dymesh.js, its bytes, a fetch Response or a compiled module. Default: dymesh-simd.wasm or dymesh.wasm beside dymesh.js. */
  wasm?: WasmSource;
  /** Pick the SIMD128 build (true) or the portable one (false) when `wasm` is not given. Default: `simdSupported()`. */
  simd?: boolean;
}

export interface FrameOptions {
  /** Use at most this many basis vectors per cluster: a coarser level of detail (0: the cluster means only). Default: all. */
  components?: number;
}

/** A half-open range `start .. start + count`. */
export interface Range {
  start: number;
  count: number;
}

/** A group of the file (a glTF primitive, an OBJ group): its output vertices and triangles. */
export interface Group {
  /** The group's name, '' for a file without a group table. */
  name: string;
  /** Its output vertices; empty (count 0) in a file whose vertices were reordered. */
  vertices: Range;
  /** Its triangles, in triangles (the indices are `triangles[3 * start .. 3 * (start + count)]`). */
  triangles: Range;
}

/** An exact frame rate: `numerator / denominator` frames per second (24/1, 30000/1001). */
export interface FrameRate {
  numerator: number;
  denominator: number;
}

/** A decoder set up over one .dym file, with its own wasm instance. */
export class Decoder {
  /** Use `decoder(bytes)`. */
  constructor(exports: WebAssembly.Exports, bytes: ArrayBuffer | ArrayBufferView);
  /** Output vertices of every frame. */
  readonly vertexCount: number;
  /** Triangles. */
  readonly triangleCount: number;
  /** Frames. */
  readonly frameCount: number;
  /** Clusters of the PCA model. */
  readonly clusterCount: number;
  /** Most basis vectors of a cluster: the finest level of detail. */
  readonly maxComponents: number;
  /** True if the vertices come back in the input's order. */
  readonly keepsOrder: boolean;
  /** Bytes of working memory the decoder holds. */
  readonly workBytes: number;
  /** True if this decoder runs the SIMD128 build. */
  readonly simd: boolean;
  /** Temporal segments of the file (1 for a file without). */
  readonly segmentCount: number;
  /** Frames that decode now: `0 .. playableFrames` (all of a whole file; in a stream, those of the segments arrived). */
  readonly playableFrames: number;
  /** The triangles: three output vertex indices each, grouped (group by group); empty in a stream until its first segment arrives. */
  readonly triangles: Uint32Array;
  /** The groups, at least one (none in a stream until its first segment arrives). */
  readonly groups: Group[];
  /** The exact frame rate, or null if the file has no time base. */
  readonly frameRate: FrameRate | null;
  /** Frame 0's time in seconds, or null without a time base. */
  readonly startTime: number | null;
  /** Seconds from the first to the last frame, or null without a time base. */
  readonly duration: number | null;
  /** Frame `frame`'s time in seconds, or null without a time base. */
  frameTime(frame: number): number | null;
  /** Decodes frame `frame` as x, y, z per vertex into `out` (3 * vertexCount values; a new array if omitted) and returns it. */
  decodeFrame(frame: number, out?: Float32Array, options?: FrameOptions): Float32Array;
  /**
   * As `decodeFrame` without the copy: a view of the module's own output
   * (3 * vertexCount values, the same array while the memory stays), valid
   * until the next decode call on this decoder, detached if the memory grows
   * (the first `decodeGrid`). Copy it (`.slice()`) to keep it.
   */
  decodeFrameView(frame: number, options?: FrameOptions): Float32Array;
  /** As `decodeFrame`, as the integer grid positions. */
  decodeGrid(frame: number, out?: Int32Array, options?: FrameOptions): Int32Array;
  /** Unit area-weighted vertex normals of a decoded frame, into `out` (a new array if omitted); (0, 0, 0) for a vertex in no triangle with area. */
  normals(positions: ArrayLike<number>, out?: Float32Array): Float32Array;
}

/** What a stream holds (`Stream.arrival`, `Stream.push`). */
export interface Arrival {
  /** True once the header, the global chunks and the segment table have arrived: `Stream.decoder` exists. */
  opened: boolean;
  /** Temporal segments held whole. */
  segments: number;
  /** Frames that decode: `0 .. frames`. */
  frames: number;
  /** Bytes arrived. */
  bytesHeld: number;
  /** Bytes needed to open, then for the next segment; the file's size once whole. */
  bytesNeeded: number;
  /** True once the whole file has arrived. */
  complete: boolean;
}

/** Progressive decoding: a file pushed in pieces as they arrive (from `stream`). */
export class Stream {
  /** Use `stream()`. */
  constructor(exports: WebAssembly.Exports);
  /** The decoder once the stream has opened, else null; its frames decode as their segments arrive (else DYMESH_SEGMENT_NOT_ARRIVED). */
  readonly decoder: Decoder | null;
  /** What has arrived. */
  readonly arrival: Arrival;
  /** Appends the next bytes and returns what has arrived; throws a DymeshError for bytes the decoder refuses. */
  push(chunk: ArrayBuffer | ArrayBufferView): Arrival;
  /** Ends the stream: the decoder, or a DymeshError (DYMESH_TRUNCATED) if the file did not arrive whole. */
  finish(): Decoder;
}

export interface StreamOptions extends Options {
  /** Called after each chunk once the decoder has opened: frames `0 .. arrival.frames` play. */
  onArrival?: (decoder: Decoder, arrival: Arrival) => void;
}

/** True if this engine runs WebAssembly SIMD128. */
export function simdSupported(): boolean;

/** Compiles (once, then from a cache) the module `decoder` will use. */
export function init(options?: Options): Promise<WebAssembly.Module>;

/** Sets a decoder up over a .dym file; rejects with a DymeshError if the decoder refuses the file. */
export function decoder(bytes: ArrayBuffer | ArrayBufferView, options?: Options): Promise<Decoder>;

/** A Stream with its own wasm instance. */
export function stream(options?: Options): Promise<Stream>;

/** Decodes a file as it downloads (a URL, a Response, a ReadableStream or an async iterable of chunks); resolves with the decoder once whole. */
export function fetchStream(
  source: URL | string | Response | ReadableStream<Uint8Array> | AsyncIterable<ArrayBuffer | ArrayBufferView> | Iterable<ArrayBuffer | ArrayBufferView>,
  options?: StreamOptions,
): Promise<Decoder>;

declare const Dymesh: {
  decoder: typeof decoder;
  init: typeof init;
  simdSupported: typeof simdSupported;
  stream: typeof stream;
  fetchStream: typeof fetchStream;
  Decoder: typeof Decoder;
  Stream: typeof Stream;
  DymeshError: typeof DymeshError;
};
export default Dymesh;
