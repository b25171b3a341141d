// The sweep panel: one axis of `gransim sweep` on the server. POST
// /api/sweeps with a preset, one axis ("key=v1,v2,..." or
// "key=lo:hi:n[:log]", exactly as the API takes it), seeds S0:S1 and a
// number of cycles; GET /api/sweeps/{id} every 300 ms for its progress and
// points table; DELETE to cancel. One derived quantity of the points' records
// (docs/sweeps.md: the left fractions of the heaviest and lightest species,
// their sd, the switches, the regime's confidence, each species' temperature)
// is plotted with uPlot against the axis value, as the points finish: one
// marker per point (the seeds at one axis value are separate markers) and the
// mean over the seeds as a line. Failed points are listed, not plotted; done
// points without the quantity (no regime under 35 samples, say) are counted.
// Server errors (4xx with {"error": {"message"}}) are shown next to the form
// as the server words them. Once the sweep ends, a link downloads its points
// table (GET /api/sweeps/{id}?format=csv). A new sweep replaces the plot,
// not the earlier sweep: that stays on the server with its points (GET
// /api/sweeps lists them, DELETE forgets one), so nothing run is lost; past
// the server's 8 kept sweeps its 429 is shown as it words it. Cancel
// deletes the running sweep.
// Shown while the form's preset or the selected session is an event-driven
// one (a sweep runs the EDMD model), and while a sweep runs: app.js announces
// them with `granserve:preset` {name, model} and `granserve:session`
// {id, model} | null, as for js/phase.js.
import uPlot from '../node_modules/uplot/dist/uPlot.esm.js';
import { api, urls } from './api.js';
import { fileStem, saveButtons, uplotPng, uplotSvg } from './export.js';
import { parameterLabel } from './form.js';
import { pollJob } from './jobs.js';
import { fmt } from './physics.js';

const $ = (id) => document.getElementById(id);
const POLL_MS = 300;
const MAX_SEEDS = 1000;  // gransim sweep's bound on --seeds; the server's 256 points come after

// The record's fields (core/analysis/sweep_record.h), named as points.csv's
// columns; the temperatures are added per species of the preset.
// The default is the spread of the heavy grains' left fraction: ~0 when
// they are spread evenly, ~0.5 when they cluster on one side and switch.
// (The mean is ~0.5 whether the state is symmetric or bistable.)
const DEFAULT_QUANTITY = 'heavy_left_sd';
// `axis` is the plot's y label, with its unit.
const QUANTITIES = [
  { key: 'heavy_left_sd', label: 'heavy_left_sd', text: 'heaviest species: left fraction, sd (0: even, 0.5: clustered)',
    axis: 'heavy left fraction, sd (0 to 0.5)' },
  { key: 'heavy_left_mean', label: 'heavy_left_mean', text: 'heaviest species: left fraction, mean',
    axis: 'heavy left fraction, mean (0 to 1)' },
  { key: 'light_left_mean', label: 'light_left_mean', text: 'lightest species: left fraction, mean',
    axis: 'light left fraction, mean (0 to 1)' },
  { key: 'light_left_sd', label: 'light_left_sd', text: 'lightest species: left fraction, sd',
    axis: 'light left fraction, sd (0 to 0.5)' },
  { key: 'switches', label: 'switches', text: 'switches of the heaviest species',
    axis: 'switches of the heavy grains (per run)' },
  { key: 'regime_confidence', label: 'regime_confidence', text: 'confidence of the regime label',
    axis: 'regime confidence (0 to 1)' },
];
const MARKER = '#1f4080';
// The points' colour says their regime (the record's label, as the regime
// badge under the occupation chart colours it).
const REGIMES = [
  ['symmetric', '#2f7d32'], ['asymmetric', '#b26a00'], ['bistable', '#1f4080'],
  ['oscillating', '#6a3d9a'], ['', '#8a8f98'],
];
const MEAN = '#d55e00';

let presets = [];       // GET /api/presets' summaries
let formPreset = null;  // the form's preset, {name, model}
let sessionModel = null;
let sweep = null;       // {id, log} of the sweep being followed; a new object per sweep
let shown = null;       // the last status shown: {id, status, log, kept}
let plot = null;
let signature = '';     // what the plot was drawn from

const isActive = (state) => state === 'submitting' || state === 'queued' || state === 'running';

function updateVisibility() {
  const view = $('sweep-view');
  view.hidden = formPreset?.model !== 'edmd' && sessionModel !== 'edmd' &&
    !isActive(view.dataset.state);
}

