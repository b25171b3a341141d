// The analyses of the selected session (GET /api/sessions/{id}/analysis/...,
// docs/api.md), plotted with uPlot: the residence-time histogram with its
// exponential fit, the spectrum of the hardened N2(t) beside the synthetic
// dichotomic signal and the Lorentzian, the v_x distributions with their fits,
// the profiles n(z) and T(z) of the full compartment, and dK1, dK2 against N~
// from the session's energy windows (a 409 and its reason, e.g. too few
// windows yet, is shown as the message).
// app.js announces the selected session with a `granserve:session` event
// {detail: {id, model} | null}; nothing here touches the simulation.
import uPlot from '../node_modules/uplot/dist/uPlot.esm.js';
import { api } from './api.js';
import { fmt } from './physics.js';

const $ = (id) => document.getElementById(id);
const COLOURS = { light: '#1f4080', heavy: '#111111', fit: '#d55e00', other: '#009e73',
  third: '#cc79a7' };
const SPECIES = [COLOURS.light, COLOURS.heavy, COLOURS.other, COLOURS.third];

let current = null;  // {id, model}
const plots = {};    // box id -> uPlot

const positive = (v) => (v != null && v > 0 ? v : null);

function boxWidth(el) {
  return Math.max(260, (el.clientWidth || 420) - 4);
}

/** Replaces the plot in box `id` by a uPlot of `opts` and `data`. */
function draw(id, opts, data) {
  const el = $(`an-${id}`);
  if (plots[id]) plots[id].destroy();
  el.querySelector('.an-plot').textContent = '';
  plots[id] = new uPlot({ width: boxWidth(el), height: 220, legend: { live: false }, ...opts }, data,
    el.querySelector('.an-plot'));
  el.dataset.state = 'plotted';
}

function note(id, text, state = 'note') {
  const el = $(`an-${id}`);
  el.querySelector('.an-note').textContent = text;
  el.dataset.state = state;
  if (state !== 'plotted' && plots[id]) {
    plots[id].destroy();
    delete plots[id];
  }
}

const linear = { x: { time: false } };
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
      `${r.switches === 1 ? '' : 'es'} of the heavy grains (80 % on one side), and a complete ` +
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
  const unit = current?.model === 'meanfield' ? 'τ_s' : (r.clock === 'cycle' ? 'cycles' : 's');
  draw('residence', {
    // The whole histogram range, so the first and last bars are not cut in half.
    scales: { x: { time: false, range: () => [h.lo, h.hi] } },
    series: [{ label: `residence time (${unit})` },
      { label: 'residence times', stroke: COLOURS.heavy, fill: 'rgba(17,17,17,0.25)',
        paths: uPlot.paths.bars({ size: [0.9] }), points: { show: false } },
      line('exponential fit', COLOURS.fit)],
    axes: [{ label: `residence time (${unit})` },
      { label: 'count' }],
  }, [x, h.counts, h.expected ?? x.map(() => null)]);
  // A limit cycle's stays are nearly equal: the server then bins them on a
  // range fitted around them (lo > 0) rather than from 0.
  const zoomed = h.lo > 0 ? `; the times are nearly equal, so the axis spans ${fmt(h.lo)}–` +
    `${fmt(h.hi)} ${unit}, not from 0` : '';
  note('residence', `${r.times.length} complete times, ${r.switches} switches over the whole ` +
    `series; ML mean ${fmt(r.mean)} ${unit} (${Math.round(100 * r.fit.confidence)} % CI ` +
    `${fmt(r.ci[0])}–${fmt(r.ci[1])} ${unit}); ` +
    `decided ${fmt(100 * r.decided_fraction, 2)} % of the samples${zoomed}`, 'plotted');
}

/** The unit of a spectrum's frequency axis: per cycle, s, or tau_s (the mean field). */
function spectrumUnit(s) {
  if (s.model === 'meanfield') return 'τ_s';
  return s.clock === 'cycle' ? 'cycle' : 's';
}

function plotSpectrum(s) {
  // Log-log: the zero frequency and non-positive values are left out.
  const keep = s.f.map((f, k) => k).filter((k) => s.f[k] > 0);
  const pick = (a) => (a ? keep.map((k) => positive(a[k])) : keep.map(() => null));
  // Only the curves the answer holds get a line and a legend entry.
  const curves = [[line('hardened N2', COLOURS.heavy), s.psd],
    [line('synthetic dichotomic', COLOURS.other), s.synthetic?.psd],
    [line('Lorentzian', COLOURS.fit, { dash: [6, 4] }), s.lorentzian?.psd]]
    .filter(([, a]) => Array.isArray(a) && a.some((v) => v > 0));
  draw('spectrum', {
    scales: { x: { time: false, distr: 3 }, y: { distr: 3 } },
    series: [{ label: 'f' }, ...curves.map(([series]) => series)],
    axes: [{ label: `f (per ${spectrumUnit(s)})`, values: logTicks },
      { label: 'PSD', values: logTicks }],
  }, [keep.map((k) => s.f[k]), ...curves.map(([, a]) => pick(a))]);
  note('spectrum', `Welch, ${s.segments} segments of ${s.segment} samples, ${s.window}; ` +
    `mean residence ${fmt(s.mean_residence)}`, 'plotted');
}

