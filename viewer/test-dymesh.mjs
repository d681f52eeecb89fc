// Headless-Chromium test of dymesh.html: the DYMESH_mesh_animation plugin
// (web/three/DymeshMeshAnimation.js) playing the fox in the browser. Builds
// the extension file with web/test/fixtures.mjs (Fox.glb, CC BY 4.0: low poly
// fox by PixelMannen, rigging and animation by @tomkranis, glTF conversion by
// @AsoboStudio and @scurest; its clips encoded by the CLI), serves the
// repository's root, and for each clip: the positions at two frames and
// between them equal the decoder's (Node, web/dymesh.js) exactly at frames
// and as their lerp between; the rendered frames at the two times differ;
// each render matches a reference render of the decoder's own positions (a
// plain mesh with the same material; tolerance: at most 0.1 % of the pixels
// differ by more than 30 in R+G+B); playing moves the mesh; the texture loaded.
// Then the same (positions of both bound primitives, the render against a
// reference) for tests/fixtures/three-primitives.glb's Wave: two primitives
// bound to two groups, lit, with per-frame normals. Then tests/fixtures/morph-animal.glb
// encoded by the CLI (a morph-animated creature like three.js's horse and
// flamingo, its 14 baked targets dropped): positions at two frames, the two
// renders differ, each matches the reference render (the same tolerance), the
// texture loaded.
// Saves a screenshot (the fox's Walk) to SHOT (default $DYMESH_VIEWER_SHOTS/viewer-fox-dymesh.png,
// or out/): `node test-dymesh.mjs ../docs/img/viewer-fox-dymesh.png` refreshes the committed one.
import { mkdir, writeFile, mkdtemp, rm } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import test, { before } from 'node:test';
import assert from 'node:assert/strict';
import * as Dymesh from '../web/dymesh.js';
import { cleanup, fixtures, missing } from '../web/test/fixtures.mjs';
import { launch, pixelDiff, serve } from './test-util.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '..');
const shot = path.resolve(process.argv[2] || path.join(process.env.DYMESH_VIEWER_SHOTS || path.join(here, 'out'), 'viewer-fox-dymesh.png'));
const why = missing();
if (why && process.env.CI === 'true') throw new Error(`test-dymesh: ${why}`);

function serveRepo(models) {
  // The repository's root, with only viewer/ and web/ readable.
  return serve({ base: root, allow: [path.join(root, 'viewer'), path.join(root, 'web')], models });
}

const maxDiff = (a, b) => {
  assert.equal(a.length, b.length);
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
};