function setState(state, text = '') {
  $('sweep-view').dataset.state = state;
  $('sw-status').textContent = text;
  const active = isActive(state);
  $('sw-start').disabled = active;
  $('sw-cancel').disabled = !active || !sweep?.id;
  for (const id of ['sw-preset', 'sw-key', 'sw-values', 'sw-seeds', 'sw-cycles']) $(id).disabled = active;
  updateVisibility();
}

function showError(message) {
  const e = $('sw-error');
  e.textContent = message;
  e.hidden = !message;
}

// ------------------------------------------------------------------ form ---

// The default axis of a sweep on a preset: the paper's own control across
// its transition, so that the default sweep shows a regime change. The
// panels4 family (and snapshot, the same mixture) crosses it in the box
// width: Lx = 160, 120, 80, 62 sigma (sigma = 0.5 cm) go from symmetric to
// oscillating to clustered; panels4dp (m2/m1 = 2) its own widths; panels4-freq
// the frequency at Lx = 68 sigma (37, 47, 50, 52 Hz). 20000 cycles a point:
// a stay lasts ~1e4 cycles at the default drive. Others sweep the frequency.
const DEFAULT_AXES = [
  [/^(panels4-[A-D]|snapshot)$/, 'box.width', '31,40,60,80'],
  [/^panels4dp-/, 'box.width', '80,100,110,120'],
  [/^panels4-freq-/, 'drive.frequency', '37,47,50,52'],
];

/** The default axis of `preset` ({key, values}). */
export function defaultAxis(preset) {
  const hit = DEFAULT_AXES.find(([re]) => re.test(preset ?? ''));
  return hit ? { key: hit[1], values: hit[2] } : { key: 'drive.frequency', values: '40:55:4' };
}

let axisEdited = false;  // the user typed an axis: a preset change keeps it

/** Puts `preset`'s default axis in the form, unless the user wrote one. */
function suggestAxis() {
  if (axisEdited) return;
  const { key, values } = defaultAxis($('sw-preset').value);
  $('sw-key').value = key;
  $('sw-values').value = values;
}

function fillPresets() {
  const select = $('sw-preset');
  const keep = select.value;
  select.textContent = '';
  for (const p of presets) {
    if ((p.model ?? p.parameters?.model ?? 'edmd') !== 'edmd') continue;  // a sweep runs the EDMD model
    const opt = document.createElement('option');
    opt.value = p.name;
    opt.textContent = p.name;
    select.append(opt);
  }
  const want = [keep, formPreset?.model === 'edmd' ? formPreset.name : null, 'panels4-C']
    .find((n) => n && presets.some((p) => p.name === n));
  if (want) select.value = want;
  suggestAxis();
}

/** "S0:S1" (inclusive) or "S" as an array of seeds; "" as undefined (the
 *  config's own seed). Throws with the field's name otherwise. */
export function parseSeeds(raw) {
  const text = raw.trim();
  if (text === '') return undefined;
  const m = /^(\d+)(?:\s*:\s*(\d+))?$/.exec(text);
  const s0 = m ? Number(m[1]) : NaN;
  const s1 = m ? Number(m[2] ?? m[1]) : NaN;
  if (!m || !Number.isSafeInteger(s0) || !Number.isSafeInteger(s1) || s1 < s0 ||
      s1 - s0 + 1 > MAX_SEEDS) {
    throw new Error(`seeds: "${text}": allowed S0:S1 (integers, S0 <= S1, both included, ` +
      `at most ${MAX_SEEDS} seeds) or one seed S, as gransim sweep --seeds`);
  }
  return Array.from({ length: s1 - s0 + 1 }, (_, k) => s0 + k);
}

function readBody() {
  const body = {
    preset: $('sw-preset').value,
    axes: [`${$('sw-key').value.trim()}=${$('sw-values').value.trim()}`],
  };
  const seeds = parseSeeds($('sw-seeds').value);
  if (seeds) body.seeds = seeds;
  const raw = $('sw-cycles').value.trim();
  // Sent as typed (a non-number as a string): the server names the bad key;
  // none at all is its "give exactly one of cycles, time, events".
  if (raw !== '') body.cycles = Number.isFinite(Number(raw)) ? Number(raw) : raw;
  return body;
}

