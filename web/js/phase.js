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
import { canvasPng, fileStem, saveButtons, svgDocument, xml } from './export.js';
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

// The figure is a list of shapes (a scene), drawn on the canvas and written
// as SVG by the same code: {rect: x, y, w, h, fill, hatch}, {path: points,
// stroke, width, dash, closed, fill}, {circle: x, y, r, fill, stroke, width},
// {text, x, y, align, baseline, size, rotate, sub}. Coordinates in CSS pixels.

const SUBSCRIPT = { 0: '₀', 1: '₁', 2: '₂', 3: '₃', 4: '₄', 5: '₅', 6: '₆', 7: '₇', 8: '₈', 9: '₉' };
/** "m2/m1" as "m₂/m₁": the digits after a letter as subscripts. */
const subscriptDigits = (name) => name.replace(/([A-Za-z])(\d+)/g,
  (m, a, d) => a + [...d].map((c) => SUBSCRIPT[c]).join(''));

function markerShapes(kind, x, y) {
  if (kind === 'hopf') return [{ circle: true, x, y, r: 5, fill: '#fff', stroke: '#000', width: 1.5 }];
  return [{ path: [[x, y - 6], [x + 5.5, y + 4], [x - 5.5, y + 4]], closed: true, fill: '#000',
    stroke: '#000', width: 1.5 }];  // pitchfork: a triangle
}

/** The scene of `result` in a `cssW` x `cssH` box, with what the legend needs. */
function scene(result, cssW, cssH) {
  const xs = result.x;
  const ys = result.R_MF;
  const grid = result.grid ?? [];
  const shapes = [{ rect: true, x: 0, y: 0, w: cssW, h: cssH, fill: BACKGROUND }];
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
    const hatched = p.converged === false;
    if (hatched) ++unsettled;
    shapes.push({ rect: true, cell: true, regime: cls, x: left, y: top, w: right - left, h: bottom - top,
      fill: colourOf(cls), hatch: hatched });
  }

  // Transitions: one line per (below, above) pair through its columns, over
  // a white halo; then the Hopf and pitchfork points.
  const lines = new Map();
  for (const t of result.transitions ?? []) {
    const key = `${t.below}|${t.above}`;
    if (!lines.has(key)) lines.set(key, []);
    lines.get(key).push(t);
  }
  const clip = { x: m.left, y: m.top, w, h };
  for (const [key, pts] of lines) {
    pts.sort((a, b) => a.x - b.x);
    const path = pts.map((t) => [px(t.x), py(t.R_MF)]);
    const dash = LINE_DASH[key] ?? [];
    shapes.push({ path, stroke: 'rgba(255,255,255,0.85)', width: 4.5, dash, clip });
    shapes.push({ path, stroke: '#000', width: 2, dash, clip, line: key });
    for (const [x, y] of path) shapes.push({ circle: true, x, y, r: 2.5, fill: '#000', clip });
  }
  for (const p of result.hopf ?? []) shapes.push(...markerShapes('hopf', px(p.x), py(p.R_MF)));
  for (const p of result.pitchfork ?? []) shapes.push(...markerShapes('pitchfork', px(p.x), py(p.R_MF)));

  // Axes: the frame, ticks and their values, the labels with their units.
  shapes.push({ rect: true, x: m.left + 0.5, y: m.top + 0.5, w: w - 1, h: h - 1, stroke: INK });
  for (const t of linearTicks(x0, x1)) {
    const x = Math.round(px(t)) + 0.5;
    shapes.push({ path: [[x, m.top + h], [x, m.top + h + 5]], stroke: INK, width: 1 });
    shapes.push({ text: fmt(t), x, y: m.top + h + 7, align: 'center', baseline: 'top', size: 12 });
  }
  for (const t of logTicks(ye[0], ye.at(-1))) {
    const y = Math.round(py(t)) + 0.5;
    shapes.push({ path: [[m.left - 5, y], [m.left, y]], stroke: INK, width: 1 });
    shapes.push({ text: fmt(t), x: m.left - 7, y, align: 'right', baseline: 'middle', size: 12 });
  }
  const xName = subscriptDigits(result.x_name ?? (result.axis === 'heavy_fraction' ? 'N2/N' : 'm2/m1'));
  const what = String(result.axis ?? 'x').replace(/_/g, ' ');
  shapes.push({ text: `${xName}, ${what} (dimensionless)`, x: m.left + w / 2, y: cssH - 4,
    align: 'center', baseline: 'bottom', size: 13, axis: 'x' });
  // R_MF: "MF" has no Unicode subscript letters, so it is set smaller and lower.
  const yName = result.y_name ?? 'R_MF';
  const [base, sub] = yName === 'R_MF' ? ['R', 'MF'] : [yName, ''];
  shapes.push({ text: base, sub, after: ', log scale (dimensionless)', x: 14, y: m.top + h / 2,
    align: 'center', baseline: 'middle', size: 13, rotate: -90, axis: 'y' });
  return { shapes, counts, unsettled, lines, cells: grid.length };
}

const INK = '#1d232b';

