// The live view's page (docs/view.md): /info once, then /events (server-sent events) for the
// strips, the top view and the state, and /camera.mjpg for the camera. Nothing is loaded from
// anywhere but the colibri that serves it.
'use strict';

const AXES = ['x', 'y', 'z', 'yaw'];
const COLOURS = { ref: '#1f6fd1', est: '#e8590c', gt: '#222222', fix: '#2f9e44', mark: '#ff8c00', path: '#b8bfcc' };
// What the page has seen, for people and for the browser test.
const state = { info: null, messages: 0, now: null, lags: [], firstFrameMs: null, firstRowMs: null, events: [] };
window.colibriView = state;

const $ = (id) => document.getElementById(id);
const fixed = (v, n) => (v === null || v === undefined || Number.isNaN(v) ? '-' : Number(v).toFixed(n));

// Strip data: t, then per axis reference, estimate and truth, over the last history_s.
const strip = { t: [], ref: [[], [], [], []], est: [[], [], [], []], gt: [[], [], [], []] };
const trail = { ref: [], est: [], gt: [], fix: [] };  // top view, [x, y]
const TRAIL_MAX = 20000, FIX_MAX = 3000;
let plots = [];

function makePlots(info) {
  const width = Math.max(600, $('strips').clientWidth - 30);
  plots = AXES.map((axis, a) => {
    const line = { show: false };  // no markers on the points
    const series = [{}, { label: 'reference', stroke: COLOURS.ref, width: 1.5, points: line }, { label: 'estimate', stroke: COLOURS.est, width: 1.5, points: line }];
    if (info.truth) series.push({ label: 'truth', stroke: COLOURS.gt, width: 1, dash: [4, 3], points: line });
    const unit = axis === 'yaw' ? 'rad' : 'm';
    return new uPlot({
      width, height: 150, series, legend: { show: false },
      scales: { x: { time: false } },
      axes: [{ label: 't, s', size: 30 }, { label: `${axis}, ${unit}`, size: 60, space: 20 }],
      cursor: { show: false },
    }, [[], [], [], []].slice(0, series.length), $(`strip-${axis}`));
  });
}

function redrawPlots() {
  plots.forEach((p, a) => {
    const d = [strip.t, strip.ref[a], strip.est[a]];
    if (state.info.truth) d.push(strip.gt[a]);
    p.setData(d);
  });
}

// World to canvas: the box, the path, the mark and the trails all fit, with a margin.
function topBounds(info) {
  const xs = [], ys = [];
  for (const p of info.path) { xs.push(p[0]); ys.push(p[1]); }
  for (const m of info.mark) { xs.push(m[0]); ys.push(m[1]); }
  if (info.box) { xs.push(info.box[0][0], info.box[1][0]); ys.push(info.box[0][1], info.box[1][1]); }
  for (const q of trail.est.concat(trail.gt)) { xs.push(q[0]); ys.push(q[1]); }
  if (!xs.length) { xs.push(-1, 1); ys.push(-1, 1); }
  const cx = (Math.min(...xs) + Math.max(...xs)) / 2, cy = (Math.min(...ys) + Math.max(...ys)) / 2;
  const half = Math.max(0.5, Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys)) / 2 * 1.15;
  return { cx, cy, half };
}

