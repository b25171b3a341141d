// granserve's page: choose a preset, edit its parameters (R or R_MF shown as
// you type), create and drive sessions, watch the occupation numbers and the
// snapshot live, change nu and A while a session runs, download the data.
import { api, urls } from './api.js';
import { OccupationChart } from './chart.js';
import {
  EDMD_DEFAULTS, controlParameter, controlParameterR, effectiveR, fmt, meanDiameter, sampleCounts,
} from './physics.js';
import { SnapshotView } from './snapshot.js';

const $ = (id) => document.getElementById(id);
const METADATA_KEYS = ['model', 'figure', 'panel', 'description', 'paper', 'caption', 'reproduces',
  'seed'];

// Form fields per model: path in the preset document, label, unit, input type.
const EDMD_FIELDS = [
  { group: 'Box' },
  { path: 'box.width', label: 'L<sub>x</sub>', title: 'width of the whole box', unit: 'cm', hint: 'sigma' },
  { path: 'box.height', label: 'L<sub>z</sub>', title: 'height of the box', unit: 'cm' },
  { path: 'compartments', label: 'K', title: 'number of compartments (K - 1 barriers)', unit: 'compartments', int: true },
  { path: 'barrier.height', label: 'h', title: 'barrier height above the base\'s mean height', unit: 'cm', hint: 'sigma' },
  { path: 'barrier.thickness', label: 'w<sub>b</sub>', title: 'barrier thickness (0: the paper\'s thin wall)', unit: 'cm' },
  { group: 'Drive and dissipation' },
  { path: 'drive.amplitude', label: 'A', title: 'drive amplitude as printed (R is computed from it)', unit: 'cm', hint: 'sigma' },
  { path: 'drive.scale', label: 's', title: 'drive scale: the base moves with half stroke s × A (1: the printed reading; the presets carry the drive study\'s value)', unit: '' },
  { path: 'drive.frequency', label: '&nu;', title: 'drive frequency', unit: 'Hz' },
  { path: 'drive.waveform', label: 'wave', title: 'base motion', options: ['triangle', 'sawtooth', 'sine', 'none'] },
  { path: 'restitution.r', label: 'r', title: 'restitution coefficient above v0', unit: '' },
  { path: 'restitution.law', label: 'law', title: 'restitution law', options: ['velocity_dependent', 'constant'] },
  { path: 'restitution.base_law', label: 'base', title: 'restitution of the base in its own frame: elastic, constant (e_b below) or the paper\'s α(Vn)', options: ['elastic', 'constant', 'velocity_dependent'] },
  { path: 'restitution.base', label: 'e<sub>b</sub>', title: 'restitution of the base with the constant base law (1 otherwise)', unit: '' },
  { path: 'gravity', label: 'g', title: 'gravity', unit: 'cm/s²' },
  { path: 'initial.temperature', label: 'T<sub>0</sub>', title: 'initial kinetic energy per grain', unit: 'erg' },
];
const MEANFIELD_FIELDS = [
  { group: 'Model' },
  { path: 'R_MF', label: 'R<sub>MF</sub>', title: 'mean-field control parameter, eq. (RMF)', unit: '' },
  { path: 'r', label: 'r', title: 'restitution coefficient', unit: '' },
  { path: 'tau_s', label: '&tau;<sub>s</sub>', title: 'crossing time (time unit)', unit: '' },
  { path: 'u_s', label: 'u<sub>s</sub>', title: 'threshold speed (speed unit)', unit: '' },
];

const state = {
  presets: [],          // summaries from GET /api/presets
  preset: null,         // the chosen preset's full document
  edited: null,         // the form's current document
  sessions: [],
  current: null,        // {id, model, config, preset}
  stream: null,         // EventSource of the current session
  changes: new Set(),   // live changes already marked
  live: {},             // live values after the last change, flat keys
  nextIndex: 0,         // index of the next sample expected
  selection: 0,         // bumped by each selectSession(); older loads stop
  presetChosen: false,  // the user picked a preset in the form since the last table click
  info: null,           // last GET /api/sessions/{id}
};

let chart;
let snapshot;

// ---------------------------------------------------------------- helpers --

function getPath(obj, path) {
  return path.split('.').reduce((o, k) => (o == null ? undefined : o[k]), obj);
}

function setPath(obj, path, value) {
  const keys = path.split('.');
  let o = obj;
  for (const k of keys.slice(0, -1)) {
    if (typeof o[k] !== 'object' || o[k] === null) o[k] = {};
    o = o[k];
  }
  o[keys.at(-1)] = value;
}

