// The conformance vectors through the package's API, on both builds: every
// line of tests/vectors/manifest.txt and decoder/tests/vectors/manifest.txt
// (counts, groups, time base, triangles, every frame as grid and f32
// positions, levels of detail) must match the manifest's SHA-256 exactly.
import test from 'node:test';
import assert from 'node:assert/strict';
import { BUILDS, open, sha256, vectors } from './vectors.mjs';

const f64Bits = (x) => {
  const v = new DataView(new ArrayBuffer(8));
  v.setFloat64(0, x, true);
  return v.getBigUint64(0, true).toString(16).padStart(16, '0');
};

const hex = (s) => Buffer.from(s, 'utf8').toString('hex') || '-';

for (const build of Object.keys(BUILDS)) {
  test(`${build}: every conformance vector decodes to the manifest`, async () => {
    let checked = 0;
    for (const v of vectors()) {
      const [, name, fileHash, vertices, triangles, frames, clusters, keeps] = v.fields;
      assert.equal(sha256(v.bytes), fileHash, `${name}: the file's bytes differ from the manifest`);
      const d = await open(v.bytes, build);
      assert.equal(d.simd, build === 'simd', `${name}: the build's kernel`);
      assert.deepEqual(
        [d.vertexCount, d.triangleCount, d.frameCount, d.clusterCount, d.keepsOrder ? 1 : 0].join(' '),
        [vertices, triangles, frames, clusters, keeps].join(' '),
        `${name}: counts`,
      );
      for (const f of v.lines) {
        const what = `${name} ${f.join(' ').slice(0, 40)}`;
        switch (f[0]) {
          case 'mesh':
            assert.equal(String(d.groups.length), f[4], `${what}: groups`);
            break;
          case 'time':
            if (f[1] === 'none') {
              assert.equal(d.frameRate, null, what);
              assert.equal(d.startTime, null, what);
              assert.equal(d.duration, null, what);
            } else {
              assert.deepEqual(d.frameRate, { numerator: Number(f[1]), denominator: Number(f[2]) }, what);
              assert.equal(f64Bits(d.startTime), f[3], what);
              const last = d.startTime + ((d.frameCount - 1) * d.frameRate.denominator) / d.frameRate.numerator;
              assert.equal(d.duration, last - d.startTime, what);
            }
            break;
          case 'group': {
            const g = d.groups[Number(f[1])];
            const got = [g.vertices.start, g.vertices.start + g.vertices.count, g.triangles.start,
              g.triangles.start + g.triangles.count, hex(g.name)].join(' ');
            assert.equal(got, f.slice(2).join(' '), what);
            break;
          }
          case 'triangles':
            assert.equal(sha256(d.triangles), f[1], what);
            break;
          case 'frame':
            assert.equal(sha256(d.decodeGrid(Number(f[1]))), f[2], what);
            break;
          case 'lod':
            assert.equal(sha256(d.decodeGrid(Number(f[2]), undefined, { components: Number(f[1]) })), f[3], what);
            break;
          case 'f32':
            assert.equal(sha256(d.decodeFrame(Number(f[1]))), f[2], what);
            break;
          default:
            assert.fail(`bad manifest line: ${f.join(' ')}`);
        }
        checked++;
      }
    }
    assert.ok(checked > 500, `only ${checked} manifest lines`);
  });
}
