// granserve's page: the session view. Create and drive sessions, watch the
// occupation numbers and the snapshot live, follow the status; the form
// (js/form.js), the live sliders (js/live.js) and the downloads
// (js/downloads.js) are modules of their own, sharing js/page_state.js.
import { api, urls } from './api.js';
import { OccupationChart } from './chart.js';
import { initDownloads, setDownloads } from './downloads.js';
import {
  choosePreset, diff, formEdited, loadPresets, presetTitle, readForm, updateControlParameter, updateHints,
} from './form.js';
import { buildLiveControls, setOnPaced } from './live.js';
import { state } from './page_state.js';
import { fmt, fmtCount, sampleCounts, setEdmdDefaults } from './physics.js';
import { RegimeBadge } from './regime.js';
import { SnapshotView } from './snapshot.js';
import { $, el, flatten, guarded } from './ui.js';

let chart;
let snapshot;
let regime;

// ------------------------------------------------------------ sessions ------

async function createSession() {
  const doc = readForm();
  const body = { model: doc.model, preset: $('preset').value, config: diff(state.preset, doc) };
  const seed = $('seed') ? Number($('seed').value) : NaN;
  if (doc.model !== 'meanfield' && Number.isFinite(seed)) body.seed = seed;  // edmd only
  const every = $('sample-every').value.trim();
  if (every !== '') body.sample_every = Number(every);
  for (const bad of $('params').querySelectorAll('.bad')) bad.classList.remove('bad');
  let created;
  try {
    created = await api.create(body);
  } catch (e) {
    // Point at the input the server complains about ("config.drive.amplitude").
    const path = e.field?.replace(/^config\./, '');
    const input = path && $('params').querySelector(`[data-path="${CSS.escape(path)}"]`);
    if (input) {
      input.classList.add('bad');
      input.focus();
    }
    throw e;
  }
  await refreshSessions();
  await selectSession(created.id, created);
  return created;
}

/**
 * Restores a session from a state file the page (or GET /api/sessions/{id}/state)
 * saved: POST /api/sessions {"state": document}, then shows the new session.
 * The server checks the document and names what is wrong with it.
 */
async function restoreSession(file) {
  let doc;
  try {
    doc = JSON.parse(await file.text());
  } catch (e) {
    throw new Error(`${file.name}: not a JSON file (${e.message})`);
  }
  let created;
  try {
    created = await api.create({ state: doc });
  } catch (e) {
    throw new Error(`${file.name}: ${e.message}`);
  }
  await refreshSessions();
  await selectSession(created.id, created);
  return created;
}

async function refreshSessions() {
  state.sessions = await api.sessions();
  const tbody = $('sessions').querySelector('tbody');
  tbody.innerHTML = '';
  for (const s of state.sessions) {
    const tr = el('tr', { 'data-id': s.id, class: s.id === state.current?.id ? 'selected' : '' });
    const cells = [s.id, s.model, s.preset ?? '', s.state ?? '', fmtCount(s.cycle ?? s.t)];
    for (const c of cells) {
      const td = el('td');
      td.textContent = c ?? '';
      tr.append(td);
    }
    tr.addEventListener('click', () => guarded(() => {
      state.presetChosen = false;  // a session picked in the table brings its preset
      return selectSession(s.id);
    }));
    tbody.append(tr);
  }
  $('no-sessions').hidden = state.sessions.length > 0;
}

function closeStream() {
  if (state.stream) state.stream.close();
  state.stream = null;
}

/** Makes `id` the session shown on the right; `created` is POST's answer. */
async function selectSession(id, created) {
  closeStream();
  // Every await below may return after another session was selected (a
  // slow history, a click on Create): each step checks that this selection
  // is still the current one, so a late load never takes the chart or the
  // stream back to its session.
  const token = ++state.selection;
  const current = () => state.selection === token;
  const info = created ?? (await api.session(id));
  if (!current()) return;
  const config = info.config ?? {};
  const model = info.model ?? config.model ?? 'edmd';
  state.current = { id, model, config, preset: info.preset, derived: info.derived ?? {} };
  state.info = info;
  state.nextIndex = 0;
  state.changes = new Set();
  state.live = flatten({ drive: config.drive ?? {}, restitution: config.restitution ?? {},
    ...(config.R_MF !== undefined ? { R_MF: config.R_MF } : {}),
    ...(config.r !== undefined ? { r: config.r } : {}) });
  const species = (config.species ?? []).map((s) => s.name);
  chart.reset({
    species,
    compartments: config.compartments ?? 2,
    xLabel: model === 'meanfield' ? 't / τ_s' : 't / T (cycles)',
  });
  showSessionTitle();
  // The form starts on the session's own preset (unless it is being edited),
  // so the two panes never describe two different runs.
  if (info.preset && info.preset !== $('preset').value && !state.presetChosen && !formEdited() &&
      state.presets?.some((p) => p.name === info.preset)) {
    $('preset').value = info.preset;
    choosePreset(info.preset);
  }
  document.dispatchEvent(new CustomEvent('granserve:session', { detail: { id, model } }));
  $('meanfield-view').hidden = model !== 'meanfield';
  showModelUnits(model);
  $('snapshot-box').hidden = model === 'meanfield';
  regime.show(id, model);
  setDownloads(id, model);
  buildLiveControls(showSessionTitle);
  for (const tr of $('sessions').querySelectorAll('tr[data-id]')) {
    tr.classList.toggle('selected', tr.dataset.id === String(id));
  }
  await loadHistory(id, current);
  if (!current()) return;
  openStream(id);
  await pollStatus();
  if (!current()) return;
  snapshot.show(model === 'meanfield' ? null : id, config.box);
}

