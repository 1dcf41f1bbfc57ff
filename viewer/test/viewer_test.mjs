// The viewer in headless Chromium (Debian's `chromium`, driven by playwright-core from npm):
// the page loads the results `psp view` serves, the canvas is not blank, the timeline advances,
// the results stand side by side in their own colours, the error chart is drawn; a screenshot is
// kept as the test's artefact.
// Usage: node viewer_test.mjs NPM_DIR URL OUT_DIR
import { createRequire } from 'module';
import fs from 'fs';
import path from 'path';

const [, , npmDir, url, outDir, mode] = process.argv;  // mode 'live': the page follows psp live --ws
const require = createRequire(path.resolve(npmDir) + '/node_modules/');
const { chromium } = require('playwright-core');

const fail = (msg) => { console.error('FAIL: ' + msg); process.exitCode = 1; };
// mode 'nowebgl': a browser without WebGL gets a message, not a blank page (issue 16)
const noWebgl = mode === 'nowebgl';
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: noWebgl ? ['--no-sandbox', '--disable-webgl', '--disable-3d-apis']
                : ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1200, height: 760 } });
  const logs = [];
  page.on('console', (m) => logs.push(`${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => logs.push('pageerror: ' + e.message));
  await page.goto(url);
  if (noWebgl) {
    await page.waitForSelector('.fatal', { timeout: 30000 }).catch(() => {});
    const text = await page.evaluate(() => (document.querySelector('.fatal') || {}).textContent || '');
    console.log('without WebGL the page says:', text);
    if (!text.includes('WebGL')) fail('no message without WebGL (the page is blank)');
    await browser.close();
    if (!process.exitCode) console.log('viewer test: ok');
    process.exit();
  }
  await page.waitForFunction(() => window.pspViewer && window.pspViewer.ready, null, { timeout: 90000 });
  const err = await page.evaluate(() => window.pspViewer.error);
  if (err) fail('the page reports: ' + err);
  if (mode === 'live') {  // frames arrive from psp live and move the figure
    await page.waitForFunction(() => window.pspViewer.liveFrames > 30, null, { timeout: 60000 }).catch(() => {});
    const n = await page.evaluate(() => window.pspViewer.liveFrames);
    console.log('live frames received:', n);
    if (n <= 30) fail(`only ${n} live frames arrived`);
    fs.mkdirSync(outDir, { recursive: true });
    await page.screenshot({ path: outDir + '/viewer_live.png' });
    await browser.close();
    if (!process.exitCode) console.log('viewer test: ok');
    process.exit();
  }
  const results = await page.evaluate(() => window.pspViewer.results);
  console.log('results:', JSON.stringify(results));
  // each method its own colour whatever the order of the files (mode 'order' serves them reversed)
  const want = { psp: 0x7cc46a, pnp: 0x5b9bd9, gt: 0x9aa3ad };
  for (const r of results)
    for (const [k, c] of Object.entries(want))
      if (r.name.endsWith('_' + k) && r.color !== c) fail(`${r.name} drawn in #${r.color.toString(16)}, not its method's #${c.toString(16)}`);
  if (mode === 'order') {
    await browser.close();
    if (!process.exitCode) console.log('viewer test: ok');
    process.exit();
  }
  if (results.length < 2) fail(`expected at least two results, got ${results.length}`);

  // pixels of the WebGL canvas: per colour class, how many and where (mean x, 0..1), and a hash
  const pixels = () => page.evaluate(() => {
    const c = document.querySelector('main canvas');
    const t = document.createElement('canvas');
    t.width = c.width, t.height = c.height;
    const g = t.getContext('2d');
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, t.width, t.height).data;
    const out = { red: { n: 0, x: 0 }, green: { n: 0, x: 0 }, blue: { n: 0, x: 0 }, hash: 0 };
    for (let y = 0; y < t.height; y += 2)
      for (let x = 0; x < t.width; x += 2) {
        const i = 4 * (y * t.width + x), r = d[i], gg = d[i + 1], b = d[i + 2];
        out.hash = (out.hash * 31 + r + 7 * gg + 13 * b) % 1000000007;
        if (Math.max(r, gg, b) - Math.min(r, gg, b) < 40) continue;  // grey: background, grid, ground truth
        const k = r >= gg && r >= b ? 'red' : gg >= b ? 'green' : 'blue';
        ++out[k].n;
        out[k].x += x / t.width;
      }
    for (const k of ['red', 'green', 'blue']) out[k].x = out[k].n ? out[k].x / out[k].n : -1;
    return out;
  });
  await page.waitForTimeout(500);
  const at0 = await pixels();
  console.log('pixels at t = 0:', JSON.stringify(at0));
  const total = at0.red.n + at0.green.n + at0.blue.n;
  if (total < 500) fail(`the canvas is blank (only ${total} coloured pixels)`);
  // side by side: result 1 (blue) and result 2 (green, to its right) both drawn, apart
  if (at0.blue.n < 200 || at0.green.n < 200) fail('the two estimated results (blue, green) are not both drawn');
  if (!(at0.green.x - at0.blue.x > 0.08)) fail(`the results are not side by side (blue at ${at0.blue.x}, green at ${at0.green.x})`);
  const xs = results.map((r) => r.x);
  if (new Set(xs).size !== xs.length) fail('results overlap in side-by-side layout: ' + xs);

  // the timeline advances when playing, and the bodies move
  await page.evaluate(() => window.pspViewer.play());
  await page.waitForTimeout(1200);
  const played = await page.evaluate(() => ({ t: window.pspViewer.time, f: window.pspViewer.frame() }));
  await page.evaluate(() => { window.pspViewer.pause(); window.pspViewer.setTime(2.0); });
  await page.waitForTimeout(300);
  const at2 = await pixels();
  const slider = await page.evaluate(() => Number(document.getElementById('timeline').value));
  console.log('after playing:', JSON.stringify(played), 'slider at 2 s:', slider);
  if (!(played.t > 0.2 && played.f > 10)) fail(`the timeline did not advance (t = ${played.t})`);
  if (slider !== 120) fail(`the timeline shows frame ${slider} at 2 s, expected 120`);
  if (at2.hash === at0.hash) fail('the picture did not change between 0 s and 2 s');
  const chart = await page.evaluate(() => !!document.querySelector('#chart canvas'));
  if (!chart) fail('no error chart although a ground truth was given');

  fs.mkdirSync(outDir, { recursive: true });
  await page.screenshot({ path: outDir + '/viewer.png' });
  console.log('screenshot:', outDir + '/viewer.png');
  if (process.exitCode) console.log(logs.join('\n'));
} finally {
  await browser.close();
}
if (!process.exitCode) console.log('viewer test: ok');
