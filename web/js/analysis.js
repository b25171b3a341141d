// The analyses of the selected session (GET /api/sessions/{id}/analysis/...,
// docs/api.md), plotted with uPlot: the residence-time histogram with its
// exponential fit, the spectrum of the hardened N2(t) beside the synthetic
// dichotomic signal and the Lorentzian, the v_x distributions with their fits,
// the profiles n(z) and T(z) of the full compartment, and dK1, dK2 against N~
// from the session's energy windows (a 409 and its reason, e.g. too few
// windows yet, is shown as the message). Every axis carries its unit (the
// clock's for times and frequencies: cycles, s, or tau_s for the mean field),
// and every plot saves as PNG or SVG (js/export.js).
// app.js announces the selected session with a `granserve:session` event
// {detail: {id, model} | null}; nothing here touches the simulation.
import uPlot from '../node_modules/uplot/dist/uPlot.esm.js';
import { api } from './api.js';
import { fileStem, saveButtons, uplotPng, uplotSvg } from './export.js';
import { state } from './page_state.js';
import { fmt, TRANSIENT_DISCARD as DISCARD } from './physics.js';

const $ = (id) => document.getElementById(id);
const COLOURS = { light: '#1f4080', heavy: '#111111', fit: '#d55e00', other: '#009e73',
  third: '#cc79a7' };
const SPECIES = [COLOURS.light, COLOURS.heavy, COLOURS.other, COLOURS.third];

let current = null;  // {id, model}
const plots = {};    // box id -> uPlot
const legends = {};  // box id -> a compact legend of its own (js/export.js' entries)

// What each box is called in a saved picture's title (and, by its id, in the
// file name: granserve-s1-velocity.svg).
const TITLES = {
  residence: 'Residence times of the hardened N₂ and the exponential ML fit',
  spectrum: 'Spectrum of the hardened N₂, synthetic dichotomic signal, Lorentzian',
  velocity: 'vₓ / vₓ,rms distributions and fits',
  density: 'Density n(z), full compartment',
  temperature: 'Temperature T(z), full compartment',
  energy: 'dK₁, dK₂ against Ñ',
};

const positive = (v) => (v != null && v > 0 ? v : null);

function boxWidth(el) {
  return Math.max(260, (el.clientWidth || 420) - 4);
}

/**
 * Replaces the plot in box `id` by a uPlot of `opts` and `data`; `legend`
 * (js/export.js' entries) replaces uPlot's one entry per series.
 */
function draw(id, opts, data, legend) {
  const el = $(`an-${id}`);
  if (plots[id]) plots[id].destroy();
  const host = el.querySelector('.an-plot');
  host.textContent = '';
  plots[id] = new uPlot({ width: boxWidth(el), height: 220,
    legend: legend ? { show: false } : { live: false }, ...opts }, data, host);
  if (legend) {
    legends[id] = legend;
    host.append(legendList(legend));
  } else {
    delete legends[id];
  }
  el.dataset.state = 'plotted';
}

/** A legend of the page's own, drawn as the SVG export draws it. */
function legendList(entries) {
  const ul = document.createElement('ul');
  ul.className = 'an-legend';
  for (const e of entries) {
    const li = document.createElement('li');
    const svg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
    svg.setAttribute('width', '30');
    svg.setAttribute('height', '12');
    svg.innerHTML = swatchSvg(e);
    li.append(svg, e.label);
    ul.append(li);
  }
  return ul;
}

function swatchSvg(e) {
  const dash = e.dash?.length ? ` stroke-dasharray="${e.dash.join(' ')}"` : '';
  return `<line x1="1" y1="6" x2="29" y2="6" stroke="${e.stroke}" stroke-width="1.5"${dash}/>` +
    (e.marker ? `<circle cx="15" cy="6" r="3" fill="${e.marker === 'ring' ? '#fff' : e.stroke}" ` +
      `stroke="${e.stroke}" stroke-width="1.2"/>` : '');
}