async function start() {
  showError('');
  if (sweep) return;
  let body;
  try {
    body = readBody();
  } catch (e) {
    showError(e.message);
    setState('error', '');
    return;
  }
  const mine = { log: /:log$/.test(body.axes[0]) };
  sweep = mine;
  setState('submitting', 'submitting…');
  $('sw-progress').value = 0;
  let status;
  try {
    status = await api.sweepCreate(body);
  } catch (e) {
    if (sweep === mine) sweep = null;
    showError(e.message);
    setState('error', '');
    return;
  }
  mine.id = status.id;
  if (sweep !== mine) return;
  shown = { id: status.id, status, log: mine.log, kept: true };
  clearPlot();
  $('sw-csv').hidden = true;
  follow(mine, status);
}

/** Shows `status` of sweep `mine` and follows it until it ends. */
async function follow(mine, status) {
  let last;
  try {
    last = await pollJob({ status, fetch: api.sweep, isCurrent: () => sweep === mine,
      onStatus: show, interval: POLL_MS });
  } catch (e) {
    if (sweep !== mine) return;
    sweep = null;
    if (e.status === 404 && shown?.id === mine.id) shown.kept = false;
    showError(e.message);
    setState('error', '');
    return;
  }
  if (!last) return;  // another sweep, or a cancel, took over
  sweep = null;
  const p = last.progress ?? {};
  if (last.state === 'failed') {
    const err = last.error;
    showError(`sweep ${last.id} failed: ${err?.message ?? err ?? 'no reason given'}`);
  }
  setState(last.state, `sweep ${last.id} ${last.state}: ${p.done ?? 0} / ${p.points ?? 0} ` +
    `points done${p.failed ? `, ${p.failed} failed` : ''}, in ${fmt(last.seconds)} s`);
  if (last.state === 'done' || last.state === 'failed') setCsv(last);
}

/** The progress of `status` and, when points finished, the plot. */
function show(status) {
  if (shown?.id === status.id) shown.status = status;
  const p = status.progress ?? {};
  const view = $('sweep-view');
  view.dataset.points = String(p.points ?? 0);
  view.dataset.done = String(p.done ?? 0);
  view.dataset.failed = String(p.failed ?? 0);
  view.dataset.sweep = status.id;
  $('sw-progress').value = Number.isFinite(p.fraction) ? p.fraction : 0;
  if (isActive(status.state)) {
    setState(status.state, `sweep ${status.id}: ${status.state}, ${p.done ?? 0} / ${p.points ?? 0} ` +
      `points done${p.failed ? `, ${p.failed} failed` : ''}`);
  }
  if (Array.isArray(status.points)) drawPoints();
}

function setCsv(status) {
  const a = $('sw-csv');
  a.href = urls.sweepCsv(status.id);
  a.download = `granserve-sweep-${status.id}-points.csv`;
  a.hidden = false;
}

async function cancel() {
  const mine = sweep;
  if (!mine?.id) return;
  sweep = null;
  setState('cancelling', `cancelling ${mine.id}…`);
  try {
    await api.sweepDelete(mine.id);
    if (shown?.id === mine.id) shown.kept = false;
    const p = shown?.status?.progress ?? {};
    setState('cancelled', `sweep ${mine.id} cancelled after ${p.done ?? 0} / ${p.points ?? 0} points`);
  } catch (e) {
    showError(e.message);
    setState('error', '');
  }
}

// ------------------------------------------------------------------ plot ---

/** The quantities of the select: the record's fields, then T of each species. */
function fillQuantities(speciesNames) {
  const select = $('sw-quantity');
  const keep = select.value || DEFAULT_QUANTITY;
  const all = QUANTITIES.concat(speciesNames.map((name, k) => ({
    key: `temperature.${k}`, label: `T(${name})`, text: `temperature of ${name}, time average (erg)`,
    axis: `T of ${name}, time average (erg)`,
  })));
  if (select.dataset.list === JSON.stringify(all.map((q) => q.key + q.label))) return all;
  select.dataset.list = JSON.stringify(all.map((q) => q.key + q.label));
  select.textContent = '';
  for (const q of all) {
    const opt = document.createElement('option');
    opt.value = q.key;
    opt.textContent = `${q.label}: ${q.text}`;
    select.append(opt);
  }
  select.value = all.some((q) => q.key === keep) ? keep : DEFAULT_QUANTITY;
  return all;
}

function speciesOf(status) {
  const p = presets.find((x) => x.name === status.preset);
  const names = (p?.parameters?.species ?? []).map((s, k) => s.name ?? `species ${k}`);
  const n = Math.max(names.length, ...(status.points ?? []).map((pt) => pt.record?.temperature?.length ?? 0));
  return Array.from({ length: n }, (_, k) => names[k] ?? `species ${k}`);
}