/** The keys of `edited` that differ from `base` (whole arrays when changed). */
function diff(base, edited) {
  const out = {};
  for (const [k, v] of Object.entries(edited)) {
    if (METADATA_KEYS.includes(k)) continue;
    const b = base?.[k];
    if (v && typeof v === 'object' && !Array.isArray(v) && b && typeof b === 'object') {
      const d = diff(b, v);
      if (Object.keys(d).length) out[k] = d;
    } else if (JSON.stringify(v) !== JSON.stringify(b)) {
      out[k] = v;
    }
  }
  return out;
}

let toastTimer;
function showError(err) {
  const el = $('toast');
  el.textContent = err instanceof Error ? err.message : String(err);
  el.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => (el.hidden = true), 8000);
  console.warn('granserve:', err);
}

async function guarded(fn) {
  try {
    return await fn();
  } catch (e) {
    showError(e);
    return undefined;
  }
}

function el(tag, attrs = {}, html = '') {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (html) e.innerHTML = html;
  return e;
}

// ------------------------------------------------------------ the form ------

async function loadPresets() {
  state.presets = await api.presets();
  const select = $('preset');
  select.innerHTML = '';
  const groups = new Map();
  for (const p of state.presets) {
    const model = p.model ?? p.parameters?.model ?? 'edmd';
    const label = model === 'meanfield' ? 'Mean-field model' : 'Event-driven simulation';
    if (!groups.has(label)) groups.set(label, el('optgroup', { label }));
    const opt = el('option', { value: p.name });
    opt.textContent = p.name;
    groups.get(label).append(opt);
  }
  for (const g of groups.values()) select.append(g);
  const initial = state.presets.find((p) => p.name === 'panels4-C') ?? state.presets[0];
  if (initial) {
    select.value = initial.name;
    choosePreset(initial.name);
  }
}

function choosePreset(name) {
  const summary = state.presets.find((p) => p.name === name);
  if (!summary) return;
  const doc = summary.parameters ?? summary.config ?? summary;
  state.preset = structuredClone({
    ...doc,
    model: summary.model ?? doc.model ?? 'edmd',
    caption: summary.caption ?? doc.caption,
  });
  state.edited = structuredClone(state.preset);
  $('preset-description').textContent = summary.description ?? doc.description ?? '';
  const paper = doc.paper ?? summary.paper;
  $('preset-paper').textContent = paper ? `Paper: ${paper}` : '';
  showDepartures(summary);
  showReproduces(summary.reproduces ?? []);
  buildForm();
  updateControlParameter();
  // js/phase.js shows its panel for mean-field presets.
  document.dispatchEvent(new CustomEvent('granserve:preset',
    { detail: { name, model: state.preset.model } }));
}

// How the preset's drive departs from the paper's text (/api/presets,
// derived.departures), in the words of server/io/config_json.h.
function showDepartures(summary) {
  const box = $('preset-departures');
  box.replaceChildren();
  const departures = summary.derived?.departures;
  if (summary.model === 'meanfield' || !Array.isArray(departures)) return;
  const head = el('p', { class: departures.length ? 'departs' : 'follows' });
  head.textContent = departures.length
    ? 'This preset departs from the paper\'s text:'
    : 'This preset\'s drive follows the paper\'s text.';
  box.append(head);
  if (!departures.length) return;
  const list = el('ul');
  for (const d of departures) {
    const li = el('li');
    li.textContent = d;
    list.append(li);
  }
  box.append(list);
}

const CLAIM_MARKS = {
  yes: 'reproduced',
  no: 'not reproduced',
  'calibration target': 'calibrated on it',
  'not judged': 'reported',
};

// What the paper reports and whether this preset, at the default drive,
// shows it: one line per claim, written by the run that measured it
// (gransim reproduce --write-claims; docs/reproduction.md has the runs).
function showReproduces(claims) {
  const list = $('preset-reproduces');
  list.replaceChildren();
  for (const c of claims) {
    const item = el('li', { class: c.ours === 'yes' ? 'yes' : c.ours === 'no' ? 'no' : 'other' });
    const mark = el('span', { class: 'mark' });
    mark.textContent = CLAIM_MARKS[c.ours] ?? c.ours;
    const text = el('span');
    text.textContent = ` ${c.claim}: ${c.measured}`;
    item.append(mark, text);
    list.append(item);
  }
  const by = claims.find((c) => c.measured_by)?.measured_by;
  if (by) {
    const src = el('li', { class: 'source' });
    const seeds = by.seeds?.length ? `seeds ${by.seeds.join(', ')}` : 'the preset\'s seed';
    src.textContent = `Measured on ${seeds} by "${by.command}" at commit ${by.commit}; ` +
      'the runs and figures are in docs/reproduction.md.';
    list.append(src);
  }
}

