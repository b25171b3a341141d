// The sliders of the keys a session lets change while it runs (its
// live_keys): each change is a PATCH of the session's config, the control
// parameter shown as the slider moves.
import { api } from './api.js';
import { controlParameter, controlParameterHtml, fmt } from './physics.js';
import { state } from './page_state.js';
import { $, el, getPath, guarded, setPath } from './ui.js';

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

export function buildLiveControls(onPatched) {
  const box = $('live-controls');
  box.innerHTML = '';
  const { config } = state.current;
  const liveKeys = state.info?.live_keys ?? [];  // the server says which (GET /api/sessions/{id})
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
      timer = setTimeout(() => guarded(() => patchLive(s.path, Number(input.value), onPatched)), 250);
    });
    label.append(input, out);
    box.append(label);
  }
  box.append(el('span', { class: 'live-r', id: 'live-r' }));
  showLiveR();
  if (state.current.model === 'edmd') box.append(paceControl(onPaced));
  box.hidden = false;
}

// Watch mode: the engine outruns any display (the default run is over in
// well under a second), so a paced run keeps to the wall clock.
const PACES = [['as fast as possible', null], ['real time', 1], ['slow motion ×0.1', 0.1],
  ['slow motion ×0.01', 0.01]];

function paceControl(onPaced) {
  const label = el('label', { class: 'slider', title: 'simulated seconds per wall second' },
    '<span class="name">pace</span>');
  const select = el('select', { id: 'pace', 'aria-label': 'pace' });
  const now = state.info?.pace ?? null;
  for (const [text, value] of PACES) {
    const option = el('option', { value: value === null ? '' : String(value) }, text);
    if (value === now) option.selected = true;
    select.append(option);
  }
  select.addEventListener('change', () => guarded(async () => {
    const pace = select.value === '' ? null : Number(select.value);
    const cur = state.current;
    const r = await api.pace(cur.id, pace);
    if (state.current === cur) onPaced?.(r);
  }));
  label.append(select);
  return label;
}

let onPaced;
/** What the page does when the pace changes (app.js: the snapshot's refresh). */
export function setOnPaced(fn) { onPaced = fn; }

function showLiveR(path, value) {
  const { model, config } = state.current;
  const cfg = structuredClone(config);
  if (path) setPath(cfg, path, value);
  const cp = controlParameter(model, cfg);
  $('live-r').innerHTML = `${controlParameterHtml(cp.name)} = <b>${fmt(cp.value)}</b>`;
}

async function patchLive(path, value, onPatched) {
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
  onPatched?.();
}