/** Paints `shapes` on `ctx`. */
function paint(ctx, shapes) {
  for (const sh of shapes) {
    ctx.save();
    if (sh.clip) {
      ctx.beginPath();
      ctx.rect(sh.clip.x, sh.clip.y, sh.clip.w, sh.clip.h);
      ctx.clip();
    }
    ctx.setLineDash(sh.dash ?? []);
    ctx.lineWidth = sh.width ?? 1;
    if (sh.rect) {
      if (sh.fill) {
        ctx.fillStyle = sh.fill;
        ctx.fillRect(sh.x, sh.y, sh.w, sh.h);
      }
      if (sh.stroke) {
        ctx.strokeStyle = sh.stroke;
        ctx.strokeRect(sh.x, sh.y, sh.w, sh.h);
      }
      if (sh.hatch) hatch(ctx, sh.x, sh.y, sh.w, sh.h);
    } else if (sh.path) {
      ctx.beginPath();
      sh.path.forEach(([x, y], k) => (k ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
      if (sh.closed) ctx.closePath();
      if (sh.fill) {
        ctx.fillStyle = sh.fill;
        ctx.fill();
      }
      ctx.strokeStyle = sh.stroke ?? INK;
      ctx.stroke();
    } else if (sh.circle) {
      ctx.beginPath();
      ctx.arc(sh.x, sh.y, sh.r, 0, 2 * Math.PI);
      if (sh.fill) {
        ctx.fillStyle = sh.fill;
        ctx.fill();
      }
      if (sh.stroke) {
        ctx.strokeStyle = sh.stroke;
        ctx.stroke();
      }
    } else if (sh.text !== undefined) {
      ctx.fillStyle = INK;
      ctx.translate(sh.x, sh.y);
      if (sh.rotate) ctx.rotate((sh.rotate * Math.PI) / 180);
      ctx.textBaseline = sh.baseline ?? 'alphabetic';
      const font = (px) => `${px}px system-ui, sans-serif`;
      ctx.font = font(sh.size ?? 12);
      const small = Math.round((sh.size ?? 12) * 0.75);
      const wBase = ctx.measureText(sh.text).width;
      ctx.font = font(small);
      const wSub = sh.sub ? ctx.measureText(sh.sub).width : 0;
      ctx.font = font(sh.size ?? 12);
      const wAfter = sh.after ? ctx.measureText(sh.after).width : 0;
      const total = wBase + wSub + wAfter;
      let x = sh.align === 'center' ? -total / 2 : sh.align === 'right' ? -total : 0;
      ctx.textAlign = 'left';
      ctx.fillText(sh.text, x, 0);
      x += wBase;
      if (sh.sub) {
        ctx.font = font(small);
        ctx.fillText(sh.sub, x, (sh.size ?? 12) * 0.3);
        x += wSub;
        ctx.font = font(sh.size ?? 12);
      }
      if (sh.after) ctx.fillText(sh.after, x, 0);
    }
    ctx.restore();
  }
}

const BASELINES = { top: 'hanging', middle: 'central', bottom: 'text-after-edge' };
const ANCHORS = { center: 'middle', right: 'end', left: 'start' };

/** The SVG markup of `shapes` (the hatch is a pattern, the clip a clipPath). */
function shapesSvg(shapes) {
  const n = (v) => Number(v.toFixed(2));
  const pts = (path) => path.map(([x, y]) => `${n(x)},${n(y)}`).join(' ');
  const dash = (d) => (d?.length ? ` stroke-dasharray="${d.join(' ')}"` : '');
  const out = [`<defs><pattern id="pd-hatch" width="7" height="7" patternUnits="userSpaceOnUse" ` +
    `patternTransform="rotate(-45)"><line x1="0" y1="0" x2="0" y2="7" stroke="${HATCH}" stroke-width="1"/>` +
    '</pattern></defs>'];
  const clips = new Map();
  for (const sh of shapes) {
    let clip = '';
    if (sh.clip) {
      const key = JSON.stringify(sh.clip);
      if (!clips.has(key)) {
        clips.set(key, `pd-clip-${clips.size}`);
        out.push(`<clipPath id="${clips.get(key)}"><rect x="${n(sh.clip.x)}" y="${n(sh.clip.y)}" ` +
          `width="${n(sh.clip.w)}" height="${n(sh.clip.h)}"/></clipPath>`);
      }
      clip = ` clip-path="url(#${clips.get(key)})"`;
    }
    const stroke = sh.stroke ? ` stroke="${sh.stroke}" stroke-width="${sh.width ?? 1}"${dash(sh.dash)}` : '';
    if (sh.rect) {
      const box = `x="${n(sh.x)}" y="${n(sh.y)}" width="${n(sh.w)}" height="${n(sh.h)}"`;
      const data = sh.cell ? ` class="cell" data-regime="${xml(sh.regime)}"` : '';
      out.push(`<rect${data} ${box} fill="${sh.fill ?? 'none'}"${stroke}${clip}/>`);
      if (sh.hatch) out.push(`<rect class="hatch" ${box} fill="url(#pd-hatch)"/>`);
    } else if (sh.path) {
      const tag = sh.closed ? 'polygon' : 'polyline';
      const data = sh.line ? ` class="transition" data-line="${xml(sh.line)}"` : '';
      out.push(`<${tag}${data} points="${pts(sh.path)}" fill="${sh.fill ?? 'none'}"${stroke}${clip}/>`);
    } else if (sh.circle) {
      out.push(`<circle cx="${n(sh.x)}" cy="${n(sh.y)}" r="${sh.r}" fill="${sh.fill ?? 'none'}"${stroke}${clip}/>`);
    } else if (sh.text !== undefined) {
      const rot = sh.rotate ? ` transform="rotate(${sh.rotate} ${n(sh.x)} ${n(sh.y)})"` : '';
      const cls = sh.axis ? ` class="axis-label" data-axis="${sh.axis}"` : '';
      const sub = sh.sub ? `<tspan font-size="${Math.round((sh.size ?? 12) * 0.75)}" dy="${(sh.size ?? 12) * 0.3}">` +
        `${xml(sh.sub)}</tspan>${sh.after ? `<tspan dy="${-(sh.size ?? 12) * 0.3}">${xml(sh.after)}</tspan>` : ''}`
        : xml(sh.after ?? '');
      out.push(`<text${cls} x="${n(sh.x)}" y="${n(sh.y)}" font-size="${sh.size ?? 12}" fill="${INK}" ` +
        `text-anchor="${ANCHORS[sh.align] ?? 'start'}" dominant-baseline="${BASELINES[sh.baseline] ?? 'auto'}"` +
        `${rot}>${xml(sh.text)}${sub}</text>`);
    }
  }
  return out.join('\n');
}

let drawn = null;  // {result, scene, cssW, cssH, legend} of the figure shown

/** Draws `result` (the gransim phase document) and fills the legend. */
function draw(result) {
  const xs = result.x;
  const ys = result.R_MF;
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
  const sc = scene(result, cssW, cssH);
  paint(ctx, sc.shapes);
  canvas.dataset.unconverged = String(sc.unsettled);
  canvas.dataset.drawn = String(sc.cells);
  const legend = fillLegend(sc.counts, sc.unsettled, sc.lines, result);
  drawn = { result, scene: sc, cssW, cssH, legend };
  setDownload(result);
  $('pd-figure').hidden = false;
}

/** What "save as PNG / SVG" saves: the figure with its legend. */
function saved() {
  if (!drawn) return null;
  const { result, scene: sc, cssW, cssH, legend } = drawn;
  const figure = result.figure ?? result.preset ?? $('pd-preset').value;
  const title = `Mean-field phase diagram ${figure}, ${result.x.length} × ${result.R_MF.length} grid`;
  return {
    name: fileStem('phase', figure, `${result.x.length}x${result.R_MF.length}`),
    png: () => canvasPng($('pd-canvas'), { title, legend, cssWidth: cssW }),
    svg: () => svgDocument({ width: cssW, height: cssH, title, body: shapesSvg(sc.shapes), legend }),
  };
}

/** Fills the page's legend; answers the same entries for the saved pictures (js/export.js). */
function fillLegend(counts, unsettled, lines, result) {
  const ul = $('pd-legend');
  ul.textContent = '';
  const entries = [];
  const item = (attrs, swatch, text, entry) => {
    entries.push({ label: text, ...entry });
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
      `${r} (${counts[r]} point${counts[r] === 1 ? '' : 's'})`,
    { marker: 'square', stroke: colourOf(r), fill: colourOf(r) });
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
      `${unsettled === 1 ? '' : 's'}; "converged": false in the JSON)`,
    { marker: 'square', stroke: HATCH, fill: '#ffffff' });
  }
  for (const [key, pts] of lines) {
    const [below, above] = key.split('|');
    const onsets = [...new Set(pts.map((t) => t.onset).filter(Boolean))].join(', ');
    const dash = (LINE_DASH[key] ?? []).join(' ');
    item({ line: key }, svg(`<line x1="1" y1="6" x2="29" y2="6" stroke="#000" stroke-width="2"
      stroke-dasharray="${dash}"/><circle cx="15" cy="6" r="2.5"/>`),
    `${below} → ${above}${onsets ? ` (${onsets})` : ''}`,
    { stroke: '#000', width: 2, dash: LINE_DASH[key] ?? [], marker: 'dot' });
  }
  if (result.hopf?.length) {
    item({ point: 'hopf' }, svg('<circle cx="15" cy="6" r="4.5" fill="#fff" stroke="#000" stroke-width="1.5"/>'),
      `Hopf point of the symmetric state (${result.hopf.length})`,
    { stroke: '#000', marker: 'ring', line: false });
  }
  if (result.pitchfork?.length) {
    item({ point: 'pitchfork' }, svg('<path d="M15 1 L20 10 L10 10 Z" stroke="#000" stroke-width="1.5"/>'),
      `pitchfork point (${result.pitchfork.length})`, { stroke: '#000', marker: 'dot', line: false });
  }
  return entries;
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
  saveButtons($('pd-figure'), saved);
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