function valueOf(record, key) {
  if (!record) return null;
  const [field, k] = key.split('.');
  const v = k === undefined ? record[field] : record[field]?.[Number(k)];
  return typeof v === 'number' && Number.isFinite(v) ? v : null;
}

const describe = (pt, axisKey) => `point ${pt.id} (${axisKey}=${JSON.stringify(pt.values?.[axisKey])}, ` +
  `seed ${pt.seed})`;

/** Forgets the previous sweep's plot, note and failed points. */
function clearPlot() {
  if (plot) plot.destroy();
  plot = null;
  signature = '';
  $('sw-plot').textContent = '';
  $('sw-plot').dataset.markers = '0';
  $('sw-note').textContent = '';
  $('sw-failed').textContent = '';
  $('sw-failed').hidden = true;
  $('sw-figure').hidden = true;
}

/** Draws the done points of the shown sweep for the chosen quantity. */
function drawPoints() {
  const status = shown?.status;
  if (!status || !Array.isArray(status.points)) return;
  const quantities = fillQuantities(speciesOf(status));
  const q = quantities.find((x) => x.key === $('sw-quantity').value) ?? quantities[0];
  const axis = status.axes?.[0] ?? { key: 'axis', values: [] };
  const sig = JSON.stringify([status.id, q.key, status.points.map((p) => p.status)]);
  if (sig === signature && plot) return;
  signature = sig;

  const values = axis.values ?? [];
  const numeric = values.every((v) => typeof v === 'number');
  const log = numeric && shown.log && values.every((v) => v > 0);
  const xOf = (v) => (numeric ? v : values.findIndex((w) => JSON.stringify(w) === JSON.stringify(v)));

  const entries = [];
  const missing = [];
  const failed = [];
  for (const pt of status.points) {
    if (pt.status === 'failed') failed.push(pt);
    if (pt.status !== 'done') continue;
    const y = valueOf(pt.record, q.key);
    if (y === null) missing.push(pt);
    else entries.push({ x: xOf(pt.values?.[axis.key]), y, seed: pt.seed, regime: pt.record?.regime ?? '' });
  }
  entries.sort((a, b) => a.x - b.x || a.seed - b.seed);
  // The mean over the seeds once per axis value, at its first entry (the
  // line spans the nulls between).
  const means = entries.map(() => null);
  for (let i = 0; i < entries.length;) {
    let j = i;
    let sum = 0;
    for (; j < entries.length && entries[j].x === entries[i].x; j++) sum += entries[j].y;
    means[i] = sum / (j - i);
    i = j;
  }
  // One series of markers per regime the points have, in the table's order.
  const regimes = REGIMES.filter(([name]) => entries.some((e) => e.regime === name));
  const data = [entries.map((e) => e.x),
    ...regimes.map(([name]) => entries.map((e) => (e.regime === name ? e.y : null))), means];

  const box = $('sw-plot');
  if (plot) plot.destroy();
  box.textContent = '';
  // "ν = drive.frequency (Hz), log scale": the form's name and unit of the key.
  const param = parameterLabel(axis.key);
  const xLabel = `${param.name === axis.key ? axis.key : `${param.name} = ${axis.key}`}` +
    ` (${param.unit || (numeric ? 'dimensionless' : 'choice')})${log ? ', log scale' : ''}`;
  const xAxis = { label: xLabel, grid: { stroke: '#eceff3' } };
  let xScale;
  if (numeric) {
    // The axis' whole span from the start (it does not grow as points
    // finish), with 5 % of room at both ends so that the end markers are whole.
    const lo = Math.min(...values);
    const hi = Math.max(...values);
    let range;
    if (!values.length) range = [0, 1];
    else if (log) range = lo === hi ? [lo / 2, hi * 2] : [lo / (hi / lo) ** 0.05, hi * (hi / lo) ** 0.05];
    else {
      const pad = lo === hi ? Math.abs(lo) * 0.1 || 1 : (hi - lo) * 0.05;
      range = [lo - pad, hi + pad];
    }
    xScale = { time: false, ...(log ? { distr: 3 } : {}), range: () => range };
    if (log) {
      // uPlot's log ticks are 1, 2, 5 x 10^k: often none within a sweep's
      // span (30..60). Tick the axis' own values instead.
      xAxis.splits = () => values;
      xAxis.filter = (u, splits) => splits;  // uPlot's log filter keeps 1-9 x 10^k only
      xAxis.values = (u, splits) => splits.map((v) => fmt(v, 3));
    }
  } else {
    // Values that are not numbers (drive.waveform=triangle,sawtooth): one
    // column each, in the axis' order.
    xScale = { time: false, range: () => [-0.5, Math.max(values.length, 1) - 0.5] };
    xAxis.splits = () => values.map((_, i) => i);
    xAxis.values = (u, splits) => splits.map((i) => String(values[i] ?? ''));
  }
  plot = new uPlot({
    width: Math.max(300, (box.clientWidth || 600) - 4),
    height: 280,
    scales: { x: xScale, y: { auto: true } },
    axes: [xAxis, { label: q.axis, grid: { stroke: '#eceff3' },
      size: (u, v) => 30 + 8 * Math.max(3, ...(v ?? []).map((t) => String(t).length)) }],
    series: [
      { label: axis.key, value: (u, v) => (v == null ? '–' : numeric ? fmt(v, 4) : String(values[v])) },
      ...regimes.map(([name, colour]) => ({
        label: `${name || 'no regime'} (one point per seed)`, stroke: colour, fill: colour,
        paths: () => null, svg: 'points', value: (u, v) => fmt(v, 4),
        points: { show: true, size: 8, stroke: colour, fill: `${colour}59` } })),
      { label: 'mean over seeds', stroke: MEAN, width: 2, spanGaps: true,
        points: { show: true, size: 5, fill: MEAN }, value: (u, v) => fmt(v, 4) },
    ],
    legend: { live: true },
    cursor: { drag: { x: false, y: false } },
  }, data, box);
  box.dataset.markers = String(entries.length);
  box.dataset.regimes = regimes.map(([name]) => name || 'none').join(',');
  box.dataset.means = String(means.filter((m) => m !== null).length);
  box.dataset.quantity = q.key;
  $('sw-figure').hidden = false;

  const notes = [];
  if (!entries.length) {
    notes.push(isActive(status.state) ? `No point with ${q.label} yet.` : `No point has ${q.label}.`);
  }
  if (missing.length) {
    const why = [...new Set(missing.map((pt) => pt.record?.regime_error).filter(Boolean))];
    notes.push(`${missing.length} done point${missing.length === 1 ? ' has' : 's have'} no ${q.label}` +
      `${why.length ? ` (${why.join('; ')})` : ''}: not plotted.`);
  }
  $('sw-note').textContent = notes.join(' ');
  const list = $('sw-failed');
  list.textContent = '';
  for (const pt of failed) {
    const li = document.createElement('li');
    li.dataset.point = String(pt.id);
    li.textContent = `${describe(pt, axis.key)} failed: ${pt.message ?? 'no reason given'}`;
    list.append(li);
  }
  list.hidden = !failed.length;
}

