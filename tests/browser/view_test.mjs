// The live view in a real browser (Debian's Chromium, headless, driven by playwright-core): the
// page as a person sees it during a rendered simulated circle, and its Land button landing a
// flight over the AR.Drone protocol against the emulator in lockstep.
// Usage: node view_test.mjs COLIBRI ARTIFACT_DIR [PORT_BASE]   (COLIBRI_NPM_MODULES: view/web/node_modules)
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';

const [colibri, artifacts, portBase = '62554'] = process.argv.slice(2);
const source = path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
const params = path.join(source, 'datasets/ardrone_model.yaml');
const require = createRequire(path.join(process.env.COLIBRI_NPM_MODULES || path.join(source, 'view/web/node_modules'), 'x.js'));
const { chromium } = require('playwright-core');
fs.mkdirSync(artifacts, { recursive: true });
const work = fs.mkdtempSync('/tmp/colibri-view-');

// A colibri process; resolves its URL once it prints "view: http://...".
function start(args) {
  const p = spawn(colibri, args, { cwd: work, stdio: ['ignore', 'pipe', 'pipe'] });
  p.err = '';
  p.out = '';
  p.stdout.on('data', (d) => { p.out += d; });
  p.exited = new Promise((resolve) => p.on('exit', (code) => resolve(code)));
  p.url = new Promise((resolve, reject) => {
    p.stderr.on('data', (d) => {
      p.err += d;
      const m = /view: (http:\/\/127\.0\.0\.1:\d+\/)/.exec(p.err);
      if (m) resolve(m[1]);
    });
    p.exited.then((code) => reject(new Error(`colibri ${args.join(' ')} exited ${code} before serving: ${p.err}`)));
  });
  p.url.catch(() => {});  // a process that serves no page (the emulator) is not waited for
  return p;
}

const csv = (file) => {
  const [head, ...lines] = fs.readFileSync(file, 'utf8').trim().split('\n');
  const cols = head.split(',');
  return lines.map((l) => Object.fromEntries(l.split(',').map((v, i) => [cols[i], v])));
};

// What the page shows: the values' texts, and what its canvases and image hold, in pixels.
const looks = () => {
  const text = (id) => document.getElementById(id).textContent;
  const axes = ['x', 'y', 'z', 'yaw'];
  const near = (d, i, rgb) => Math.abs(d[i] - rgb[0]) < 40 && Math.abs(d[i + 1] - rgb[1]) < 40 && Math.abs(d[i + 2] - rgb[2]) < 40;
  const EST = [232, 89, 12], REF = [31, 111, 209];
  // The top view: the estimate's pixels, how round they lie about their centre.
  const top = document.getElementById('top');
  const td = top.getContext('2d').getImageData(0, 0, top.width, top.height).data;
  const pts = [];
  for (let i = 0; i < td.length; i += 4) if (near(td, i, EST)) pts.push([(i / 4) % top.width, Math.floor(i / 4 / top.width)]);
  const cx = pts.reduce((s, p) => s + p[0], 0) / pts.length, cy = pts.reduce((s, p) => s + p[1], 0) / pts.length;
  const r = pts.map((p) => Math.hypot(p[0] - cx, p[1] - cy));
  const rm = r.reduce((s, v) => s + v, 0) / r.length;
  const rsd = Math.sqrt(r.reduce((s, v) => s + (v - rm) ** 2, 0) / r.length);
  // The strips: pixels of the estimate's and the reference's colour in each.
  const strips = axes.map((a) => {
    const c = document.querySelector(`#strip-${a} canvas`);
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let est = 0, ref = 0;
    for (let i = 0; i < d.length; i += 4) { if (near(d, i, EST)) est++; if (near(d, i, REF)) ref++; }
    return { est, ref };
  });
  // The camera: drawn into a canvas, how much its pixels vary.
  const img = document.getElementById('camera');
  let camStd = 0;
  if (img.naturalWidth > 0) {
    const c = document.createElement('canvas');
    c.width = img.naturalWidth; c.height = img.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let s = 0, s2 = 0, n = 0;
    for (let i = 0; i < d.length; i += 16) { s += d[i + 1]; s2 += d[i + 1] ** 2; n++; }
    camStd = Math.sqrt(s2 / n - (s / n) ** 2);
  }
  const shown = {};
  for (const k of ['ref', 'est', 'gt']) shown[k] = axes.map((a) => text(`v-${k}-${a}`));
  return {
    t: Number(document.getElementById('v-t').dataset.value), shown, phase: text('phase'),
    top: { n: pts.length, rm, rsd }, strips, camera: { w: img.naturalWidth, h: img.naturalHeight, std: camStd },
    lags: window.colibriView.lags.slice(), firstFrameMs: window.colibriView.firstFrameMs, firstRowMs: window.colibriView.firstRowMs,
  };
};

const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: ['--no-sandbox'] });
const failures = [];
async function check(name, f) {
  try { await f(); console.log(`ok   ${name}`); } catch (e) { failures.push(name); console.log(`FAIL ${name}\n${e.stack}`); }
}

