// The phase-diagram panel: POST /api/phase-diagrams for phase1 or phase2 on
// an nx x ny grid, GET the job every 300 ms for its progress, DELETE to
// cancel; once done, the `gransim phase` document (docs/mean-field.md) is
// drawn on a canvas: one colour per regime (a point with converged: false in
// the colour of its best verdict, hatched: the run ended at its horizon
// without settling, e.g. frozen near the symmetric state at large R_MF),
// x = m2/m1 or N2/N linear, R_MF logarithmic, the bisected
// transitions joined into lines by kind (below -> above), the Hopf and
// pitchfork points as markers, a legend, and a link that downloads the
// document. Server errors (4xx with {"error": {"message"}}) are shown in the
// panel. A finished job is deleted on the server once its result is here
// (the server keeps at most 8 jobs).
// Shown while the form's preset or the selected session is a mean-field one:
// app.js announces them with `granserve:preset` {name, model} and
// `granserve:session` {id, model} | null.
import { api } from './api.js';
import { pollJob } from './jobs.js';
import { fmt } from './physics.js';

const $ = (id) => document.getElementById(id);
const POLL_MS = 300;
const MAX_GRID = 64;  // the server's bound (docs/api.md)

// Okabe-Ito colours, distinguishable with the common colour-vision deficiencies.
export const REGIME_COLOURS = {
  symmetric: '#56b4e9',
  oscillating: '#e69f00',
  asymmetric: '#009e73',
};
const REGIME_ORDER = ['symmetric', 'oscillating', 'asymmetric'];
const HATCH = 'rgba(0,0,0,0.45)';  // over the cells of points without a verdict
// Transition lines by the regimes they separate; other pairs are drawn solid.
const LINE_DASH = {
  'symmetric|asymmetric': [],
  'symmetric|oscillating': [7, 4],
  'oscillating|asymmetric': [2, 3],
};
const BACKGROUND = '#ffffff';

let presetModel = null;
let sessionModel = null;
let job = null;        // {id} of the job being followed; a new object per job
let downloadUrl = null;


/** A regime's colour (magenta flags a regime this page does not know). */
const colourOf = (regime) => REGIME_COLOURS[regime] ?? '#ff00ff';

/** Diagonal lines across the rectangle (x, y, w, h), clipped to it. */
function hatch(ctx, x, y, w, h) {
  ctx.save();
  ctx.beginPath();
  ctx.rect(x, y, w, h);
  ctx.clip();
  ctx.strokeStyle = HATCH;
  ctx.lineWidth = 1;
  ctx.beginPath();
  for (let d = -h; d < w; d += 7) {
    ctx.moveTo(x + d, y + h);
    ctx.lineTo(x + d + h, y);
  }
  ctx.stroke();
  ctx.restore();
}

// The panel is always there (it was hidden unless a mean-field preset or
// session was selected, and the page starts on an event-driven one, so
// nobody found it); it opens by itself when the mean field is chosen.
function updateVisibility() {
  $('phase-view').hidden = false;
  const details = $('phase-view').closest('details');
  if (details && (presetModel === 'meanfield' || sessionModel === 'meanfield')) details.open = true;
}

function setState(state, text = '') {
  $('phase-view').dataset.state = state;
  $('pd-status').textContent = text;
  const active = state === 'submitting' || state === 'queued' || state === 'running';
  $('pd-compute').disabled = active;
  $('pd-cancel').disabled = !active || !job?.id;
  $('pd-preset').disabled = active;
  $('pd-nx').disabled = active;
  $('pd-ny').disabled = active;
}

function showError(message) {
  const e = $('pd-error');
  e.textContent = message;
  e.hidden = !message;
}

function readGrid(id) {
  const raw = $(id).value.trim();
  // Sent as typed (a non-number as null): the server names the bad key.
  return raw === '' ? null : Number.isFinite(Number(raw)) ? Number(raw) : raw;
}