/** What "save as PNG / SVG" saves: the plot, titled by sweep and quantity. */
function saved() {
  const status = shown?.status;
  if (!plot || !status) return null;
  const q = $('sw-quantity').value;
  const title = `Sweep ${status.id} of ${status.preset ?? 'a preset'}: ` +
    `${plot.axes[1].label} against ${status.axes?.[0]?.key ?? 'the axis'}`;
  return { name: fileStem('sweep', status.id, q), png: () => uplotPng(plot, { title }),
    svg: () => uplotSvg(plot, { title }) };
}

// ------------------------------------------------------------------ setup ---

function setup() {
  saveButtons($('sw-figure').querySelector('figcaption'), saved);
  window.granserveSweep = {
    plot: () => plot,
    status: () => shown?.status ?? null,
    parseSeeds,
  };
  $('sw-start').addEventListener('click', () => start());
  $('sw-preset').addEventListener('change', () => suggestAxis());
  for (const id of ['sw-key', 'sw-values']) $(id).addEventListener('input', () => { axisEdited = true; });
  $('sw-cancel').addEventListener('click', () => cancel());
  $('sw-quantity').addEventListener('change', () => drawPoints());
  document.addEventListener('granserve:preset', (e) => {
    formPreset = e.detail ?? null;
    if (!sweep && formPreset?.model === 'edmd' &&
        [...$('sw-preset').options].some((o) => o.value === formPreset.name)) {
      $('sw-preset').value = formPreset.name;
      suggestAxis();
    }
    updateVisibility();
  });
  document.addEventListener('granserve:session', (e) => {
    sessionModel = e.detail?.model ?? null;
    updateVisibility();
  });
  new ResizeObserver(() => {
    if (plot) plot.setSize({ width: Math.max(300, ($('sw-plot').clientWidth || 600) - 4), height: 280 });
  }).observe($('sweep-view'));
  setState('idle', '');
  api.presets().then((list) => {
    presets = list;
    fillPresets();
  }).catch((e) => showError(`GET /api/presets: ${e.message}`));
}

setup();