function drawTop() {
  const c = $('top'), g = c.getContext('2d'), info = state.info;
  const b = topBounds(info), s = c.width / (2 * b.half);
  const X = (x) => c.width / 2 + (x - b.cx) * s, Y = (y) => c.height / 2 - (y - b.cy) * s;
  g.fillStyle = '#ffffff'; g.fillRect(0, 0, c.width, c.height);
  // A grid every 0.5 m.
  g.strokeStyle = '#eceef2'; g.lineWidth = 1;
  for (let v = Math.ceil((b.cx - b.half) * 2) / 2; v <= b.cx + b.half; v += 0.5) { g.beginPath(); g.moveTo(X(v), 0); g.lineTo(X(v), c.height); g.stroke(); }
  for (let v = Math.ceil((b.cy - b.half) * 2) / 2; v <= b.cy + b.half; v += 0.5) { g.beginPath(); g.moveTo(0, Y(v)); g.lineTo(c.width, Y(v)); g.stroke(); }
  if (info.box) {
    g.strokeStyle = '#c0392b'; g.setLineDash([6, 4]);
    g.strokeRect(X(info.box[0][0]), Y(info.box[1][1]), (info.box[1][0] - info.box[0][0]) * s, (info.box[1][1] - info.box[0][1]) * s);
    g.setLineDash([]);
  }
  const line = (pts, colour, width) => {
    if (pts.length < 2) return;
    g.strokeStyle = colour; g.lineWidth = width; g.beginPath();
    g.moveTo(X(pts[0][0]), Y(pts[0][1]));
    for (const p of pts) g.lineTo(X(p[0]), Y(p[1]));
    g.stroke();
  };
  line(info.path, COLOURS.path, 4);
  line(trail.ref, COLOURS.ref, 1.5);
  if (info.truth) line(trail.gt, COLOURS.gt, 1);
  line(trail.est, COLOURS.est, 2);
  g.fillStyle = COLOURS.fix;
  for (const f of trail.fix) g.fillRect(X(f[0]) - 1, Y(f[1]) - 1, 2, 2);
  g.fillStyle = COLOURS.mark;
  for (const m of info.mark) g.fillRect(X(m[0]) - 4, Y(m[1]) - 4, 8, 8);
  // The drone: where the filter puts it, its heading.
  const e = state.now && state.now.est;
  if (e) {
    const x = X(e[0]), y = Y(e[1]), h = e[3];
    g.fillStyle = COLOURS.est; g.beginPath();
    g.moveTo(x + 12 * Math.cos(h), y - 12 * Math.sin(h));
    g.lineTo(x + 6 * Math.cos(h + 2.5), y - 6 * Math.sin(h + 2.5));
    g.lineTo(x + 6 * Math.cos(h - 2.5), y - 6 * Math.sin(h - 2.5));
    g.closePath(); g.fill();
  }
}

function meter(id, value, limit, textId, unit) {
  const m = $(id);
  if (value === null || value === undefined || !limit) { m.value = 0; $(textId).textContent = '-'; return 0; }
  m.max = limit; m.low = 0.5 * limit; m.high = 0.8 * limit; m.optimum = 0; m.value = Math.min(value, limit);
  $(textId).textContent = `${fixed(value, 2)} of ${fixed(limit, 2)} ${unit}`;
  return value / limit;
}

function showState(msg) {
  const n = msg.now, info = state.info;
  $('phase').textContent = msg.phase;
  $('phase').className = 'badge ' + (/hover|emergency/.test(msg.phase) ? 'alarm' : msg.phase === 'flying' ? 'flying' : 'landed');
  if (msg.link) {
    $('v-rate').textContent = `${msg.link.rate_hz} Hz`;
    $('v-lost').textContent = `${msg.link.lost}`;
    $('v-fixes').textContent = `${msg.link.fixes_hz} /s`;
  }
  if (!n) return;
  $('v-t').textContent = `${fixed(n.t, 3)} s`;
  $('v-t').dataset.value = n.t;
  const st = n.status;
  $('v-mission').textContent = st ? `${fixed(st.mission_s, 2)} s` : '-';
  $('v-battery').textContent = st && st.battery >= 0 ? `${st.battery} %` : '-';
  for (const [key, v] of [['ref', n.ref], ['est', n.est], ['gt', n.gt], ['u', n.u]])
    AXES.forEach((axis, a) => { $(`v-${key}-${axis}`).textContent = v ? fixed(v[a], 4) : '-'; });
  const near = [];
  if (meter('g-std', st ? st.position_std : null, info.max_position_std, 'v-std', 'm') > 0.7) near.push('position std');
  if (meter('g-fix', st ? st.since_fix_s : null, info.max_fixless_s, 'v-since-fix', 's') > 0.7) near.push('no fix');
  if (msg.link && info.link_silence_s > 0 && meter('g-silence', msg.link.silence_s, info.link_silence_s, 'v-silence', 's') > 0.7) near.push('link silence');
  $('near').textContent = near.length ? `near: ${near.join(', ')}` : 'no failsafe near';
}