function xOf(sample) {
  return state.current.model === 'meanfield' ? sample.t : (sample.cycle ?? sample.t);
}

function addSample(sample, index) {
  if (index !== undefined && index < state.nextIndex) return;  // already shown
  chart.push(xOf(sample), sampleCounts(sample));
  state.nextIndex = (index ?? state.nextIndex) + 1;
  if (chart.points > 2 * CHART_POINTS && state.stream) coarsen();
}

/** Halves the chart's resolution and reopens the stream at twice the stride. */
function coarsen() {
  state.every *= 2;
  chart.keepEvery(2);
  const { id } = state.current;
  closeStream();
  openStream(id);
}

/** A live parameter change {seq, t, cycle, set} as a marker on the chart. */
function addChange(change) {
  const key = `${change.seq}:${change.t}`;
  if (state.changes.has(key)) return;
  state.changes.add(key);
  const x = state.current.model === 'meanfield' ? change.t : (change.cycle ?? change.t);
  // The server reports every live value after the change; label only the
  // ones that moved.
  const now = flatten(change.set ?? {});
  const moved = {};
  for (const [k, v] of Object.entries(now)) {
    if (state.live[k] !== v) moved[k] = v;
  }
  state.live = { ...state.live, ...now };
  chart.mark(x, describeChange(moved));
}

// The chart holds at most about this many points: the history is fetched
// decimated (?every=k, k a power of two), and when the live points pass the
// bound the chart drops every other point and the stream is reopened with
// twice the stride. The downloads and the analyses use every sample.
const CHART_POINTS = 20000;

function strideFor(samples) {
  let k = 1;
  while (samples / k > CHART_POINTS) k *= 2;
  return k;
}

async function loadHistory(id, current = () => true) {
  let since = 0;
  state.every = strideFor(state.info?.samples ?? 0);
  for (;;) {
    const r = await api.occupation(id, since, state.every);
    if (!current()) return;  // another session was selected meanwhile
    const samples = r?.samples ?? [];
    samples.forEach((s, k) => addSample(s, s.seq ?? since + k));
    const next = r?.next ?? since + samples.length;
    if (!samples.length || next <= since) break;
    since = next;
  }
  state.nextIndex = Math.max(state.nextIndex, since);
}

function openStream(id) {
  // Samples already shown are skipped with ?since; on a reconnect the
  // browser sends Last-Event-ID (the last sample's seq), which wins.
  const es = new EventSource(`${urls.stream(id)}?since=${state.nextIndex}&every=${state.every ?? 1}`);
  state.stream = es;
  const onSample = (e) => {
    if (state.stream !== es) return;
    let sample;
    try {
      sample = JSON.parse(e.data);
    } catch {
      return;
    }
    const idx = sample.seq ?? (e.lastEventId !== '' ? Number(e.lastEventId) : undefined);
    addSample(sample, idx);
  };
  es.addEventListener('message', onSample);
  es.addEventListener('change', (e) => {
    if (state.stream === es) addChange(JSON.parse(e.data));
  });
  es.addEventListener('status', (e) => {
    if (state.stream === es) showStatus(JSON.parse(e.data));
  });
  es.onerror = () => {
    // EventSource reconnects by itself, sending Last-Event-ID.
  };
}

/** "ν=50 Hz, A=0.2 cm" from a flat {"drive.frequency": 50, ...}. */
function describeChange(c) {
  if (!c || typeof c !== 'object') return '';
  const parts = [];
  const nu = c['drive.frequency'];
  const A = c['drive.amplitude'];
  const r = c['restitution.r'] ?? c.r;
  if (nu !== undefined) parts.push(`ν=${fmt(nu)} Hz`);
  if (A !== undefined) parts.push(`A=${fmt(A)} cm`);
  if (r !== undefined) parts.push(`r=${fmt(r)}`);
  if (c.R_MF !== undefined) parts.push(`R_MF=${fmt(c.R_MF)}`);
  return parts.join(', ');
}

