// The "New session" form: the presets grouped by model, the chosen preset's
// parameters (the allowed names of each choice from GET /api/schema), R or
// R_MF as you type, the preset's departures from the paper and its claims.
import { api } from './api.js';
import {
  baseTopSpeed, controlParameter, controlParameterHtml, edmdDefault, effectiveR, fmt, meanDiameter,
} from './physics.js';
import { state } from './page_state.js';
import { $, el, getPath, setPath } from './ui.js';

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
  { path: 'drive.waveform', label: 'wave', title: 'base motion', choices: 'drive.waveform' },
  { path: 'restitution.r', label: 'r', title: 'restitution coefficient above v0', unit: '' },
  { path: 'restitution.law', label: 'law', title: 'restitution law', choices: 'restitution.law' },
  { path: 'restitution.base_law', label: 'base', title: 'restitution of the base in its own frame: elastic, constant (e_b below) or the paper\'s α(Vn)', choices: 'restitution.base_law' },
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

const SUBSCRIPTS = { 0: '₀', 1: '₁', 2: '₂', x: 'ₓ', s: 'ₛ' };

/** A field's label as plain text: "L<sub>x</sub>" as "Lₓ", "&nu;" as "ν",
 *  "R<sub>MF</sub>" as "R_MF" (no subscript capitals in Unicode). */
function plainLabel(html) {
  return html.replace(/&nu;/g, 'ν').replace(/&tau;/g, 'τ').replace(/<sub>([^<]*)<\/sub>/g,
    (m, sub) => ([...sub].every((c) => SUBSCRIPTS[c])
      ? [...sub].map((c) => SUBSCRIPTS[c]).join('') : `_${sub}`));
}

/**
 * A parameter by its dotted key, as the form names it: {name (plain text,
 * "ν"), unit ("Hz", "" when it has none)}; a key the form does not show, and
 * the species' columns, by their key.
 */
export function parameterLabel(path) {
  const f = EDMD_FIELDS.concat(MEANFIELD_FIELDS).find((x) => x.path === path);
  if (f) return { name: plainLabel(f.label), unit: f.unit ?? '' };
  const m = /^species\.(\d+)\.(\w+)$/.exec(path);
  if (m) {
    const name = state.preset?.species?.[Number(m[1])]?.name ?? `species ${Number(m[1]) + 1}`;
    return { name: `${name} ${m[2]}`, unit: { mass: 'g', diameter: 'cm' }[m[2]] ?? '' };
  }
  return { name: path, unit: '' };
}

/** The dotted keys where two documents differ ("species.1.count"; species by index). */
export function changedKeys(base, doc, prefix = '') {
  const out = [];
  const keys = new Set([...Object.keys(base ?? {}), ...Object.keys(doc ?? {})]);
  for (const k of keys) {
    if (!prefix && state.schema?.metadata_keys?.includes(k)) continue;
    const a = base?.[k];
    const b = doc?.[k];
    const key = prefix ? `${prefix}.${k}` : k;
    if (a && b && typeof a === 'object' && typeof b === 'object') out.push(...changedKeys(a, b, key));
    else if (JSON.stringify(a) !== JSON.stringify(b)) out.push(key);
  }
  return out;
}

/**
 * "panels4-C, edited: Lₓ, ν": the session's preset and the keys where its
 * config now differs from it, whether edited in the form before it was
 * created or changed since with a live slider (each live change is also
 * marked on the chart). The server keeps neither a title (POST
 * /api/sessions takes none) nor the config it was created with (a live
 * change records every live key's value after it), so the two cannot be
 * told apart here.
 */
export function presetTitle(session) {
  if (!session?.preset) return 'custom config';
  const preset = state.presets?.find((p) => p.name === session.preset);
  if (!preset) return session.preset;
  const keys = changedKeys(preset.parameters ?? preset.config ?? {}, session.config ?? {});
  if (!keys.length) return session.preset;
  const names = [...new Set(keys.map((k) => parameterLabel(k).name))];
  return `${session.preset}, edited: ${names.join(', ')}`;
}

/** The keys of `edited` that differ from `base` (whole arrays when changed). */
export function diff(base, edited) {
  const out = {};
  for (const [k, v] of Object.entries(edited)) {
    if (state.schema.metadata_keys.includes(k)) continue;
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

// ------------------------------------------------------------ the form ------

export async function loadPresets() {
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

export function choosePreset(name) {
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
  showReproduces(summary.reproduces ?? [], name);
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
function showReproduces(claims, presetName) {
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
      'the runs and figures are in ';
    // The preset's own section: its family's heading (panels4-C: "panels4 (...)").
    const family = presetName.replace(/-[A-D]$/, '');
    src.append(el('a', { href: `/docs.html?doc=reproduction.md&section=${encodeURIComponent(family)}`,
      target: '_blank' }, 'docs/reproduction.md'), '.');
    list.append(src);
  }
}

function fieldInput(f, value) {
  if (f.choices) {
    // The names the server allows for this key (GET /api/schema).
    const options = state.schema.edmd.choices[f.choices] ?? [];
    const s = el('select', { 'data-path': f.path });
    for (const o of options) {
      const opt = el('option', { value: o });
      opt.textContent = o;
      s.append(opt);
    }
    s.value = value ?? options[0];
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

export function readForm() {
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

export function updateHints() {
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

export function updateControlParameter() {
  const doc = state.edited;
  const cp = controlParameter(doc.model, doc);
  $('cp-name').innerHTML = controlParameterHtml(cp.name);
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
  const A = Number(doc.drive?.amplitude ?? edmdDefault('drive.amplitude'));
  const s = Number(doc.drive?.scale ?? edmdDefault('drive.scale'));
  const law = doc.restitution?.base_law ?? edmdDefault('restitution.base_law');
  return `base: half stroke ${fmt(s * A, 3)} cm = ${fmt(s, 3)} × A (A = ${fmt(A, 3)} cm printed), ` +
    `speed up to ${fmt(baseTopSpeed(doc.drive), 3)} cm/s, ${law.replace('_', ' ')} base`;
}

/** Whether the form differs from the preset it was loaded from. */
export function formEdited() {
  return JSON.stringify(state.edited ?? null) !== JSON.stringify(state.preset ?? null);
}