async function compute() {
  showError('');
  if (job) return;
  const mine = {};
  job = mine;
  setState('submitting', 'submitting…');
  $('pd-progress').value = 0;
  const body = {
    preset: $('pd-preset').value,
    config: { sweep: { nx: readGrid('pd-nx'), ny: readGrid('pd-ny') } },
  };
  let status;
  try {
    status = await api.phaseCreate(body);
  } catch (e) {
    if (job === mine) job = null;
    showError(e.message);
    setState('error', '');
    return;
  }
  if (job !== mine) return;
  mine.id = status.id;
  follow(mine, status);
}

/** Shows `status` of job `mine` and follows it until it ends. */
async function follow(mine, status) {
  let last;
  try {
    last = await pollJob({ status, fetch: api.phaseJob, isCurrent: () => job === mine,
      onStatus: showProgress, interval: POLL_MS });
  } catch (e) {
    if (job !== mine) return;
    job = null;
    showError(e.message);
    setState('error', '');
    return;
  }
  if (!last) return;  // another job, or a cancel, took over
  job = null;
  if (last.state === 'done') {
    setState('drawing', 'drawing…');
    try {
      draw(last.result);
      setState('drawn', `done: ${last.result.grid.length} grid points, ` +
        `${last.progress?.runs ?? last.result.runs} runs in ${fmt(last.seconds)} s`);
    } catch (e) {
      showError(`cannot draw the result: ${e.message}`);
      setState('error', '');
    }
    // The result is here now: free the job's place on the server.
    api.phaseCancel(last.id).catch((e) => showError(`DELETE ${last.id}: ${e.message}`));
    return;
  }
  if (last.state === 'failed') {
    const err = last.error;
    showError(`job ${last.id} failed: ${err?.message ?? err ?? 'no reason given'}`);
  }
  setState(last.state, last.state === 'cancelled' ? `job ${last.id} cancelled` : '');
}

function showProgress(s) {
  const p = s.progress ?? {};
  const gridRuns = p.grid_runs ?? 0;
  const frac = Number.isFinite(p.grid_fraction) ? p.grid_fraction : 0;
  // The grid's share while it runs; then the bisection, whose length is not
  // known in advance: the bar stays full (it jumped back to an empty,
  // indeterminate one) and the text says what is being done.
  $('pd-progress').value = s.state === 'done' || frac >= 1 ? 1 : frac;
  let text = `job ${s.id}: ${s.state}`;
  if (s.state === 'running') {
    text += frac < 1
      ? `, grid ${Math.min(p.runs ?? 0, gridRuns)} / ${gridRuns} runs`
      : `, grid done; bisecting the transitions (${p.runs} runs)`;
  }
  if (s.state === 'queued' || s.state === 'running') setState(s.state, text);
}

async function cancel() {
  const mine = job;
  if (!mine?.id) return;
  job = null;
  setState('cancelling', `cancelling ${mine.id}…`);
  try {
    await api.phaseCancel(mine.id);
    setState('cancelled', `job ${mine.id} cancelled`);
  } catch (e) {
    showError(e.message);
    setState('error', '');
  }
}

// ---------------------------------------------------------------- drawing --

/** Cell edges around grid values `v` (midpoints; half a step beyond the ends). */
function edges(v) {
  if (v.length === 1) return [v[0] - 0.5, v[0] + 0.5];
  const out = [v[0] - (v[1] - v[0]) / 2];
  for (let i = 1; i < v.length; i++) out.push((v[i - 1] + v[i]) / 2);
  out.push(v.at(-1) + (v.at(-1) - v.at(-2)) / 2);
  return out;
}

function nearest(values, v) {
  let best = 0;
  for (let i = 1; i < values.length; i++) {
    if (Math.abs(values[i] - v) < Math.abs(values[best] - v)) best = i;
  }
  return best;
}

