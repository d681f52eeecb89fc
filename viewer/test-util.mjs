// What the headless-Chromium tests share: the browser, a static file
// server and a screenshot's pixels.
import http from 'node:http';
import { chromium } from 'playwright-core';
import { readFile } from 'node:fs/promises';
import path from 'node:path';

const types = {
  '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.wasm': 'application/wasm',
  '.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json', '.json': 'application/json',
};

/**
 * Serves on 127.0.0.1 (a free port) URL paths as files below `base`, only
 * those below one of `allow` (default: `base` itself), and `models` (URL
 * path -> file) besides; anything else is 403 or 404.
 */
export function serve({ base, allow = [base], models = {} }) {
  const server = http.createServer(async (req, res) => {
    const url = new URL(req.url, 'http://x');
    const model = models[url.pathname];
    const p = model ?? path.join(base, path.normalize(decodeURIComponent(url.pathname)));
    if (!model && !allow.some((r) => p.startsWith(r + path.sep))) { res.writeHead(403).end(); return; }
    try {
      const body = await readFile(p);
      res.writeHead(200, { 'content-type': types[path.extname(p)] || 'application/octet-stream' }).end(body);
    } catch { res.writeHead(404).end(); }
  });
  return new Promise((r) => server.listen(0, '127.0.0.1', () => r(server)));
}

/**
 * The fraction of the pixels of the PNG screenshot `a` whose R+G+B differ
 * by more than `threshold` from `b`'s: another screenshot of the same size,
 * or one colour (`[r, g, b]`, e.g. the background). Counted in the page
 * itself: handing the pixels to Node as arrays took 1.7 s a screenshot,
 * most of the Chromium tests' time.
 */
export async function pixelDiff(page, a, b, threshold = 30) {
  const other = Buffer.isBuffer(b) ? { png: b.toString('base64') } : { colour: b };
  return page.evaluate(async ([a64, other, threshold]) => {
    const rgba = async (b64) => {
      const img = new Image();
      img.src = 'data:image/png;base64,' + b64;
      await img.decode();
      const c = new OffscreenCanvas(img.width, img.height);
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return g.getImageData(0, 0, img.width, img.height).data;
    };
    const p = await rgba(a64);
    const q = other.png ? await rgba(other.png) : null;
    if (q && p.length !== q.length) throw new Error(`screenshots of different sizes (${p.length / 4} and ${q.length / 4} pixels)`);
    const at = (i) => (q ? q.subarray(i, i + 3) : other.colour);
    let n = 0;
    for (let i = 0; i < p.length; i += 4) {
      const r = at(i);
      if (Math.abs(p[i] - r[0]) + Math.abs(p[i + 1] - r[1]) + Math.abs(p[i + 2] - r[2]) > threshold) n++;
    }
    return n / (p.length / 4);
  }, [a.toString('base64'), other, threshold]);
}

/**
 * Debian's headless Chromium ($CHROMIUM to override) with software WebGL, on
 * a fresh profile directory `profile`, pages of `viewport` size.
 */
export function launch(profile, viewport) {
  return chromium.launchPersistentContext(profile, {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    viewport,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
  });
}
