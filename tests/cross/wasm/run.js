// Runs the wasm32 conformance harness (harness.wasm, a no_std module with no
// allocator) under Node.js on every vector of the manifest and compares the
// SHA-256 of the outputs. Usage: node run.js HARNESS.wasm VECTOR_DIR [TARGET]
// (TARGET names the build in the output line: wasm32, or wasm32-simd for the
// harness built with -C target-feature=+simd128).
'use strict';
const fs = require('fs');
const path = require('path');
const crypto = require('crypto');

const [wasmPath, dir, target = 'wasm32'] = process.argv.slice(2);

function fail(what) {
  console.error(`${target}: MISMATCH ${what}`);
  process.exit(1);
}

const sha256 = (bytes) => crypto.createHash('sha256').update(bytes).digest('hex');

WebAssembly.instantiate(fs.readFileSync(wasmPath), {}).then(({ module, instance }) => {
  // A no_std module without allocator or host calls imports nothing.
  const imports = WebAssembly.Module.imports(module);
  if (imports.length !== 0) fail(`the module imports ${imports.map((i) => i.name).join(', ')}`);
  const x = instance.exports;
  const manifest = fs.readFileSync(path.join(dir, 'manifest.txt'), 'utf8');
  let count = 0;
  let name = null;
  let len = 0;
  let info = null;
  // Copies `n` 32-bit values from the harness's output `what`.
  const output = (what, n) => Buffer.from(new Uint8Array(x.memory.buffer, x.out_ptr(what), 4 * n));
  const run = (what, frame, components, label, expected) => {
    const n = x.decode(len, what, frame, components);
    const got = n < 0 ? `error ${-n}` : sha256(output(what, n));
    if (got !== expected) fail(`${name} ${label}: expected ${expected}, decoded ${got}`);
  };
  for (const line of manifest.split('\n')) {
    if (line === '' || line.startsWith('#')) continue;
    const f = line.split(' ');
    if (f[0] === 'format') {
      if (f[1] !== String(x.format_version())) fail(`manifest is for format ${f[1]}`);
    } else if (f[0] === 'vector' && f.length === 8) {
      name = f[1];
      const bytes = fs.readFileSync(path.join(dir, name));
      if (sha256(bytes) !== f[2]) fail(`${name}: the file's bytes differ from the manifest`);
      if (bytes.length > x.file_capacity()) fail(`${name}: larger than the harness's buffer`);
      new Uint8Array(x.memory.buffer, x.file_ptr(), bytes.length).set(bytes);
      len = bytes.length;
      const r = x.info(len);
      if (r !== 0) fail(`${name}: header error ${-r}`);
      info = new Uint32Array(x.memory.buffer, x.out_ptr(9), 15).slice();
      const i = info;
      const counts = `${i[0]} ${i[1]} ${i[2]} ${i[3]} ${i[4]}`;
      if (counts !== f.slice(3).join(' ')) fail(`${name}: counts ${counts} != ${f.slice(3).join(' ')}`);
      count++;
      // Every other vector through progressive decoding (the harness's open()).
      x.set_progressive(count % 2 === 0 ? 1 : 0);
    } else if (f[0] === 'mesh' && f.length === 5) {
      const got = `${info[6]} ${info[7]} ${info[8]} ${info[9]}`;
      if (got !== f.slice(1).join(' ')) fail(`${name} mesh: expected ${f.slice(1).join(' ')}, decoded ${got}`);
    } else if (f[0] === 'time') {
      const bits = ((BigInt(info[14]) << 32n) | BigInt(info[13])).toString(16).padStart(16, '0');
      const got = info[10] ? `${info[11]} ${info[12]} ${bits}` : 'none';
      if (got !== f.slice(1).join(' ')) fail(`${name} time: expected ${f.slice(1).join(' ')}, decoded ${got}`);
    } else if (f[0] === 'group' && f.length === 7) {
      const r = x.group(len, Number(f[1]));
      if (r !== 0) fail(`${name} group ${f[1]}: error ${-r}`);
      const g = new Uint32Array(x.memory.buffer, x.out_ptr(10), 5);
      const bytes = Buffer.from(new Uint8Array(x.memory.buffer, x.out_ptr(11), g[4]));
      const hex = g[4] === 0 ? '-' : bytes.toString('hex');
      const got = `${g[0]} ${g[1]} ${g[2]} ${g[3]} ${hex}`;
      if (got !== f.slice(2).join(' ')) fail(`${name} group ${f[1]}: expected ${f.slice(2).join(' ')}, decoded ${got}`);
    } else if (f[0] === 'triangles' && f.length === 2) {
      run(0, 0, 0, 'triangles', f[1]);
    } else if (f[0] === 'frame' && f.length === 3) {
      run(1, Number(f[1]), 0, `frame ${f[1]}`, f[2]);
    } else if (f[0] === 'lod' && f.length === 4) {
      run(2, Number(f[2]), Number(f[1]), `frame ${f[2]} at ${f[1]} components`, f[3]);
    } else if (f[0] === 'f32' && f.length === 3) {
      run(3, Number(f[1]), 0, `frame ${f[1]} as float`, f[2]);
    } else {
      fail(`bad manifest line: ${line}`);
    }
  }
  if (count === 0) fail('no vectors in the manifest');
  console.log(`${target}: ${count} vectors bit-exact`);
}).catch((e) => fail(`cannot run the module: ${e}`));