/** About `n` round ticks in [lo, hi]. */
function linearTicks(lo, hi, n = 6) {
  const raw = (hi - lo) / n;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((k) => k * mag).find((s) => s >= raw) ?? 10 * mag;
  const out = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + 1e-9 * step; t += step) {
    out.push(Number(t.toPrecision(10)));
  }
  return out;
}

/** 1, 2, 5 times the powers of ten in [lo, hi] (lo > 0). */
function logTicks(lo, hi) {
  const out = [];
  for (let e = Math.floor(Math.log10(lo)); e <= Math.ceil(Math.log10(hi)); e++) {
    for (const k of [1, 2, 5]) {
      const t = k * 10 ** e;
      if (t >= lo * (1 - 1e-9) && t <= hi * (1 + 1e-9)) out.push(Number(t.toPrecision(6)));
    }
  }
  return out;
}

function marker(ctx, kind, x, y) {
  ctx.save();
  ctx.setLineDash([]);
  ctx.lineWidth = 1.5;
  ctx.strokeStyle = '#000';
  ctx.beginPath();
  if (kind === 'hopf') {
    ctx.fillStyle = '#fff';
    ctx.arc(x, y, 5, 0, 2 * Math.PI);
  } else {  // pitchfork: a triangle
    ctx.fillStyle = '#000';
    ctx.moveTo(x, y - 6);
    ctx.lineTo(x + 5.5, y + 4);
    ctx.lineTo(x - 5.5, y + 4);
    ctx.closePath();
  }
  ctx.fill();
  ctx.stroke();
  ctx.restore();
}