function fieldInput(f, value) {
  if (f.options) {
    const s = el('select', { 'data-path': f.path });
    for (const o of f.options) {
      const opt = el('option', { value: o });
      opt.textContent = o;
      s.append(opt);
    }
    s.value = value ?? f.options[0];
    return s;
  }
  return el('input', {
    type: 'number',
    step: 'any',
    'data-path': f.path,
    value: value ?? '',
    ...(f.int ? { step: '1', min: '1' } : {}),
  });
}

function buildForm() {
  const form = $('params');
  form.innerHTML = '';
  const doc = state.edited;
  const model = doc.model;

  // Species table.
  const species = doc.species ?? [];
  const table = el('table', { class: 'species' });
  const cols = model === 'meanfield' ? ['count', 'mass'] : ['count', 'mass', 'diameter'];
  const units = { count: '', mass: model === 'meanfield' ? '' : 'g', diameter: 'cm' };
  table.innerHTML = `<thead><tr><th>species</th>${cols
    .map((c) => `<th>${c}${units[c] ? ` (${units[c]})` : ''}</th>`)
    .join('')}</tr></thead>`;
  const tbody = el('tbody');
  species.forEach((s, i) => {
    const tr = el('tr');
    tr.append(el('td', {}, `<span class="key ${i === 0 ? 'light' : i === 1 ? 'heavy' : ''}">${s.name}</span>`));
    for (const c of cols) {
      const td = el('td');
      td.append(el('input', {
        type: 'number', step: c === 'count' ? '1' : 'any', min: '0',
        'data-path': `species.${i}.${c}`, value: s[c] ?? '',
      }));
      tr.append(td);
    }
    tbody.append(tr);
  });
  table.append(tbody);
  form.append(el('h3', {}, 'Grains'), table);

  // Scalar fields, in groups.
  const fields = model === 'meanfield' ? MEANFIELD_FIELDS : EDMD_FIELDS;
  let grid = null;
  for (const f of fields) {
    if (f.group) {
      form.append(el('h3', {}, f.group));
      grid = el('div', { class: 'fields' });
      form.append(grid);
      continue;
    }
    const value = getPath(doc, f.path);
    if (value === undefined && model === 'meanfield') continue;
    const label = el('label', { class: 'field', title: f.title ?? '' },
      `<span class="name">${f.label}</span>`);
    label.append(fieldInput(f, value));
    label.append(el('span', { class: 'unit', 'data-hint': f.hint ? f.path : '' }, f.unit ?? ''));
    grid.append(label);
  }
  form.append(el('h3', {}, 'Run'));
  const seedGrid = el('div', { class: 'fields' });
  const seed = el('label', { class: 'field' }, '<span class="name">seed</span>');
  seed.append(el('input', { type: 'number', step: '1', min: '0', id: 'seed', value: doc.seed ?? 1 }));
  seed.append(el('span', { class: 'unit' }));
  if (model !== 'meanfield') seedGrid.append(seed);  // the mean field is deterministic
  const every = el('label', { class: 'field', title: 'one sample of the occupation numbers every this many cycles' },
    '<span class="name">&Delta;t</span>');
  every.append(el('input', { type: 'number', step: 'any', min: '0', id: 'sample-every', placeholder: '1' }));
  every.append(el('span', { class: 'unit' }, model === 'meanfield' ? 'τ<sub>s</sub> per sample' : 'cycles per sample'));
  seedGrid.append(every);
  form.append(seedGrid);
  updateHints();
}

function readForm() {
  const doc = structuredClone(state.preset);
  for (const input of $('params').querySelectorAll('[data-path]')) {
    const path = input.dataset.path;
    const raw = input.value;
    const value = input.tagName === 'SELECT' ? raw : raw === '' ? NaN : Number(raw);
    const keys = path.split('.');
    if (keys[0] === 'species') {
      doc.species[Number(keys[1])][keys[2]] = value;
    } else {
      setPath(doc, path, value);
    }
  }
  state.edited = doc;
  return doc;
}

function updateHints() {
  const doc = state.edited;
  const sigma = meanDiameter(doc.species ?? []);
  for (const span of $('params').querySelectorAll('[data-hint]')) {
    const path = span.dataset.hint;
    if (!path) continue;
    const v = Number(getPath(doc, path));
    const unit = span.textContent.split(' ')[0];
    span.textContent = Number.isFinite(sigma) && sigma > 0 ? `${unit} = ${fmt(v / sigma)} σ` : unit;
  }
}

