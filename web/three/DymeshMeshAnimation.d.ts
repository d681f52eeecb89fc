// Types of DymeshMeshAnimation.js: the three.js GLTFLoader plugin of the glTF
// extension DYMESH_mesh_animation (docs/gltf-extension.md).
import type { AnimationClip, BufferAttribute, BufferGeometry, InterleavedBufferAttribute, Mesh, Object3D } from 'three';
import type { GLTF, GLTFLoaderPlugin, GLTFParser } from 'three/examples/jsm/loaders/GLTFLoader.js';
import type * as DymeshModule from '../dymesh.js';
import type { Decoder, DymeshErrorCode, FrameRate, WasmSource } from '../dymesh.js';

export const EXTENSION_NAME: 'DYMESH_mesh_animation';

export interface DymeshMeshAnimationOptions {
  /** The dymesh.js module to decode with. Default: ../dymesh.js beside this file. */
  Dymesh?: Pick<typeof DymeshModule, 'decoder'>;
  /** Passed to `Dymesh.decoder`: where the wasm module is. */
  wasm?: WasmSource;
  /** Passed to `Dymesh.decoder`: the SIMD128 (true) or portable (false) build. */
  simd?: boolean;
  /** 'auto' (default): recompute normals per frame when the primitive has NORMAL and a lit, smooth-shaded material; 'always'; 'never'. */
  normals?: 'auto' | 'always' | 'never';
  /** false (default): a clip the plugin refuses is left out, its error in `gltf.userData.dymesh.errors` (and console.warn), and the rest loads. true: it fails the load. */
  strict?: boolean;
}

/** A clip (or the extension object) the plugin refuses. */
export class DymeshAnimationError extends Error {
  readonly name: 'DymeshAnimationError';
  /** Index of the clip in the extension's `clips`; -1 for the extension object. */
  readonly clip: number;
  /** The decoder's code when it refused the stream, else 'DYMESH_EXTENSION'. */
  readonly code: DymeshErrorCode | 'DYMESH_EXTENSION';
  constructor(message: string, details?: { clip?: number; cause?: unknown });
}

/** The extension's binding object. */
export interface DymeshBindingDef {
  mesh: number;
  primitive: number;
  group: number;
  node: number;
}

export interface DymeshBinding {
  /** The three.js mesh of the bound primitive. */
  mesh: Mesh;
  /** The stream's first output vertex of the group. */
  first: number;
  /** Vertices of the group (= the primitive's POSITION count). */
  count: number;
  binding: DymeshBindingDef;
}

/** One clip of the extension, bound to its meshes. */
export class DymeshAnimation {
  /** Index in the extension's `clips`. */
  readonly index: number;
  readonly name: string;
  readonly decoder: Decoder;
  readonly frameRate: FrameRate;
  /** The extension's `start`: time of frame 0 in the file's time line. */
  readonly start: number;
  readonly frameCount: number;
  /** Seconds, as the AnimationClip's. */
  readonly duration: number;
  readonly bindings: DymeshBinding[];
  /** The clip in gltf.animations (one track driving `driver`). */
  readonly clip: AnimationClip;
  /** The Object3D (a child of gltf.scene) whose `dymesh` property the clip's track drives. */
  readonly driver: Object3D;
  /** True between the first update() and stop(). */
  readonly playing: boolean;
  /** The last time shown, seconds of the clip, or null when stopped. */
  readonly time: number | null;
  /** The blended positions of the whole stream at `time`, 3 per output vertex. */
  readonly positions: Float32Array;
  /** Frames decoded so far (two are cached). */
  readonly decodes: number;
  /** The frame position at `time` seconds of the clip: time * rate, clamped to [0, frameCount - 1], snapped within 1e-6 of an integer. */
  frameAt(time: number): number;
  /** Shows the clip at `time` seconds of the clip (0 .. duration; the extension's t - start). */
  update(time: number): this;
  /** Stops: the meshes go back to the rest pose (and skin), or to another clip playing on them. */
  stop(): this;
}

/** The GLTFLoader plugin: `loader.register((parser) => new DymeshMeshAnimationPlugin(parser, options))`. */
export class DymeshMeshAnimationPlugin implements GLTFLoaderPlugin {
  readonly name: 'DYMESH_mesh_animation';
  readonly parser: GLTFParser;
  readonly options: DymeshMeshAnimationOptions;
  constructor(parser: GLTFParser, options?: DymeshMeshAnimationOptions);
  afterRoot(gltf: GLTF): Promise<void>;
}

/** What the plugin leaves in `gltf.userData.dymesh` for a file with the extension. */
export interface DymeshUserData {
  clips: DymeshAnimation[];
  errors: DymeshAnimationError[];
}

/** For each vertex, the first vertex with its rest position and (cosine > 0.999) its rest normal: the vertices whose normals the plugin shares. */
export function weldMap(position: BufferAttribute | InterleavedBufferAttribute, normal: BufferAttribute | InterleavedBufferAttribute): Int32Array;

/** The clips of a loaded file, [] without the extension. */
export function dymeshAnimations(gltf: GLTF): DymeshAnimation[];

export type { BufferGeometry };
export default DymeshMeshAnimationPlugin;
