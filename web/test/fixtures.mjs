// The extension files the plugin's tests load:
//
// - fox.glb: what `dymesh encode Fox.glb -o fox.glb` writes (the Rust writer):
//   ../shared/data/Fox.glb (CC BY 4.0: low poly fox by PixelMannen, rigging
//   and animation by @tomkranis, glTF conversion by @AsoboStudio and @scurest)
//   with its three clips in the extension, bound to mesh 0 primitive 0,
//   group 0, node 1; skin, joints and animations removed.
//   fox-keep-skin.glb: the same with `--keep-skin`; fox-fallback.glb: the same
//   with `--fallback morph` (each clip also as morph targets and a weights
//   animation, its `fallbackAnimation`). foxClips are the streams
//   of fox.glb's clips, taken from its buffer views.
// - prims.glb: tests/fixtures/three-primitives.glb made node-local
//   (--prepare-local: node Body and its parent at identity, their transform
//   channels dropped), its two animations encoded, each bound to Body's two
//   primitives (groups 0 and 1); the Eyes group stays unbound.
// - morph.glb: what `dymesh encode tests/fixtures/morph-animal.glb -o morph.glb`
//   writes: a morph-animated creature (14 dense targets, COLOR_0, TEXCOORD_0,
//   a PNG baseColorTexture) with its Gallop clip in the extension and the
//   baked targets dropped. morphClips are its clips' streams, taken from its
//   buffer views as foxClips are.
//
// The CLI: $DYMESH, else target/release/dymesh (`cargo build --release -p dymesh-cli`).
import { execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { mkdir, readFile, rm, writeFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { makeExtension, prepareLocal, readGlb, writeGlb } from './make-extension-glb.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
export const root = path.resolve(here, '../..');
export const foxSource = path.resolve(root, '../shared/data/Fox.glb');
export const primsSource = path.join(root, 'tests/fixtures/three-primitives.glb');
export const morphSource = path.join(root, 'tests/fixtures/morph-animal.glb');

export function cli() {
  const p = process.env.DYMESH || path.join(process.env.CARGO_TARGET_DIR || path.join(root, 'target'), 'release/dymesh');
  return existsSync(p) ? p : null;
}

/** Why the fixtures cannot be built here, or null. */
export function missing() {
  if (!cli()) return 'no dymesh CLI (build it: cargo build --release -p dymesh-cli, or set DYMESH)';
  if (!existsSync(foxSource)) return `${foxSource} not found`;
  return null;
}

let made = null;
let madeDir = null;

/** Builds the files once per process into `dir` (default: a directory in the system's temporary one). */
export function fixtures(dir = process.env.DYMESH_PLUGIN_FIXTURES || path.join(tmpdir(), `dymesh-plugin-fixtures-${process.pid}`)) {
  if (!made) {
    madeDir = dir;
    made = build(dir);
  }
  return made;
}

/** Removes the files fixtures() built, unless $DYMESH_PLUGIN_FIXTURES named their directory. */
export async function cleanup() {
  if (madeDir && !process.env.DYMESH_PLUGIN_FIXTURES) await rm(madeDir, { recursive: true, force: true });
}

async function build(dir) {
  const why = missing();
  if (why) throw new Error(`plugin fixtures: ${why}`);
  await mkdir(dir, { recursive: true });
  const dymesh = cli();
  const encode = (input, n, out) => execFileSync(dymesh, ['encode', input, '--animation', String(n), '-o', out], { stdio: ['ignore', 'ignore', 'inherit'] });
  const out = { dir, fox: path.join(dir, 'fox.glb'), foxKeepSkin: path.join(dir, 'fox-keep-skin.glb'), foxFallback: path.join(dir, 'fox-fallback.glb'), prims: path.join(dir, 'prims.glb'), morph: path.join(dir, 'morph.glb') };
  const quiet = { stdio: ['ignore', 'ignore', 'inherit'] };
  execFileSync(dymesh, ['-q', 'encode', foxSource, '-o', out.fox], quiet);
  execFileSync(dymesh, ['-q', 'encode', foxSource, '--keep-skin', '-o', out.foxKeepSkin], quiet);
  execFileSync(dymesh, ['-q', 'encode', foxSource, '--fallback', 'morph', '-o', out.foxFallback], quiet);
  execFileSync(dymesh, ['-q', 'encode', morphSource, '-o', out.morph], quiet);
  const streams = (written) => written.json.extensions.DYMESH_mesh_animation.clips.map((clip, animation) => {
    const view = written.json.bufferViews[clip.bufferView];
    const start = view.byteOffset || 0;
    return { animation, bytes: new Uint8Array(written.bin.subarray(start, start + view.byteLength)) };
  });
  out.foxClips = streams(readGlb(await readFile(out.fox)));
  out.morphClips = streams(readGlb(await readFile(out.morph)));
  let m;

  const src = readGlb(await readFile(primsSource));
  const local = { json: prepareLocal(structuredClone(src.json), 1), bin: src.bin };
  const localPath = path.join(dir, 'prims-local.glb');
  await writeFile(localPath, writeGlb(local.json, local.bin));
  const primsClips = [];
  for (const n of [0, 1]) {
    const dym = path.join(dir, `prims-${n}.dym`);
    encode(localPath, n, dym);
    primsClips.push({ animation: n, bytes: new Uint8Array(await readFile(dym)), path: dym });
  }
  const primsBindings = [{ mesh: 0, primitive: 0, group: 0, node: 1 }, { mesh: 0, primitive: 1, group: 1, node: 1 }];
  m = await makeExtension(local, primsClips, primsBindings);
  await writeFile(out.prims, writeGlb(m.json, m.bin));
  out.primsClips = primsClips;
  return out;
}