function note(id, text, state = 'note') {
  const el = $(`an-${id}`);
  el.querySelector('.an-note').textContent = text;
  el.dataset.state = state;
  delete el.dataset.busy;
  if (state !== 'plotted' && plots[id]) {
    plots[id].destroy();
    delete plots[id];
    delete legends[id];
  }
}

const linear = { x: { time: false } };
/** The unit of the analysis' clock: cycles, s, or tau_s (the mean field). */
function clockUnit(a) {
  if ((a.model ?? current?.model) === 'meanfield') return 'τₛ';
  return a.clock === 't' ? 's' : 'cycles';
}

// Log axes: 1e-3 rather than uPlot's rounded 0 for small ticks.
const logTicks = (u, splits) => splits.map((v) => (v == null ? '' : (v >= 0.01 && v < 1e4
  ? String(Number(v.toPrecision(2))) : v.toExponential(0))));
// Linear axes with a true minus sign (U+2212), wide enough that a "−1,000"
// never hides under the axis title.
const signedTicks = (u, splits) => splits.map((v) => (v == null ? ''
  : (v < 0 ? '\u2212' : '') + Math.abs(v).toLocaleString('en-US', { maximumSignificantDigits: 4 })));
const signedAxis = (label) => ({
  label,
  values: signedTicks,
  size: (u, values) => 24 + 8 * Math.max(3, ...(values ?? []).map((t) => String(t).length)),
});
const line = (label, stroke, extra = {}) => ({ label, stroke, width: 1.5, points: { show: false },
  spanGaps: true, ...extra });

function plotResidence(r) {
  // The stays, for the occupation chart (app.js marks them on its time axis).
  document.dispatchEvent(new CustomEvent('granserve:residence',
    { detail: { id: current?.id, clock: r.clock, intervals: r.intervals ?? [] } }));
  if (r.times.length === 0) {
    // No histogram of nothing: say what is missing and what would give it.
    note('residence', `No complete residence time yet: ${r.switches} switch` +
      `${r.switches === 1 ? '' : 'es'} of the heavy grains (${fmt(100 * (r.threshold ?? 0.8), 2)} % ` +
      'on one side), and a complete ' +
      `time needs a stay that starts and ends inside the series. Decided ` +
      `${fmt(100 * r.decided_fraction, 2)} % of the samples` +
      (r.switches === 0 && r.decided_fraction > 0.9
        ? '; the grains are locked on one side: a run much longer than this one, or a larger box, ' +
          'is needed to see them switch.'
        : `; run several times longer${r.clock === 'cycle'
          ? ' (at the default drive a stay lasts ~1e4 cycles)' : ''}.`));
    return;
  }
  const h = r.histogram;
  const n = h.counts.length;
  const w = n ? (h.hi - h.lo) / n : 0;
  const x = h.counts.map((_, i) => h.lo + (i + 0.5) * w);
  // The mean-field clock is t / τ_s; the engine's is cycles or seconds.
  const unit = clockUnit(r);
  draw('residence', {
    // The whole histogram range, so the first and last bars are not cut in half.
    scales: { x: { time: false, range: () => [h.lo, h.hi] } },
    series: [{ label: `residence time (${unit})` },
      { label: 'residence times', stroke: COLOURS.heavy, fill: 'rgba(17,17,17,0.25)',
        paths: uPlot.paths.bars({ size: [0.9] }), points: { show: false }, svg: 'bars' },
      line('exponential fit', COLOURS.fit)],
    axes: [{ label: `residence time (${unit})` },
      { label: 'count (stays per bin)' }],
  }, [x, h.counts, h.expected ?? x.map(() => null)]);
  // A limit cycle's stays are nearly equal: the server then bins them on a
  // range fitted around them (lo > 0) rather than from 0.
  const zoomed = h.lo > 0 ? `; the times are nearly equal, so the axis spans ${fmt(h.lo)}–` +
    `${fmt(h.hi)} ${unit}, not from 0` : '';
  const stretch = r.discard > 0 ? `after the first ${fmt(100 * r.discard, 2)} % of the series ` +
    '(dropped as transient)' : 'over the whole series';
  note('residence', `${r.times.length} complete times, ${r.switches} switches ${stretch}` +
    `; ML mean ${fmt(r.mean)} ${unit} (${Math.round(100 * r.fit.confidence)} % CI ` +
    `${fmt(r.ci[0])}–${fmt(r.ci[1])} ${unit}); ` +
    `decided ${fmt(100 * r.decided_fraction, 2)} % of the samples${zoomed}`, 'plotted');
}

