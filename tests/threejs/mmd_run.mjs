// mmd_run.mjs — serves mmd.html, three.js, three-stdlib, a model's folder and
// a VMD on 127.0.0.1, plays the VMD in headless Chromium (playwright-core)
// with MMD's IK, prints "frame bone x y z" (model units, three's axes) for
// the bones and frames asked for, and saves a screenshot.
// usage: node mmd_run.mjs MODEL.pmx|pmd MOTION.vmd SCREENSHOT.png BONES(comma) FRAME...
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const [model, vmd, shot, bones, ...frames] = process.argv.slice(2);
const mdir = path.dirname(path.resolve(model));
const types = { '.html': 'text/html', '.js': 'text/javascript' };
const under = (root, rel) => { const p = path.normalize(rel); return p.startsWith('..') ? null : path.join(root, p); };
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://127.0.0.1');
  const p = decodeURIComponent(url.pathname);
  let file = null;
  if (p === '/') file = path.join(here, 'mmd.html');
  else if (p === '/motion.vmd') file = vmd;
  else if (p.startsWith('/three/')) file = under(path.join(here, 'node_modules', 'three'), p.slice(7));
  else if (p.startsWith('/stdlib/')) file = under(path.join(here, 'node_modules', 'three-stdlib'), p.slice(8));
  else if (p.startsWith('/model/')) file = under(mdir, p.slice(7));
  if (!file || !fs.existsSync(file) || fs.statSync(file).isDirectory()) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { 'content-type': types[path.extname(file)] || 'application/octet-stream' });
  fs.createReadStream(file).pipe(res);
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking'],
});
try {
  const page = await browser.newPage({ viewport: { width: 640, height: 480 } });
  page.on('pageerror', (e) => { console.error('page error: ' + e.message); process.exitCode = 1; });
  const qs = new URLSearchParams({ model: path.basename(model), frames: JSON.stringify(frames.map(Number)),
                                   bones: JSON.stringify(bones.split(',')), stick: process.env.KIRE_STICK || '' });
  await page.goto(`http://127.0.0.1:${server.address().port}/?${qs}`);
  await page.waitForFunction(() => window.kireResult, null, { timeout: 120000 });
  for (const [f, name, x, y, z] of await page.evaluate(() => window.kireResult))
    console.log(`${f} ${name} ${x.toFixed(5)} ${y.toFixed(5)} ${z.toFixed(5)}`);
  await page.screenshot({ path: shot });
} finally {
  await browser.close();
  server.close();
}
