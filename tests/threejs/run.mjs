// run.mjs — serves page.html, three.js and a BVH on 127.0.0.1, opens the page
// in headless Chromium (playwright-core), prints every bone's world position
// at the given frames ("frame name x y z", metres) and saves a screenshot.
// usage: node run.mjs FILE.bvh SCREENSHOT.png FRAME...
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const [bvh, shot, ...frames] = process.argv.slice(2);
const types = { '.html': 'text/html', '.js': 'text/javascript', '.bvh': 'text/plain' };
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://127.0.0.1');
  let file = null;
  if (url.pathname === '/') file = path.join(here, 'page.html');
  else if (url.pathname === '/motion.bvh') file = bvh;
  else if (url.pathname.startsWith('/three/')) {
    const rel = path.normalize(url.pathname.slice('/three/'.length));
    if (!rel.startsWith('..')) file = path.join(here, 'node_modules', 'three', rel);
  }
  if (!file || !fs.existsSync(file)) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { 'content-type': types[path.extname(file)] || 'application/octet-stream' });
  fs.createReadStream(file).pipe(res);
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking'],
});
try {
  const page = await browser.newPage();
  page.on('pageerror', (e) => { console.error('page error: ' + e.message); process.exitCode = 1; });
  await page.goto(`http://127.0.0.1:${server.address().port}/?frames=${encodeURIComponent(JSON.stringify(frames.map(Number)))}`);
  await page.waitForFunction(() => window.kireResult, null, { timeout: 30000 });
  for (const [f, name, x, y, z] of await page.evaluate(() => window.kireResult))
    console.log(`${f} ${name} ${x.toFixed(6)} ${y.toFixed(6)} ${z.toFixed(6)}`);
  await page.screenshot({ path: shot });
} finally {
  await browser.close();
  server.close();
}