function updateControlParameter() {
  const doc = state.edited;
  const cp = controlParameter(doc.model, doc);
  $('cp-name').innerHTML = cp.name === 'R_MF' ? 'R<sub>MF</sub>' : 'R';
  $('cp-value').textContent = fmt(cp.value);
  const caption = state.preset?.caption?.[cp.name];
  $('cp-caption').textContent = caption !== undefined ? `(paper's caption: ${caption})` : '';
  // R at the drive as it acts, the one to set beside the mean field's R_MF.
  $('cp-effective').textContent = doc.model === 'meanfield' ? ''
    : `R at the drive as it acts: ${fmt(effectiveR(doc))} (with A the half stroke of the ` +
      'triangle that moves the base as fast); compare it with the mean field\'s R_MF';
  $('cp-drive').textContent = doc.model === 'meanfield' ? '' : driveNote(doc);
}

/** "base: half stroke 0.066 cm = 0.33 × A (A = 0.2 cm printed), up to 12.4 cm/s, elastic". */
function driveNote(doc) {
  const A = Number(doc.drive?.amplitude ?? EDMD_DEFAULTS.drive.amplitude);
  const s = Number(doc.drive?.scale ?? EDMD_DEFAULTS.drive.scale);
  const nu = Number(doc.drive?.frequency ?? EDMD_DEFAULTS.drive.frequency);
  const wave = doc.drive?.waveform ?? EDMD_DEFAULTS.drive.waveform;
  const per = { triangle: 4, sawtooth: 2, sine: 2 * Math.PI, none: 0 }[wave] ?? 0;
  const law = doc.restitution?.base_law ?? 'elastic';
  return `base: half stroke ${fmt(s * A, 3)} cm = ${fmt(s, 3)} × A (A = ${fmt(A, 3)} cm printed), ` +
    `speed up to ${fmt(per * s * A * nu, 3)} cm/s, ${law.replace('_', ' ')} base`;
}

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

// ------------------------------------------------------------ sessions ------