/** A spectrum's time unit, singular: cycle, s, or tau_s (the mean field). */
function spectrumUnit(s) {
  const unit = clockUnit(s);
  return unit === 'cycles' ? 'cycle' : unit;
}

/**
 * A log scale's range from its positive, finite values, out to whole
 * decades; [1, 10] when there is none. uPlot's own range for a log scale
 * whose data hold nothing positive loops in its tick splits until the
 * array overflows ("Invalid array length").
 */
function logRange(arrays) {
  let lo = Infinity, hi = -Infinity;
  for (const a of arrays) {
    for (const v of a ?? []) {
      if (Number.isFinite(v) && v > 0) {
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
    }
  }
  return lo <= hi ? [10 ** Math.floor(Math.log10(lo)), 10 ** Math.ceil(Math.log10(hi))] : [1, 10];
}

function plotSpectrum(s) {
  // Log-log: the zero frequency and non-positive values are left out.
  const keep = s.f.map((f, k) => k).filter((k) => s.f[k] > 0);
  const pick = (a) => (a ? keep.map((k) => positive(a[k])) : keep.map(() => null));
  // Only the curves the answer holds get a line and a legend entry.
  const curves = [[line('hardened N₂', COLOURS.heavy), s.psd],
    [line('synthetic dichotomic', COLOURS.other), s.synthetic?.psd],
    [line('Lorentzian', COLOURS.fit, { dash: [6, 4] }), s.lorentzian?.psd]]
    .filter(([, a]) => Array.isArray(a) && a.some((v) => v > 0));
  if (!curves.length) {
    // A hardened signal that never changes has no power at f > 0: no empty plot.
    note('spectrum', `No power above f = 0: the hardened N₂ stays on one level over the ` +
      `${s.samples ?? ''} samples (no switch at this threshold).`, 'unavailable');
    return;
  }
  const fx = keep.map((k) => s.f[k]);
  const ys = curves.map(([, a]) => pick(a));
  const xr = logRange([fx]), yr = logRange(ys);
  draw('spectrum', {
    scales: { x: { time: false, distr: 3, range: () => xr }, y: { distr: 3, range: () => yr } },
    series: [{ label: 'f' }, ...curves.map(([series]) => series)],
    // One-sided PSD of a count: sum(psd) df is its mean square (grains²).
    axes: [{ label: `f (1/${spectrumUnit(s)})`, values: logTicks },
      { label: `PSD (grains² × ${spectrumUnit(s)})`, values: logTicks }],
  }, [fx, ...ys]);
  note('spectrum', `Welch, ${s.segments} segments of ${s.segment} samples, ${s.window}; ` +
    `mean residence ${fmt(s.mean_residence)}${s.mean_residence == null ? '' : ` ${clockUnit(s)}`}`,
  'plotted');
}

// The velocity plot reads at a glance: one colour per species (as the rest
// of the page), one style per compartment (full: filled points and solid fit,
// empty: open points and dashed fit), the data as points and the fits as
// lines, four legend entries, and DECADES decades of y below the highest value
// (the fits' tails went down ten decades and squashed the data).
const DECADES = 3;

function plotVelocity(v) {
  const fits = v.fits.filter((f) => f.histogram);
  if (!fits.length) {
    note('velocity', 'No distribution to fit yet: ' + v.fits.map((f) => f.error).join('; '));
    return;
  }
  // One x axis: uPlot.join aligns the bins of every distribution.
  const tables = [];
  const series = [{ label: 'u = vₓ / vₓ,rms' }];
  let top = 0;
  for (const f of fits) {
    const colour = SPECIES[(f.species - 1) % SPECIES.length];
    const full = f.role === 'full';
    const dash = full ? undefined : [5, 3];
    const density = f.histogram.density.map(positive);
    for (const d of density) if (d > top) top = d;
    tables.push([f.histogram.u, density, f.histogram.model.map(positive)]);
    series.push({ label: `${f.name}, ${f.role} compartment: data`, stroke: colour, width: 0,
      points: { show: true, size: 4, stroke: colour, fill: full ? colour : '#ffffff' }, spanGaps: false });
    series.push(line(`${f.name}, ${f.role} compartment: fit`, colour, { dash, width: 1.25 }));
  }
  // Whole decades: uPlot's log-axis ticks start from the scale's minimum,
  // and a minimum between decades (2.5e-4) sent them into a loop that
  // overflowed ("Invalid array length").
  const ymax = 10 ** Math.ceil(Math.log10(top > 0 ? top * 2 : 1));
  const legend = [...new Map(fits.map((f) => [f.name, SPECIES[(f.species - 1) % SPECIES.length]]))]
    .map(([name, stroke]) => ({ label: name, stroke }))
    .concat([{ label: 'full compartment: data, fit', stroke: '#5f6b7a', marker: 'dot' },
      { label: 'empty: data, fit', stroke: '#5f6b7a', marker: 'ring', dash: [5, 3] }]);
  draw('velocity', {
    scales: { x: { time: false }, y: { distr: 3, range: () => [ymax / 10 ** DECADES, ymax] } },
    series,
    // u = vₓ / vₓ,rms and its density P(u) = vₓ,rms P(vₓ), both pure numbers.
    axes: [{ label: 'u = vₓ / vₓ,rms (dimensionless)' },
      { label: 'P(u) (dimensionless)', values: logTicks }],
  }, uPlot.join(tables), legend);
  // The errors respect the correlation between looks (a block jackknife):
  // say so, and when the run is still too short for them to be more than a
  // lower bound.
  const method = fits.find((f) => f.fit.error_method)?.fit.error_method;
  note('velocity', fits.map((f) => `${f.name} ${f.role}: λ = ${fmt(f.fit.lambda)} ± ` +
    `${fmt(f.fit.errors.lambda, 2)}, β = ${fmt(f.fit.beta)}, vₓ,rms = ${fmt(f.v_rms)} cm/s`).join('; ') +
    ` (full = compartment ${v.full_compartment})` + (method ? `. Errors: ${method}` : ''),
  'plotted');
}

function plotProfiles(p) {
  const names = p.species ?? [];
  const z = p.full.z;
  const sp = (label, k) => line(`${names[k] ?? `species ${k + 1}`}`, SPECIES[k % SPECIES.length]);
  draw('density', {
    scales: linear,
    series: [{ label: 'z (cm)' }, ...p.full.density.map((_, k) => sp('n', k))],
    axes: [{ label: 'z (cm)' }, { label: 'n(z) (cm⁻²)' }],
  }, [z, ...p.full.density]);
  const temps = p.full.temperature.map((t) => t.map(positive));
  const tr = logRange(temps);
  draw('temperature', {
    scales: { x: { time: false }, y: { distr: 3, range: () => tr } },
    series: [{ label: 'z (cm)' }, ...p.full.temperature.map((_, k) => sp('T', k))],
    axes: [{ label: 'z (cm)' }, { label: 'T(z) (erg)', values: logTicks }],
  }, [z, ...temps]);
  note('density', `full compartment ${p.full_compartment}, time-averaged since t = 0`, 'plotted');
  const c = p.claims;
  note('temperature', c ? `heavy hotter at the base: ${c.heavy_hotter_at_base ? 'yes' : 'no'}; ` +
    `T crossover at z = ${fmt(c.temperature_crossover_z)} cm; light fraction above ` +
    `${fmt(p.above)} cm: ${fmt(c.light_fraction_above)}` : (p.claims_error ?? ''), 'plotted');
}

/** dK1, dK2 against N~, printed convention of eq. f21 (docs/api.md). */
function plotEnergy(e) {
  const bins = e.bins ?? [];
  if (!bins.length) {
    note('energy', 'The server returned no dK bins.', 'unavailable');
    return;
  }
  const dots = (label, colour) => line(label, colour,
    { points: { show: true, size: 5, stroke: colour, fill: colour } });
  // The reduced-mass reading (the default) is in erg, the literal
  // mass-fraction one in cm²/s² (docs/api.md): both per collision.
  const unit = e.mu === 'mass_fraction' ? 'cm²/s²' : 'erg';
  draw('energy', {
    scales: linear,
    series: [{ label: 'Ñ' }, dots('dK₁ (light)', COLOURS.light), dots('dK₂ (heavy)', COLOURS.heavy)],
    axes: [{ label: 'Ñ (light grains, full compartment)' },
      signedAxis(`dK (${unit} per collision)`)],
  }, [bins.map((b) => b.N_light_full), bins.map((b) => b.dK1), bins.map((b) => b.dK2)]);
  note('energy', `${e.windows.full} windows of ${fmt(e.window_cycles)} cycles ` +
    `(${e.windows.split} split evenly), printed convention of eq. f21`, 'plotted');
}

// How the page shows each analysis the server lists (GET /api/analyses,
// "kinds", from server/io/analysis_table.h): its boxes and its plot. A kind
// the page has no view for is not fetched; the regime goes to the status line.
const VIEWS = {
  residence: { boxes: ['residence'], plot: plotResidence },
  spectrum: { boxes: ['spectrum'], plot: plotSpectrum },
  velocity: { boxes: ['velocity'], plot: plotVelocity },
  profiles: { boxes: ['density', 'temperature'], plot: plotProfiles },
  energy: { boxes: ['energy'], plot: plotEnergy },
};

let kinds = null;  // the server's list, fetched once

async function analysisKinds() {
  kinds ??= (await api.analyses()).kinds ?? [];
  return kinds;
}

/** Only the occupation series exists for the mean field: no particles. */
const needsParticles = (kind) => kind.reads !== 'series';

/** The threshold and the discard, for the kinds that take them. */
function paramsOf(kind, threshold) {
  const has = (name) => kind.params.some((p) => p.name === name);
  return { ...(has('threshold') ? { threshold } : {}), ...(has('discard') ? { discard: DISCARD } : {}) };
}

/**
 * While the analyses of `cur` compute, their progress from GET /api/analyses
 * (each lists the fraction of its current stage) in the status line and in
 * each box that waits; returns the function that stops it.
 */
function showProgress(cur, pending) {
  let stopped = false;
  const tick = async () => {
    if (stopped) return;
    try {
      const running = ((await api.analyses()).running ?? []).filter((a) => a.session === cur.id);
      if (stopped || current !== cur) return;
      const parts = [];
      for (const a of running) {
        const pct = `${Math.round(100 * (a.progress ?? 0))} %`;
        parts.push(`${a.analysis} ${pct} (${fmt(a.seconds, 2)} s)`);
        for (const b of VIEWS[a.analysis]?.boxes ?? []) {
          if (!pending.has(a.analysis)) continue;
          // The box keeps its state (and its last plot) until its answer comes.
          const el = $(`an-${b}`);
          el.querySelector('.an-note').textContent = `computing on the server… ${pct}`;
          el.dataset.busy = '1';
        }
      }
      $('an-status').textContent = parts.length ? `analysing: ${parts.join(', ')}` : 'analysing…';
      $('an-progress').hidden = running.length === 0;
      if (running.length) $('an-progress').value = Math.min(...running.map((a) => a.progress ?? 0));
    } catch { /* the next tick */ }
    if (!stopped) setTimeout(tick, 300);
  };
  setTimeout(tick, 300);
  return () => {
    stopped = true;
    $('an-progress').hidden = true;
  };
}

/** Fetches and plots every analysis of the current session. */
export async function refresh() {
  const cur = current;
  if (!cur) return;
  const threshold = $('an-threshold').value || '0.8';
  $('an-status').textContent = 'analysing…';
  let list;
  try {
    list = await analysisKinds();
  } catch (e) {
    $('an-status').textContent = e.message;
    return;
  }
  const pending = new Set();
  const stopProgress = showProgress(cur, pending);
  const jobs = list.filter((k) => VIEWS[k.name]).map(async (k) => {
    const view = VIEWS[k.name];
    if (needsParticles(k) && cur.model === 'meanfield') return;  // hidden by select()
    pending.add(k.name);
    try {
      const body = await api.analysis(cur.id, k.name, paramsOf(k, threshold));
      if (current !== cur) return;
      view.plot(body);
    } catch (e) {
      if (current !== cur) return;
      for (const b of view.boxes) note(b, e.message, e.status === 409 ? 'unavailable' : 'error');
    } finally {
      pending.delete(k.name);
    }
  });
  const regimeKind = list.find((k) => k.name === 'regime');
  const regime = (regimeKind ? api.analysis(cur.id, 'regime', paramsOf(regimeKind, threshold))
    : Promise.reject(new Error('the server lists no regime analysis')))
    // The classifier drops the first `discard` of the series as transient,
    // as the residence panel does (TRANSIENT_DISCARD of physics.js).
    .then((g) => `${g.regime} (confidence ${fmt(g.confidence, 2)}, after the first ` +
      `${fmt(100 * (g.features?.discard ?? 0.1), 2)} % as transient): ${g.reason}`)
    .catch((e) => e.message);
  await Promise.all(jobs);
  const text = await regime;
  stopProgress();
  if (current === cur) $('an-status').textContent = `Regime: ${text}`;
}

async function select(detail) {
  current = detail && detail.id ? { id: detail.id, model: detail.model ?? 'edmd' } : null;
  $('analysis-view').hidden = !current;
  for (const id of Object.keys(plots)) {
    plots[id].destroy();
    delete plots[id];
    delete legends[id];
  }
  for (const box of document.querySelectorAll('#analysis-view .an-box')) {
    box.dataset.state = 'empty';
    box.querySelector('.an-note').textContent = 'Press “Analyse”.';
    box.hidden = false;
  }
  $('an-status').textContent = '';
  // The mean-field model has no particles: the boxes of particle analyses
  // are hidden, not shown empty.
  if (current?.model !== 'meanfield') return;
  const mine = current;
  // The kinds are fetched at init(): usually known by now, so the boxes hide
  // in the same task as the selection.
  const list = kinds ?? (await analysisKinds().catch(() => []));
  if (current !== mine) return;
  for (const k of list.filter((x) => needsParticles(x) && VIEWS[x.name])) {
    for (const b of VIEWS[k.name].boxes) $(`an-${b}`).hidden = true;
  }
}

/** What "save as PNG / SVG" saves of box `id` (null when it holds no plot). */
function saved(id) {
  const u = plots[id];
  if (!u) return null;
  const cur = state.current;
  const title = `${cur ? `Session ${cur.id}${cur.preset ? ` (${cur.preset})` : ''}: ` : ''}${TITLES[id] ?? id}`;
  const legend = legends[id];
  return { name: fileStem(current?.id, id), png: () => uplotPng(u, { title, legend }),
    svg: () => uplotSvg(u, { title, legend }) };
}

function init() {
  if (!$('analysis-view')) return;
  analysisKinds().catch(() => {});  // ahead of the first selection (select() reads it)
  // For the browser tests: the tick labels uPlot drew on each plot's canvas
  // ([axis][tick], x first), which the DOM does not hold.
  window.granserveAnalysis = {
    ticks: (id) => plots[id]?.axes.map((a) => (a._values ?? []).map((v) => String(v))) ?? null,
    plotted: () => Object.keys(plots),
    logTicks: (values) => logTicks(null, values),
    plot: (id) => plots[id] ?? null,
  };
  for (const box of document.querySelectorAll('#analysis-view .an-box')) {
    const id = box.id.replace(/^an-/, '');
    saveButtons(box.querySelector('figcaption'), () => saved(id));
  }
  $('an-refresh').addEventListener('click', () => refresh());
  document.addEventListener('granserve:session', (e) => select(e.detail));
  new ResizeObserver(() => {
    for (const [id, u] of Object.entries(plots)) u.setSize({ width: boxWidth($(`an-${id}`)), height: 220 });
  }).observe($('analysis-view'));
}

init();