function take(msg) {
  state.messages++;
  if (msg.age_s !== undefined) {
    // When the newest row left the loop, on this page's clock; the first, and how late each is.
    const rowMs = msg.sent_ms - 1000 * msg.age_s;
    if (state.firstRowMs === null) state.firstRowMs = rowMs;
    state.lags.push([Date.now(), Date.now() - rowMs]);
    if (state.lags.length > 2000) state.lags.shift();
  }
  for (const p of msg.pts) {
    strip.t.push(p[0]);
    for (let a = 0; a < 4; a++) {
      strip.est[a].push(p[1] ? p[1][a] : null);
      strip.ref[a].push(p[2] ? p[2][a] : null);
      strip.gt[a].push(p[3] ? p[3][a] : null);
    }
    if (p[1]) trail.est.push([p[1][0], p[1][1]]);
    if (p[2]) trail.ref.push([p[2][0], p[2][1]]);
    if (p[3]) trail.gt.push([p[3][0], p[3][1]]);
  }
  for (const f of msg.fixes) trail.fix.push(f);
  for (const k of ['est', 'ref', 'gt']) if (trail[k].length > TRAIL_MAX) trail[k].splice(0, trail[k].length - TRAIL_MAX);
  if (trail.fix.length > FIX_MAX) trail.fix.splice(0, trail.fix.length - FIX_MAX);
  // The strips keep the last history_s of the log's clock.
  const last = strip.t.length ? strip.t[strip.t.length - 1] : 0;
  let cut = 0;
  while (cut < strip.t.length && strip.t[cut] < last - state.info.history_s) cut++;
  if (cut) {
    strip.t.splice(0, cut);
    for (const k of ['ref', 'est', 'gt']) for (const s of strip[k]) s.splice(0, cut);
  }
  for (const e of msg.events) {
    state.events.push(e);
    const li = document.createElement('li');
    li.textContent = `${fixed(e[0], 3)} s  ${e[1]}`;
    $('events').prepend(li);
    while ($('events').children.length > 200) $('events').lastChild.remove();
  }
  if (msg.now) state.now = msg.now;
  showState(msg);
  dirty = true;
}

let dirty = false;
function frame() {
  if (dirty && state.info) {
    dirty = false;
    redrawPlots();
    drawTop();
    const l = state.lags.slice(-50).map((x) => x[1]).sort((a, b) => a - b);
    if (l.length) $('lag').textContent = `lag ${Math.round(l[Math.floor(l.length / 2)])} ms`;
  }
  requestAnimationFrame(frame);
}

function control(path, question) {
  if (question && !window.confirm(question)) return;
  fetch(path, { method: 'POST' }).then((r) => r.text()).then((t) => { $('phase').textContent = t.trim(); });
}

async function start() {
  const info = await (await fetch('/info')).json();
  state.info = info;
  document.title = `colibri: ${info.title}`;
  $('title').textContent = `colibri ${info.title}`;
  $('hist').textContent = info.history_s;
  if (info.controls) {
    $('land').hidden = false;
    $('emergency').hidden = false;
    $('land').onclick = () => control('/land', null);
    // The motors stop in the air: asked once more.
    $('emergency').onclick = () => control('/emergency', 'Cut the motors now? The drone falls.');
  }
  if (info.camera) {
    $('camera').onload = () => { if (state.firstFrameMs === null) state.firstFrameMs = Date.now(); };
    $('camera').src = '/camera.mjpg';
  } else {
    $('camera').hidden = true;
    $('no-camera').hidden = false;
  }
  makePlots(info);
  drawTop();
  const es = new EventSource('/events');
  es.onmessage = (ev) => take(JSON.parse(ev.data));
  requestAnimationFrame(frame);
}

start();