async function refreshSessions() {
  state.sessions = await api.sessions();
  const tbody = $('sessions').querySelector('tbody');
  tbody.innerHTML = '';
  for (const s of state.sessions) {
    const tr = el('tr', { 'data-id': s.id, class: s.id === state.current?.id ? 'selected' : '' });
    const cells = [s.id, s.model, s.preset ?? '', s.state ?? '', fmt(s.cycle ?? s.t, 4)];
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
  $('snapshot-box').hidden = model === 'meanfield';
  setDownloads(id, model);
  buildLiveControls();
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

function flatten(obj, prefix = '', out = {}) {
  for (const [k, v] of Object.entries(obj)) {
    const key = prefix ? `${prefix}.${k}` : k;
    if (v && typeof v === 'object' && !Array.isArray(v)) flatten(v, key, out);
    else out[key] = v;
  }
  return out;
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

/** Fills the status line from GET /api/sessions/{id} or a stream status event. */
function showStatus(info) {
  if (!state.current || String(info.id) !== String(state.current.id)) return;
  state.info = { ...state.info, ...info };
  const st = info.state ?? '–';
  $('state').textContent = st;
  $('state').className = `state ${st}`;
  $('st-t').textContent = fmt(info.t, 5);
  $('st-cycle').textContent = fmt(info.cycle, 6);
  $('st-events').textContent = fmt(info.events, 4);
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
  $('pause').disabled = !running;
  $('reset').disabled = building;
  $('delete').disabled = false;
  snapshot.setRunning(running);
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
  for (const id of ['run', 'pause', 'reset', 'delete']) $(id).disabled = true;
  $('downloads').hidden = true;
  $('live-controls').hidden = true;
  snapshot.show(null);
}

function setDownloads(id, model) {
  $('downloads').hidden = false;
  $('dl-csv').href = urls.csv(id);
  $('dl-csv').download = `granserve-${id}-occupation.csv`;
  $('dl-json').href = urls.json(id);
  $('dl-json').download = `granserve-${id}-occupation.json`;
  $('dl-state').href = urls.state(id);
  $('dl-state').download = `granserve-${id}-state.json`;
  $('dl-obs').href = urls.observables(id);
  $('dl-obs').download = `granserve-${id}-observables.json`;
  $('dl-png').hidden = model === 'meanfield';
  // Downloads carry their stamp (t, cycle, preset, who is left); the live
  // picture on the page does not need one.
  $('dl-png').href = urls.snapshot(id, 1600, 1200, true);
  $('dl-png').download = `granserve-${id}-snapshot.png`;
  // The server names the file (s1-cycles-0-250.mp4): the range is its own.
  $('dl-movie').hidden = model === 'meanfield';
  $('dl-movie').href = urls.movie(id);
}

// -------------------------------------------------- live parameter sliders --

/** Sliders for the keys the session lets change while it runs (live_keys). */
function sliderSpecs(config, liveKeys) {
  const nu = Number(config.drive?.frequency ?? 47);
  const A = Number(config.drive?.amplitude ?? 0.2);
  const known = {
    'drive.frequency': { label: '&nu;', min: 5, max: Math.max(100, 2 * nu), step: 0.5, unit: 'Hz' },
    'drive.amplitude': { label: 'A', min: 0.01, max: Math.max(1, 3 * A), step: 0.005, unit: 'cm' },
    'restitution.r': { label: 'r', min: 0.5, max: 1, step: 0.005, unit: '' },
    r: { label: 'r', min: 0.5, max: 1, step: 0.005, unit: '' },
    R_MF: { label: 'R<sub>MF</sub>', min: 0.5, max: 100, step: 0.5, unit: '' },
  };
  return liveKeys.map((path) => {
    if (known[path]) return { path, ...known[path] };
    const v = Math.abs(Number(getPath(config, path))) || 1;
    return { path, label: path, min: 0, max: 3 * v, step: v / 100, unit: '' };
  });
}

function buildLiveControls() {
  const box = $('live-controls');
  box.innerHTML = '';
  const { config } = state.current;
  const liveKeys = state.info?.live_keys ??
    (state.current.model === 'meanfield' ? ['R_MF', 'r'] : ['drive.frequency', 'drive.amplitude']);
  for (const s of sliderSpecs(config, liveKeys)) {
    const value = getPath(config, s.path);
    if (value === undefined) continue;
    const label = el('label', { class: 'slider' }, `<span class="name">${s.label}</span>`);
    const input = el('input', {
      type: 'range', min: s.min, max: s.max, step: s.step, value, 'data-path': s.path,
      'aria-label': s.path,
    });
    const out = el('output', {}, `${fmt(value, 4)} ${s.unit}`);
    let timer;
    input.addEventListener('input', () => {
      out.textContent = `${fmt(Number(input.value), 4)} ${s.unit}`;
      showLiveR(s.path, Number(input.value));
      clearTimeout(timer);
      timer = setTimeout(() => guarded(() => patchLive(s.path, Number(input.value))), 250);
    });
    label.append(input, out);
    box.append(label);
  }
  box.append(el('span', { class: 'live-r', id: 'live-r' }));
  showLiveR();
  box.hidden = false;
}

/** "Session s1 · snapshot · R = 130": the session's id, preset and its
 *  control parameter now (live changes included). */
function showSessionTitle() {
  const cur = state.current;
  if (!cur) return;
  const parts = [`Session ${cur.id}`];
  parts.push(cur.preset ? cur.preset : 'custom config');
  const d = cur.derived ?? {};
  if (cur.model === 'meanfield') {
    const r = d.R_MF ?? cur.config?.R_MF;
    if (r !== undefined && r !== null) parts.push(`R_MF = ${fmt(r)}`);
  } else if (d.R !== undefined && d.R !== null) {
    parts.push(`R = ${fmt(d.R)}`);
  }
  $('session-title').textContent = parts.join(' · ');
}

/** Whether the form differs from the preset it was loaded from. */
function formEdited() {
  return JSON.stringify(state.edited ?? null) !== JSON.stringify(state.preset ?? null);
}

function showLiveR(path, value) {
  const { model, config } = state.current;
  const cfg = structuredClone(config);
  if (path) setPath(cfg, path, value);
  const cp = model === 'meanfield' ? { name: 'R_MF', value: cfg.R_MF } : { name: 'R', value: controlParameterR(cfg) };
  $('live-r').innerHTML = `${cp.name === 'R_MF' ? 'R<sub>MF</sub>' : 'R'} = <b>${fmt(cp.value)}</b>`;
}

async function patchLive(path, value) {
  const cur = state.current;
  const patch = {};
  setPath(patch, path, value);
  const r = await api.patchConfig(cur.id, patch);
  if (state.current !== cur) return;
  if (r?.derived) cur.derived = r.derived;
  if (r?.config) cur.config = r.config;
  else setPath(cur.config, path, value);
  // The stream's "change" event puts the marker where the engine applied it.
  showLiveR();
  showSessionTitle();
}

// ------------------------------------------------------------------ main ----

async function main() {
  chart = new OccupationChart($('chart'));
  snapshot = new SnapshotView($('snapshot'));
  window.granserve = {
    get points() { return chart.points; },
    get snapshotsLoaded() { return snapshot.loaded; },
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