async function pollStatus() {
  const cur = state.current;
  if (!cur) return;
  let info;
  try {
    info = await api.session(cur.id);
  } catch (e) {
    if (e.status === 404) {
      forgetCurrent();
      return;
    }
    throw e;
  }
  if (state.current !== cur) return;
  showStatus(info);
}

/**
 * The status line and the run box in the model's own units: the mean field
 * has no drive cycles, no events and no seconds, its time is in tau_s and
 * its steps are the solver's.
 */
function showModelUnits(model) {
  const mf = model === 'meanfield';
  $('st-t-unit').textContent = mf ? 'τ_s' : 's';
  $('cycles-unit').textContent = mf ? 'τ_s' : 'cycles';
  $('st-events-name').textContent = mf ? 'solver steps' : 'events';
  $('st-eps-unit').textContent = mf ? 'steps/s' : 'events/s';
  for (const e of document.querySelectorAll('.edmd-only')) e.hidden = mf;
  for (const o of $('chart-window').options) {
    if (Number(o.value) > 0) o.textContent = `the last ${o.value} ${mf ? 'τ_s' : 'cycles'}`;
  }
}

/** Fills the status line from GET /api/sessions/{id} or a stream status event. */
function showStatus(info) {
  if (!state.current || String(info.id) !== String(state.current.id)) return;
  state.info = { ...state.info, ...info };
  const st = info.state ?? '–';
  $('state').textContent = st;
  $('state').className = `state ${st}`;
  $('st-t').textContent = fmt(info.t, 5);
  $('st-cycle').textContent = fmtCount(info.cycle);
  $('st-events').textContent = fmtCount(info.events);
  $('st-eps').textContent = fmt(info.events_per_second ?? info.events_per_s, 3);
  const p = info.progress;
  const frac = typeof p === 'number' ? p : p?.fraction ?? (p?.done && p?.total ? p.done / p.total : 0);
  const running = st === 'running';
  // A large system is built on the server for seconds ("building"): nothing
  // to run or reset yet, and a bar that says it is busy.
  const building = st === 'building';
  // A run without a cycle count has no fraction (null): an indeterminate bar.
  const unlimited = p !== null && typeof p === 'object' && p.fraction === null;
  if ((running && unlimited) || building) $('st-progress').removeAttribute('value');
  else $('st-progress').value = Number.isFinite(frac) ? frac : 0;
  showSeriesSize(info);
  $('run').disabled = running || building;
  $('watch').disabled = building || state.current.model !== 'edmd' ||
    (running && state.info.pace != null);
  $('pause').disabled = !running;
  $('reset').disabled = building;
  $('delete').disabled = false;
  // The server's config is the truth: a live change from another client (a
  // script, another tab) shows in the title and R as from a slider here.
  if (info.config) state.current.config = info.config;
  if (info.derived) state.current.derived = info.derived;
  showSessionTitle();  // a live change since (its title names it)
  snapshot.setStatus(state.info);
  regime.update(state.info);
  snapshot.setRunning(running);
  // A paced run is watched: the server's frame stream shows it.
  snapshot.setWatching(running && state.info.pace != null);
}

/** "12 345 samples (0.6 % of the limit)": what the server keeps of the run. */
function showSeriesSize(info) {
  const n = info.samples;
  if (!Number.isFinite(n)) return;
  const lim = info.sample_limit;
  let text = `${n.toLocaleString('en-US')} sample${n === 1 ? '' : 's'}`;
  if (Number.isFinite(lim) && lim > 0) text += ` (${fmt(100 * n / lim, 2)} % of the limit)`;
  const el = $('st-series');
  el.textContent = text;
  el.classList.toggle('limit', Boolean(info.limit));
  el.title = info.limit ?? 'samples kept by the server for this session, and its limit (--max-samples)';
}

function forgetCurrent() {
  closeStream();
  state.current = null;
  $('session-title').textContent = 'No session selected';
  document.dispatchEvent(new CustomEvent('granserve:session', { detail: null }));
  $('state').textContent = '–';
  for (const id of ['run', 'watch', 'pause', 'reset', 'delete']) $(id).disabled = true;
  $('downloads').hidden = true;
  $('live-controls').hidden = true;
  snapshot.show(null);
  regime.show(null);
}

/** "Session s1 · snapshot · R = 130": the session's id, preset and its
 *  control parameter now (live changes included). */