/** Draws `result` (the gransim phase document) and fills the legend. */
function draw(result) {
  const xs = result.x;
  const ys = result.R_MF;
  const grid = result.grid ?? [];
  if (!Array.isArray(xs) || !Array.isArray(ys) || !xs.length || !ys.length) {
    throw new Error('the result has no x or R_MF grid');
  }
  const canvas = $('pd-canvas');
  // As wide as the phase panel's content box (never wider: at 1024 px the
  // panel is ~500 px); style.css also caps it at 100 % of its container.
  const panel = $('phase-view');
  const cs = panel ? getComputedStyle(panel) : null;
  const inset = cs ? ['paddingLeft', 'paddingRight', 'borderLeftWidth', 'borderRightWidth']
    .reduce((sum, k) => sum + (parseFloat(cs[k]) || 0), 0) : 0;
  const outer = panel ? panel.getBoundingClientRect().width : 0;
  const room = outer > 0 ? Math.floor(outer - inset) - 2 : 640;
  const cssW = Math.max(240, Math.min(760, room));
  const cssH = Math.round(cssW * 0.62);
  const dpr = window.devicePixelRatio || 1;
  canvas.style.width = `${cssW}px`;
  canvas.style.height = `${cssH}px`;
  canvas.width = Math.round(cssW * dpr);
  canvas.height = Math.round(cssH * dpr);
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = BACKGROUND;
  ctx.fillRect(0, 0, cssW, cssH);

  const m = { left: 62, right: 16, top: 14, bottom: 46 };
  const w = cssW - m.left - m.right;
  const h = cssH - m.top - m.bottom;
  const xe = edges(xs);
  const ye = edges(ys.map(Math.log10)).map((v) => 10 ** v);
  const [x0, x1] = [xe[0], xe.at(-1)];
  const [ly0, ly1] = [Math.log10(ye[0]), Math.log10(ye.at(-1))];
  const px = (x) => m.left + ((x - x0) / (x1 - x0)) * w;
  const py = (R) => m.top + h - ((Math.log10(R) - ly0) / (ly1 - ly0)) * h;

  // Cells, rounded to whole pixels so that neighbours meet without seams.
  const counts = {};
  let unsettled = 0;
  for (const p of grid) {
    const cls = p.regime;  // the best verdict when not converged (hatched below)
    counts[cls] = (counts[cls] ?? 0) + 1;
    const i = nearest(xs, p.x);
    const j = nearest(ys, p.R_MF);
    const left = Math.round(px(xe[i]));
    const right = Math.round(px(xe[i + 1]));
    const top = Math.round(py(ye[j + 1]));
    const bottom = Math.round(py(ye[j]));
    ctx.fillStyle = colourOf(cls);
    ctx.fillRect(left, top, right - left, bottom - top);
    if (p.converged === false) {
      hatch(ctx, left, top, right - left, bottom - top);
      ++unsettled;
    }
  }
  canvas.dataset.unconverged = String(unsettled);

  // Transitions: one line per (below, above) pair through its columns.
  ctx.save();
  ctx.beginPath();
  ctx.rect(m.left, m.top, w, h);
  ctx.clip();
  const lines = new Map();
  for (const t of result.transitions ?? []) {
    const key = `${t.below}|${t.above}`;
    if (!lines.has(key)) lines.set(key, []);
    lines.get(key).push(t);
  }
  for (const [key, pts] of lines) {
    pts.sort((a, b) => a.x - b.x);
    const path = () => {
      ctx.beginPath();
      pts.forEach((t, k) => (k ? ctx.lineTo(px(t.x), py(t.R_MF)) : ctx.moveTo(px(t.x), py(t.R_MF))));
    };
    ctx.setLineDash(LINE_DASH[key] ?? []);
    ctx.lineWidth = 4.5;
    ctx.strokeStyle = 'rgba(255,255,255,0.85)';
    path();
    ctx.stroke();
    ctx.lineWidth = 2;
    ctx.strokeStyle = '#000';
    path();
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.fillStyle = '#000';
    for (const t of pts) {
      ctx.beginPath();
      ctx.arc(px(t.x), py(t.R_MF), 2.5, 0, 2 * Math.PI);
      ctx.fill();
    }
  }
  for (const p of result.hopf ?? []) marker(ctx, 'hopf', px(p.x), py(p.R_MF));
  for (const p of result.pitchfork ?? []) marker(ctx, 'pitchfork', px(p.x), py(p.R_MF));
  ctx.restore();

  // Axes.
  ctx.strokeStyle = '#1d232b';
  ctx.lineWidth = 1;
  ctx.setLineDash([]);
  ctx.strokeRect(m.left + 0.5, m.top + 0.5, w - 1, h - 1);
  ctx.fillStyle = '#1d232b';
  ctx.font = '12px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'top';
  for (const t of linearTicks(x0, x1)) {
    const x = Math.round(px(t)) + 0.5;
    ctx.beginPath();
    ctx.moveTo(x, m.top + h);
    ctx.lineTo(x, m.top + h + 5);
    ctx.stroke();
    ctx.fillText(fmt(t), x, m.top + h + 7);
  }
  ctx.textAlign = 'right';
  ctx.textBaseline = 'middle';
  for (const t of logTicks(ye[0], ye.at(-1))) {
    const y = Math.round(py(t)) + 0.5;
    ctx.beginPath();
    ctx.moveTo(m.left - 5, y);
    ctx.lineTo(m.left, y);
    ctx.stroke();
    ctx.fillText(fmt(t), m.left - 7, y);
  }
  const xName = result.x_name ?? (result.axis === 'heavy_fraction' ? 'N2/N' : 'm2/m1');
  ctx.font = '13px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'bottom';
  ctx.fillText(`${xName}  (${result.axis ?? 'x'})`, m.left + w / 2, cssH - 4);
  ctx.save();
  ctx.translate(14, m.top + h / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.textBaseline = 'middle';
  ctx.fillText(`${result.y_name ?? 'R_MF'}  (log scale)`, 0, 0);
  ctx.restore();

  canvas.dataset.drawn = String(grid.length);
  fillLegend(counts, unsettled, lines, result);
  setDownload(result);
  $('pd-figure').hidden = false;
}

function fillLegend(counts, unsettled, lines, result) {
  const ul = $('pd-legend');
  ul.textContent = '';
  const item = (attrs, swatch, text) => {
    const li = document.createElement('li');
    for (const [k, v] of Object.entries(attrs)) li.dataset[k] = v;
    li.append(swatch, document.createTextNode(text));
    ul.append(li);
  };
  for (const r of REGIME_ORDER.filter((k) => counts[k]).concat(
    Object.keys(counts).filter((k) => !REGIME_ORDER.includes(k)))) {
    const s = document.createElement('span');
    s.className = 'swatch';
    s.style.background = colourOf(r);
    item({ regime: r, colour: colourOf(r) }, s,
      `${r} (${counts[r]} point${counts[r] === 1 ? '' : 's'})`);
  }
  const svg = (inner) => {
    const s = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
    s.setAttribute('width', '30');
    s.setAttribute('height', '12');
    s.setAttribute('class', 'line-key');
    s.innerHTML = inner;
    return s;
  };
  if (unsettled) {
    item({ hatch: 'unconverged' }, svg(`<rect x="8" y="0" width="14" height="12" fill="#fff"
      stroke="rgb(0 0 0 / 0.25)"/><path d="M8 12 L20 0 M8 5 L13 0 M15 12 L22 5" stroke="${HATCH}"/>`),
    `hatched: no verdict within the run's horizon, best guess shown (${unsettled} point` +
      `${unsettled === 1 ? '' : 's'}; "converged": false in the JSON)`);
  }
  for (const [key, pts] of lines) {
    const [below, above] = key.split('|');
    const onsets = [...new Set(pts.map((t) => t.onset).filter(Boolean))].join(', ');
    const dash = (LINE_DASH[key] ?? []).join(' ');
    item({ line: key }, svg(`<line x1="1" y1="6" x2="29" y2="6" stroke="#000" stroke-width="2"
      stroke-dasharray="${dash}"/><circle cx="15" cy="6" r="2.5"/>`),
    `${below} → ${above}${onsets ? ` (${onsets})` : ''}`);
  }
  if (result.hopf?.length) {
    item({ point: 'hopf' }, svg('<circle cx="15" cy="6" r="4.5" fill="#fff" stroke="#000" stroke-width="1.5"/>'),
      `Hopf point of the symmetric state (${result.hopf.length})`);
  }
  if (result.pitchfork?.length) {
    item({ point: 'pitchfork' }, svg('<path d="M15 1 L20 10 L10 10 Z" stroke="#000" stroke-width="1.5"/>'),
      `pitchfork point (${result.pitchfork.length})`);
  }
}

function setDownload(result) {
  if (downloadUrl) URL.revokeObjectURL(downloadUrl);
  downloadUrl = URL.createObjectURL(new Blob([JSON.stringify(result, null, 1)],
    { type: 'application/json' }));
  const a = $('pd-download');
  a.href = downloadUrl;
  const grid = `${result.x.length}x${result.R_MF.length}`;
  a.download = `granserve-${result.figure ?? result.preset ?? 'phase'}-${grid}.json`;
  a.hidden = false;
}

// ------------------------------------------------------------------ setup ---

function setup() {
  for (const id of ['pd-nx', 'pd-ny']) $(id).max = String(MAX_GRID);
  $('pd-compute').addEventListener('click', () => compute());
  $('pd-cancel').addEventListener('click', () => cancel());
  document.addEventListener('granserve:preset', (e) => {
    presetModel = e.detail?.model ?? null;
    const name = e.detail?.name;
    if (!job && (name === 'phase1' || name === 'phase2')) $('pd-preset').value = name;
    updateVisibility();
  });
  document.addEventListener('granserve:session', (e) => {
    sessionModel = e.detail?.model ?? null;
    updateVisibility();
  });
  setState('idle', '');
}

setup();