await check('a rendered circle, seen at 10 s', async () => {
  const page = await browser.newPage({ viewport: { width: 1560, height: 1000 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('requestfailed', (r) => { if (!r.url().endsWith('/camera.mjpg')) errors.push(`${r.url()}: failed`); });
  const asked = [];  // every request the page makes: all must be colibri's own
  page.on('request', (r) => asked.push(r.url()));
  const log = path.join(work, 'circle.csv');
  const sim = start(['simulate', 'circle', '--duration', '14', '--params', params, '--out', log, '--view', '0', '--view-linger', '3']);
  await page.goto(await sim.url);
  await page.waitForFunction(() => window.colibriView.now && window.colibriView.now.t >= 10, null, { timeout: 30000 });
  await page.waitForTimeout(300);  // the next animation frame has drawn what came
  const seen = await page.evaluate(looks);
  await page.screenshot({ path: path.join(artifacts, 'view-simulate-circle.png'), fullPage: true });
  assert.deepEqual(errors, []);  // (before the flight's end closes the streams)
  const origin = new URL(await sim.url).origin;
  assert.deepEqual(asked.filter((u) => !u.startsWith(origin + '/') && !u.startsWith('data:')), [], 'requests beyond colibri');
  assert.ok(asked.some((u) => u.endsWith('/uPlot.iife.min.js')), 'uPlot not loaded from colibri');
  assert.equal(await sim.exited, 0, sim.err);
  // The camera image is there, and is a picture (not a blank).
  assert.equal(seen.camera.w, 640);
  assert.equal(seen.camera.h, 360);
  assert.ok(seen.camera.std > 5, `camera image flat: ${seen.camera.std}`);
  // The top view's estimate lies on a circle: its pixels' distance from their centre varies by
  // under 15 % of the radius, the radius 40 px or more.
  assert.ok(seen.top.n > 300, `estimate pixels in the top view: ${seen.top.n}`);
  assert.ok(seen.top.rm > 40 && seen.top.rsd / seen.top.rm < 0.15, `top view not a circle: ${JSON.stringify(seen.top)}`);
  // Four strips with data: the estimate and the reference drawn in each.
  for (const s of seen.strips) assert.ok(s.est > 150 && s.ref > 150, `a strip without data: ${JSON.stringify(seen.strips)}`);
  // The values shown are the log's at the time shown.
  const row = csv(log).find((r) => Math.abs(Number(r.t) - seen.t) < 1e-9);
  assert.ok(row, `no row at t = ${seen.t}`);
  ['x', 'y', 'z', 'yaw'].forEach((a, i) => {
    for (const k of ['ref', 'est', 'gt']) assert.equal(seen.shown[k][i], Number(row[`${k}_${a}`]).toFixed(4), `${k}_${a} at t ${seen.t}`);
  });
  // The strips lag the loop by at most 200 ms (99th percentile of the updates), the first image
  // within 1 s of the first row.
  // (The history a page gets as it opens is not lag: updates of its first second are left out.)
  const lags = seen.lags.filter((x) => x[0] > seen.lags[0][0] + 1000).map((x) => x[1]).sort((a, b) => a - b);
  const p99 = lags[Math.floor(0.99 * (lags.length - 1))];
  console.log(`     lag: median ${lags[Math.floor(lags.length / 2)].toFixed(1)} ms, p99 ${p99.toFixed(1)} ms, max ${lags[lags.length - 1].toFixed(1)} ms over ${lags.length} updates; first image ${(seen.firstFrameMs - seen.firstRowMs).toFixed(0)} ms after the first row`);
  assert.ok(p99 <= 200, `p99 lag ${p99} ms`);
  assert.ok(seen.firstFrameMs - seen.firstRowMs <= 1000, `first image ${seen.firstFrameMs - seen.firstRowMs} ms after the first row`);
  await page.close();
});

await check('the Land button lands an emulated flight', async () => {
  const page = await browser.newPage({ viewport: { width: 1560, height: 1000 } });
  const log = path.join(work, 'fly.csv');
  const emu = start(['emulate', '--params', params, '--mission', 'circle', '--lockstep', '--port-base', portBase, '--duration', '120']);
  await new Promise((r) => setTimeout(r, 500));
  const fly = start(['fly', 'circle', '--params', params, '--lockstep', '--drone', '127.0.0.1', '--port-base', portBase,
    '--out', log, '--view', '0', '--view-linger', '3']);
  try {
    await page.goto(await fly.url);
    await page.waitForSelector('#land', { state: 'visible' });
    assert.ok(await page.isVisible('#emergency'));
    await page.waitForFunction(() => window.colibriView.now && window.colibriView.now.status && window.colibriView.now.status.mission_s > 4,
      null, { timeout: 60000 });
    await page.screenshot({ path: path.join(artifacts, 'view-fly-emulator.png'), fullPage: true });
    await page.click('#land');
    assert.equal(await fly.exited, 10, `fly's status: ${fly.out} ${fly.err}`);  // as for Ctrl-C
    const text = fs.readFileSync(log, 'utf8');
    assert.ok(text.includes('end: land asked from the live view'), 'no land event in the log');
    assert.ok(text.includes('landed'), 'no landing in the log');
    assert.ok(/ended early: land asked from the live view; landed/.test(fly.out), fly.out);
  } finally {
    emu.kill();
    fly.kill();
    await page.close();
  }
});

await browser.close();
fs.rmSync(work, { recursive: true, force: true });
if (failures.length) {
  console.log(`${failures.length} failed: ${failures.join('; ')}`);
  process.exit(1);
}
console.log(`screenshots in ${artifacts}`);
