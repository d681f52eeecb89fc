// Headless-Chromium test of the viewer: serves this folder, opens
// index.html?src=MODEL, steps to two frames, takes screenshots and checks
// that the rendered mesh moved (pixel difference).
// Usage: node test.mjs MODEL.glb [SCREENSHOT_DIR]
import { mkdir, writeFile, mkdtemp, rm } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import test from 'node:test';
import assert from 'node:assert/strict';
import { launch, pixelDiff, serve } from './test-util.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const model = path.resolve(process.argv[2] || process.env.DYMESH_VIEWER_MODEL || '');
const shots = path.resolve(process.argv[3] || process.env.DYMESH_VIEWER_SHOTS || path.join(here, 'out'));


// The timeout only catches a hang (a shared CI machine may run several times slower than an idle one).
test('viewer plays an exported glb and the mesh moves', { timeout: 600000 }, async () => {
  assert.ok(model && model !== path.resolve(''), 'give the .glb to play');
  const server = await serve({ base: here, models: { '/model.glb': model } });
  const profile = await mkdtemp(path.join(tmpdir(), 'dymesh-chromium-'));
  let browser = null;
  try {
    // A fresh profile directory (--user-data-dir) for every run.
    browser = await launch(profile, { width: 640, height: 480 });
    const page = await browser.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    const port = server.address().port;
    await page.goto(`http://127.0.0.1:${port}/index.html?src=/model.glb&autoplay=0`);
    const info = await page.evaluate(() => window.viewer.ready);
    console.log('# loaded', JSON.stringify(info));
    assert.ok(info.frames > 1, 'an animation with several frames');
    assert.ok(info.targets > 0, 'morph targets reach three.js');
    const a = Math.floor(info.frames / 4);
    const b = Math.floor((3 * info.frames) / 4);
    const shot = async (f) => {
      await page.evaluate((f) => window.viewer.setFrame(f), f);
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
      return page.screenshot({ type: 'png' });
    };
    const s0 = await shot(0);
    const sa = await shot(a);
    const sb = await shot(b);
    await mkdir(shots, { recursive: true });
    await writeFile(path.join(shots, `frame-${a}.png`), sa);
    await writeFile(path.join(shots, `frame-${b}.png`), sb);
    const background = [0x20, 0x24, 0x2b];
    const cov = await pixelDiff(page, sa, background);
    const dab = await pixelDiff(page, sa, sb);
    const d0a = await pixelDiff(page, s0, sa);
    console.log(`# mesh covers ${(100 * cov).toFixed(1)} % of frame ${a}; frames ${a} and ${b} differ in ${(100 * dab).toFixed(1)} % of the pixels, 0 and ${a} in ${(100 * d0a).toFixed(1)} %`);
    assert.ok(cov > 0.01, 'the mesh is drawn');
    assert.ok(dab > 0.005, 'the mesh moves between the two frames');
    // Stepping back to a frame draws the same picture again.
    assert.ok(await pixelDiff(page, sa, await shot(a)) < 0.001, 'frames are reproducible');
    assert.deepEqual(errors, []);
  } finally {
    if (browser) await browser.close();
    server.close();
    server.closeAllConnections();
    await rm(profile, { recursive: true, force: true });
  }
});