// The timeout only catches a hang. The fixtures are built first, on their own clock (13 to 46 s
// here, by the CLI), so that the test's time is the browser's (17 s here since the screenshots are
// compared in the page; handing their pixels to Node took 225 s, past the old 180 s limit on CI).
let f = null;
before(async () => {
  if (why) return;
  const t0 = Date.now();
  f = await fixtures();
  console.log(`# fixtures built in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
}, { timeout: 600000 });

test('dymesh.html plays the fox through the plugin in Chromium', { timeout: 600000, skip: why ?? false }, async () => {
  const server = await serveRepo({ '/fox.glb': f.fox, '/prims.glb': f.prims, '/morph.glb': f.morph });
  const profile = await mkdtemp(path.join(tmpdir(), 'dymesh-chromium-'));
  let browser = null;
  try {
    browser = await launch(profile, { width: 480, height: 360 });
    const page = await browser.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    await page.goto(`http://127.0.0.1:${server.address().port}/viewer/dymesh.html?src=/fox.glb&autoplay=0`);
    const info = await page.evaluate(() => window.dymeshViewer.ready);
    console.log('# loaded', JSON.stringify(info));
    assert.deepEqual(info.clips.map((c) => c.name), ['Survey', 'Walk', 'Run']);
    assert.ok(info.texture && info.texture.width > 0 && info.texture.height > 0, 'the base colour texture loaded');
    assert.ok(info.uv, 'TEXCOORD_0');
    const render = async () => {
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
      return page.screenshot({ type: 'png' });
    };
    for (const [i, c] of info.clips.entries()) {
      const d = await Dymesh.decoder(f.foxClips[i].bytes);
      const rate = c.frameRate[0] / c.frameRate[1];
      await page.evaluate((i) => window.dymeshViewer.setClip(i), i);
      const a = Math.floor(c.frameCount / 4);
      const b = Math.floor((3 * c.frameCount) / 4);
      const shots = [];
      for (const k of [a, b]) {
        await page.evaluate((t) => window.dymeshViewer.setTime(t), k / rate);
        const got = await page.evaluate(() => window.dymeshViewer.positions());
        const want = d.decodeFrame(k);
        assert.equal(maxDiff(got, want), 0, `${c.name} frame ${k}: the decoder's positions`);
        const state = await page.evaluate(() => window.dymeshViewer.state());
        assert.equal(state.frame, k);
        const png = await render();
        await page.evaluate((p) => window.dymeshViewer.showReference(p), Array.from(want));
        const ref = await render();
        await page.evaluate(() => window.dymeshViewer.clearReference());
        const dr = await pixelDiff(page, png, ref);
        console.log(`# ${c.name} frame ${k}: ${(100 * dr).toFixed(3)} % of the pixels differ from the reference render`);
        assert.ok(dr <= 0.001, `${c.name} frame ${k}: the render matches the decoder's positions`);
        shots.push(png);
      }
      const dab = await pixelDiff(page, shots[0], shots[1]);
      console.log(`# ${c.name}: frames ${a} and ${b} differ in ${(100 * dab).toFixed(1)} % of the pixels`);
      assert.ok(dab > 0.002, `${c.name}: the rendered fox moves between frames ${a} and ${b}`);
      // Between frames: the lerp.
      const s = a + 0.5;
      await page.evaluate((t) => window.dymeshViewer.setTime(t), s / rate);
      const got = await page.evaluate(() => window.dymeshViewer.positions());
      const fa = d.decodeFrame(a);
      const fb = d.decodeFrame(a + 1);
      const want = fa.map((x, j) => x + (fb[j] - x) * 0.5);
      assert.ok(maxDiff(got, want) < 1e-4, `${c.name} at frame ${s}: the lerp of ${a} and ${a + 1}`);
      // Playing: time runs and the mesh moves.
      await page.evaluate((t) => window.dymeshViewer.setTime(t), 0);
      const before = await page.evaluate(() => window.dymeshViewer.positions());
      await page.evaluate(() => window.dymeshViewer.play());
      await page.waitForTimeout(400);
      await page.evaluate(() => window.dymeshViewer.pause());
      const st = await page.evaluate(() => window.dymeshViewer.state());
      const after = await page.evaluate(() => window.dymeshViewer.positions());
      assert.ok(st.time > 0.05, `${c.name}: playing advanced the time (${st.time})`);
      assert.ok(maxDiff(before, after) > 0.01, `${c.name}: playing moved the mesh`);
      assert.equal(st.skinned, false);
    }
    await page.evaluate(() => window.dymeshViewer.setClip(1));
    await page.evaluate(() => window.dymeshViewer.setTime(5 / 24));
    await mkdir(path.dirname(shot), { recursive: true });
    await writeFile(shot, await render());
    console.log(`# screenshot ${shot}`);

    // Two primitives of one mesh bound to two groups, lit (per-frame normals),
    // morph targets in the file: tests/fixtures/three-primitives.glb made node-local.
    await page.goto(`http://127.0.0.1:${server.address().port}/viewer/dymesh.html?src=/prims.glb&autoplay=0&clip=1`);
    const prims = await page.evaluate(() => window.dymeshViewer.ready);
    assert.deepEqual(prims.clips.map((c) => c.name), ['Idle', 'Wave']);
    const d = await Dymesh.decoder(f.primsClips[1].bytes);
    const shots = [];
    for (const k of [20, 70]) {
      await page.evaluate((t) => window.dymeshViewer.setTime(t), k / 30);
      const want = d.decodeFrame(k);
      for (const b of [0, 1]) {
        const g = d.groups[b];
        const got = await page.evaluate((b) => window.dymeshViewer.positions(b), b);
        assert.equal(maxDiff(got, want.subarray(3 * g.vertices.start, 3 * (g.vertices.start + g.vertices.count))), 0, `Wave frame ${k}, ${g.name}`);
      }
      const png = await render();
      await page.evaluate(([p]) => window.dymeshViewer.showReference(p, 0), [Array.from(want.subarray(0, 3 * d.groups[0].vertices.count))]);
      const ref = await render();
      await page.evaluate(() => window.dymeshViewer.clearReference());
      const dr = await pixelDiff(page, png, ref);
      console.log(`# Wave frame ${k}: ${(100 * dr).toFixed(3)} % of the pixels differ from the reference render (Body/Skin at the decoder's positions)`);
      assert.ok(dr <= 0.001, `Wave frame ${k}: the render matches`);
      shots.push(png);
    }
    const dw = await pixelDiff(page, shots[0], shots[1]);
    console.log(`# Wave: frames 20 and 70 differ in ${(100 * dw).toFixed(1)} % of the pixels`);
    assert.ok(dw > 0.002, 'Wave moves the character');
    await writeFile(path.join(path.dirname(shot), 'viewer-prims-dymesh.png'), shots[1]);

    // A morph-animated asset (dense targets with normals, COLOR_0, TEXCOORD_0, a PNG texture):
    // tests/fixtures/morph-animal.glb through `dymesh encode in.glb -o out.glb`.
    await page.goto(`http://127.0.0.1:${server.address().port}/viewer/dymesh.html?src=/morph.glb&autoplay=0`);
    const morph = await page.evaluate(() => window.dymeshViewer.ready);
    console.log('# loaded', JSON.stringify(morph));
    assert.deepEqual(morph.clips.map((c) => c.name), ['Gallop']);
    assert.ok(morph.texture && morph.texture.width === 64 && morph.texture.height === 64, 'the 64x64 coat texture loaded');
    assert.ok(morph.uv, 'TEXCOORD_0');
    {
      const c = morph.clips[0];
      const d = await Dymesh.decoder(f.morphClips[0].bytes);
      const rate = c.frameRate[0] / c.frameRate[1];
      assert.equal(rate, 24);
      // Frames 3 and 10: gallop poses half a cycle apart (the clip runs the 14 poses twice).
      const mshots = [];
      for (const k of [3, 10]) {
        await page.evaluate((t) => window.dymeshViewer.setTime(t), k / rate);
        const got = await page.evaluate(() => window.dymeshViewer.positions());
        const want = d.decodeFrame(k);
        assert.equal(maxDiff(got, want), 0, `Gallop frame ${k}: the decoder's positions`);
        assert.equal((await page.evaluate(() => window.dymeshViewer.state())).frame, k);
        const png = await render();
        await page.evaluate((p) => window.dymeshViewer.showReference(p), Array.from(want));
        const ref = await render();
        await page.evaluate(() => window.dymeshViewer.clearReference());
        const dr = await pixelDiff(page, png, ref);
        console.log(`# Gallop frame ${k}: ${(100 * dr).toFixed(3)} % of the pixels differ from the reference render`);
        assert.ok(dr <= 0.001, `Gallop frame ${k}: the render matches the decoder's positions`);
        mshots.push(png);
      }
      const dm = await pixelDiff(page, mshots[0], mshots[1]);
      console.log(`# Gallop: frames 3 and 10 differ in ${(100 * dm).toFixed(1)} % of the pixels`);
      assert.ok(dm > 0.002, 'Gallop moves the creature');
      await writeFile(path.join(path.dirname(shot), 'viewer-morph-dymesh.png'), mshots[1]);
    }
    assert.deepEqual(errors, []);
  } finally {
    if (browser) await browser.close();
    server.close();
    server.closeAllConnections();
    await rm(profile, { recursive: true, force: true });
    await cleanup();
  }
});
