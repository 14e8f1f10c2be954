// studio_run.mjs — Kire Studio in headless Chromium (playwright-core) as a
// user drives it: choose the clip, wait for the conversion, move the
// strength slider, check that the right hand moves elsewhere at fixed
// times, download the BVH and the settings file, switch to Japanese, and
// save screenshots. Prints one JSON object (latencies in ms, the largest
// hand displacement in m, the downloaded files' paths).
// With a CHARACTER (.glb/.vrm), the motion also goes onto it: the largest
// angle between its limb bones and Kire's over the clip.
// usage: node studio_run.mjs URL VIDEO OUTDIR SHOT_PREFIX [CHARACTER]
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';

const [url, video, outdir, shot, character] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking'],
});
const result = {};
try {
  const context = await browser.newContext({ acceptDownloads: true, locale: 'en-US', viewport: { width: 1340, height: 1000 } });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(url);
  await page.setInputFiles('#file', video);
  await page.waitForFunction(() => window.kireStudio.latencies.length >= 1, null, { timeout: 120000 });
  const times = Array.from({ length: 115 }, (_, i) => i / 30); // every frame of the first 3.8 s
  const before = await page.evaluate((ts) => ts.map((t) => window.kireStudio.bonePosition('RightHand', t)), times);
  // The strength slider to 3, as a user drags it.
  await page.$eval('#strength', (el) => { el.value = '3'; el.dispatchEvent(new Event('input', { bubbles: true })); });
  await page.waitForFunction(() => window.kireStudio.latencies.length >= 2, null, { timeout: 30000 });
  const after = await page.evaluate((ts) => ts.map((t) => window.kireStudio.bonePosition('RightHand', t)), times);
  result.hand_moved_m = Math.max(...before.map((p, i) => Math.hypot(p[0] - after[i][0], p[1] - after[i][1], p[2] - after[i][2])));
  result.latencies_ms = await page.evaluate(() => window.kireStudio.latencies);
  if (character) {
    await page.setInputFiles('#character', character);
    await page.waitForFunction(() => window.kireStudio.character && window.kireStudio.characterDrawn, null, { timeout: 60000 });
    result.character_angle_deg = await page.evaluate((ts) => {
      const chains = [['LeftArm', 'LeftForeArm'], ['LeftForeArm', 'LeftHand'], ['RightArm', 'RightForeArm'], ['RightForeArm', 'RightHand'],
                      ['LeftUpLeg', 'LeftLeg'], ['LeftLeg', 'LeftFoot'], ['RightUpLeg', 'RightLeg'], ['RightLeg', 'RightFoot']];
      let worst = 0;
      for (const t of ts) for (const [a, b] of chains) worst = Math.max(worst, window.kireStudio.characterAngle(a, b, t));
      return worst;
    }, times.filter((_, i) => i % 10 === 0));
    result.character_drawn = await page.evaluate(() => window.kireStudio.characterDrawn);
  }
  await page.screenshot({ path: `${shot}.png`, fullPage: true });
  for (const [id, name] of [['#dl-bvh', 'studio.bvh'], ['#dl-settings', 'settings.json']]) {
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click(id)]);
    await dl.saveAs(path.join(outdir, name));
    result[name] = path.join(outdir, name);
  }
  await page.click('#lang');
  result.ja_strength_label = await page.textContent('[data-t=strength]');
  await page.screenshot({ path: `${shot}_ja.png`, fullPage: true });
  // A non-video gets the CLI's message on the page.
  fs.writeFileSync(path.join(outdir, 'notes.mp4'), 'not a video\n');
  await page.setInputFiles('#file', path.join(outdir, 'notes.mp4'));
  await page.waitForFunction(() => !document.getElementById('error').hidden, null, { timeout: 30000 });
  result.error_shown = await page.textContent('#error');
  result.page_errors = errors;
} finally {
  await browser.close();
}
console.log(JSON.stringify(result));