function showSessionTitle() {
  const cur = state.current;
  if (!cur) return;
  const parts = [`Session ${cur.id}`];
  parts.push(presetTitle(cur));
  const d = cur.derived ?? {};
  if (cur.model === 'meanfield') {
    const r = d.R_MF ?? cur.config?.R_MF;
    if (r !== undefined && r !== null) parts.push(`R_MF = ${fmt(r)}`);
  } else if (d.R !== undefined && d.R !== null) {
    parts.push(`R = ${fmt(d.R)}`);
  }
  $('session-title').textContent = parts.join(' · ');
}

// ------------------------------------------------------------------ main ----

async function main() {
  chart = new OccupationChart($('chart'));
  regime = new RegimeBadge($('regime-badge'));
  snapshot = new SnapshotView({ img: $('snapshot'), scrub: $('scrub'), live: $('sc-live'),
    play: $('sc-play'), pace: $('sc-pace'), where: $('sc-where'), crop: $('sc-crop') });
  // The PNG download follows the crop.
  snapshot.onCrop = () => state.current && setDownloads(state.current.id, state.current.model);
  setOnPaced(showStatus);
  initDownloads();
  window.granserve = {
    get points() { return chart.points; },
    get snapshotsLoaded() { return snapshot.loaded; },
    get regimeLog() { return regime.log.slice(); },
    /** The picture's mode (live, scrub, replay), pictures a second and cycle shown. */
    get picture() {
      return { mode: snapshot.mode, streaming: snapshot.reader.isOpen, frames: snapshot.reader.frames,
        fps: snapshot.fps, cycle: snapshot.shownCycle };
    },
    get sessionId() { return state.current?.id ?? null; },
    get chartRange() {
      const x = chart.plot?.scales?.x;
      return x ? { min: x.min, max: x.max, last: chart.raw.x.at(-1) ?? null } : null;
    },
  };

  $('chart-view').addEventListener('change', () => chart.setView($('chart-view').value));
  // The residence analysis' stays on the chart's time axis, when the clocks
  // agree (cycles for the engine; the mean-field series' time is its clock).
  document.addEventListener('granserve:residence', (e) => {
    const cur = state.current;
    if (!cur || e.detail.id !== cur.id) return;
    if (cur.model === 'meanfield' || e.detail.clock === 'cycle') chart.setStays(e.detail.intervals);
  });
  $('chart-window').addEventListener('change', () => chart.setWindow($('chart-window').value));
  $('preset').addEventListener('change', () => {
    state.presetChosen = true;  // the user's pick wins over the session's preset
    choosePreset($('preset').value);
  });
  $('params').addEventListener('input', () => {
    readForm();
    updateHints();
    updateControlParameter();
  });
  $('restore-preset').addEventListener('click', () => choosePreset($('preset').value));
  $('create').addEventListener('click', () => guarded(createSession));
  $('restore-file').addEventListener('change', () => guarded(async () => {
    const input = $('restore-file');
    const file = input.files?.[0];
    input.value = '';  // choosing the same file again restores it again
    if (file) await restoreSession(file);
  }));
  $('run').addEventListener('click', () => guarded(async () => {
    // An empty field runs until paused.
    const raw = $('cycles').value.trim();
    await api.run(state.current.id, raw === '' ? null : Number(raw));
    await pollStatus();
  }));
  // Watch: real time (pace 1), from a run started here or one going on.
  $('watch').addEventListener('click', () => guarded(async () => {
    const cur = state.current;
    if (state.info?.state === 'running') {
      await api.pace(cur.id, 1);
    } else {
      const raw = $('cycles').value.trim();
      await api.run(cur.id, raw === '' ? null : Number(raw), 1);
    }
    snapshot.goLive();
    if ($('pace')) $('pace').value = '1';
    await pollStatus();
  }));
  $('pause').addEventListener('click', () => guarded(async () => {
    await api.pause(state.current.id);
    await pollStatus();
  }));
  $('reset').addEventListener('click', () => guarded(async () => {
    await api.reset(state.current.id);
    await selectSession(state.current.id);
  }));
  $('delete').addEventListener('click', () => guarded(async () => {
    await api.remove(state.current.id);
    forgetCurrent();
    await refreshSessions();
  }));

  // The engine's defaults and allowed names come first: the form and R use them.
  const schema = await guarded(() => api.schema());
  if (!schema) return;
  state.schema = schema;
  setEdmdDefaults(schema.edmd.defaults);
  await guarded(async () => {
    const h = await api.health();
    $('health').textContent = `server ${h.status} · v${h.version}`;
    $('health').classList.add('ok');
  });
  await guarded(loadPresets);
  await guarded(refreshSessions);
  // Show a session right away (granserve starts with a default one).
  if (!state.current && state.sessions.length) {
    await guarded(() => selectSession(state.sessions[0].id));
  }
  setInterval(() => guarded(pollStatus), 1000);
  setInterval(() => refreshSessions().catch(() => {}), 3000);
}

main();