function plotVelocity(v) {
  const fits = v.fits.filter((f) => f.histogram);
  if (!fits.length) {
    note('velocity', 'No distribution to fit yet: ' + v.fits.map((f) => f.error).join('; '));
    return;
  }
  // One x axis: uPlot.join aligns the bins of every distribution.
  const tables = [];
  const series = [{ label: 'u = v_x / v_rms' }];
  for (const f of fits) {
    const colour = SPECIES[(f.species - 1) % SPECIES.length];
    const dash = f.role === 'full' ? undefined : [4, 3];
    tables.push([f.histogram.u, f.histogram.density.map(positive), f.histogram.model.map(positive)]);
    series.push({ label: `${f.name} ${f.role}`, stroke: colour, dash, width: 0,
      points: { show: true, size: 4, stroke: colour, fill: colour }, spanGaps: false });
    series.push(line(`fit ${f.name} ${f.role}`, colour, { dash }));
  }
  draw('velocity', {
    scales: { x: { time: false }, y: { distr: 3 } },
    series,
    axes: [{ label: 'v_x / v_x^rms' }, { label: 'v_rms P(v_x)', values: logTicks }],
  }, uPlot.join(tables));
  // The errors respect the correlation between looks (a block jackknife):
  // say so, and when the run is still too short for them to be more than a
  // lower bound.
  const method = fits.find((f) => f.fit.error_method)?.fit.error_method;
  note('velocity', fits.map((f) => `${f.name} ${f.role}: λ = ${fmt(f.fit.lambda)} ± ` +
    `${fmt(f.fit.errors.lambda, 2)}, β = ${fmt(f.fit.beta)}`).join('; ') +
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
  draw('temperature', {
    scales: { x: { time: false }, y: { distr: 3 } },
    series: [{ label: 'z (cm)' }, ...p.full.temperature.map((_, k) => sp('T', k))],
    axes: [{ label: 'z (cm)' }, { label: 'T(z) (erg)', values: logTicks }],
  }, [z, ...p.full.temperature.map((t) => t.map(positive))]);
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
  draw('energy', {
    scales: linear,
    series: [{ label: 'N~' }, dots('dK1 (light)', COLOURS.light), dots('dK2 (heavy)', COLOURS.heavy)],
    axes: [{ label: 'N~ (light grains in the full compartment)' }, signedAxis('dK (cm²/s²)')],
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

/** The threshold, for the kinds that take one. */
function paramsOf(kind, threshold) {
  return kind.params.some((p) => p.name === 'threshold') ? { threshold } : {};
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
  const jobs = list.filter((k) => VIEWS[k.name]).map(async (k) => {
    const view = VIEWS[k.name];
    if (needsParticles(k) && cur.model === 'meanfield') return;  // hidden by select()
    try {
      const body = await api.analysis(cur.id, k.name, paramsOf(k, threshold));
      if (current !== cur) return;
      view.plot(body);
    } catch (e) {
      if (current !== cur) return;
      for (const b of view.boxes) note(b, e.message, e.status === 409 ? 'unavailable' : 'error');
    }
  });
  const regimeKind = list.find((k) => k.name === 'regime');
  const regime = (regimeKind ? api.analysis(cur.id, 'regime', paramsOf(regimeKind, threshold))
    : Promise.reject(new Error('the server lists no regime analysis')))
    // The classifier drops the first `discard` of the series as transient,
    // so its counts may differ from the residence note's (whole series).
    .then((g) => `${g.regime} (confidence ${fmt(g.confidence, 2)}, after the first ` +
      `${fmt(100 * (g.features?.discard ?? 0.1), 2)} % as transient): ${g.reason}`)
    .catch((e) => e.message);
  await Promise.all(jobs);
  const text = await regime;
  if (current === cur) $('an-status').textContent = `Regime: ${text}`;
}

async function select(detail) {
  current = detail && detail.id ? { id: detail.id, model: detail.model ?? 'edmd' } : null;
  $('analysis-view').hidden = !current;
  for (const id of Object.keys(plots)) {
    plots[id].destroy();
    delete plots[id];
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

function init() {
  if (!$('analysis-view')) return;
  analysisKinds().catch(() => {});  // ahead of the first selection (select() reads it)
  // For the browser tests: the tick labels uPlot drew on each plot's canvas
  // ([axis][tick], x first), which the DOM does not hold.
  window.granserveAnalysis = {
    ticks: (id) => plots[id]?.axes.map((a) => (a._values ?? []).map((v) => String(v))) ?? null,
    plotted: () => Object.keys(plots),
    logTicks: (values) => logTicks(null, values),
  };
  $('an-refresh').addEventListener('click', () => refresh());
  document.addEventListener('granserve:session', (e) => select(e.detail));
  new ResizeObserver(() => {
    for (const [id, u] of Object.entries(plots)) u.setSize({ width: boxWidth($(`an-${id}`)), height: 220 });
  }).observe($('analysis-view'));
}

init();
