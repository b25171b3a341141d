// The paper's control parameter and what the form needs from a preset.
// Pure functions of a config and the engine's defaults, which the page takes
// from the server (GET /api/schema, edmd.defaults) before it computes
// anything: imported by the page and by tests/browser/physics.test.mjs.

let edmdDefaults = null;

/** Sets the engine's defaults (GET /api/schema's edmd.defaults: cm g s Hz erg). */
export function setEdmdDefaults(defaults) {
  const freeze = (o) => {
    if (o && typeof o === 'object') Object.values(o).forEach(freeze);
    return Object.freeze(o);
  };
  edmdDefaults = freeze(structuredClone(defaults));
}

/** The engine's defaults; throws before setEdmdDefaults(). */
export function edmdDefault(path) {
  if (!edmdDefaults) throw new Error('physics.js: the engine\'s defaults are not loaded (GET /api/schema)');
  return path.split('.').reduce((o, k) => (o == null ? undefined : o[k]), edmdDefaults);
}

/** Number-weighted mean diameter of a species list (sigma of eq. R). */
export function meanDiameter(species) {
  let n = 0;
  let sum = 0;
  for (const s of species) {
    n += s.count;
    sum += s.count * s.diameter;
  }
  return n > 0 ? sum / n : NaN;
}

/**
 * Eq. (R): R = g h / (A^2 nu^2) (1 - r^2) N^2 sigma^2 / Lx^2, with g gravity,
 * h the barrier height, A the drive amplitude, nu its frequency, r the
 * restitution, N the number of grains, sigma their number-weighted mean
 * diameter and Lx the width of the whole box. NaN when undefined.
 */
export function controlParameterR(cfg) {
  const g = cfg.gravity ?? edmdDefault('gravity');
  const h = cfg.barrier?.height ?? edmdDefault('barrier.height');
  const A = cfg.drive?.amplitude ?? edmdDefault('drive.amplitude');
  const nu = cfg.drive?.frequency ?? edmdDefault('drive.frequency');
  const r = cfg.restitution?.r ?? edmdDefault('restitution.r');
  const Lx = cfg.box?.width ?? edmdDefault('box.width');
  const species = cfg.species ?? edmdDefault('species');
  // Outside the physical range R has no meaning (the server rejects these).
  if (species.some((s) => !(s.count >= 0) || !(s.diameter > 0))) return NaN;
  if (!(Lx > 0) || !(A > 0) || !(nu > 0) || !(h > 0) || !(g >= 0) || !(r > 0 && r <= 1)) return NaN;
  const N = species.reduce((a, s) => a + s.count, 0);
  const sigma = meanDiameter(species);
  const drive = A * nu;
  const crowding = (N * sigma) / Lx;
  const R = ((g * h) / (drive * drive)) * (1 - r * r) * crowding * crowding;
  return Number.isFinite(R) ? R : NaN;
}

/**
 * The amplitude of the triangle wave (the paper's symmetric sawtooth, A = half
 * the stroke) whose base moves as fast on average, while it moves, as this
 * drive's (core/analysis/control_parameter.h): the triangle and the sine
 * scale * A, the sawtooth scale * A / 2 (it rises at 2 scale A nu), none 0.
 */
export function triangleEquivalentAmplitude(drive) {
  const A = Number(drive?.amplitude ?? edmdDefault('drive.amplitude'));
  const s = Number(drive?.scale ?? edmdDefault('drive.scale'));
  const wave = drive?.waveform ?? edmdDefault('drive.waveform');
  const factor = { triangle: 1, sine: 1, sawtooth: 0.5, none: 0 }[wave];
  return factor === undefined ? NaN : factor * s * A;
}

/**
 * The base's largest speed (cm/s) of a config's drive block (core/edmd/drive.h,
 * max_speed): the triangle 4 scale A nu, the sawtooth 2 scale A nu (its
 * rise), the sine 2 pi scale A nu, none 0.
 */
export function baseTopSpeed(drive) {
  const A = Number(drive?.amplitude ?? edmdDefault('drive.amplitude'));
  const s = Number(drive?.scale ?? edmdDefault('drive.scale'));
  const nu = Number(drive?.frequency ?? edmdDefault('drive.frequency'));
  const wave = drive?.waveform ?? edmdDefault('drive.waveform');
  const per = { triangle: 4, sawtooth: 2, sine: 2 * Math.PI, none: 0 }[wave];
  return per === undefined ? NaN : per * s * A * nu;
}

/**
 * Eq. (R) at the drive as it acts: the caption's formula with the
 * triangle-equivalent amplitude (the R to set beside the mean field's R_MF).
 * Infinite without a moving base, NaN when undefined.
 */
export function effectiveR(cfg) {
  const a = triangleEquivalentAmplitude(cfg.drive);
  if (a === 0) return Infinity;
  return controlParameterR({ ...cfg, drive: { ...(cfg.drive ?? {}), amplitude: a } });
}

/** The control parameter shown for a config of either model. */
export function controlParameter(model, cfg) {
  if (model === 'meanfield') return { name: 'R_MF', value: Number(cfg.R_MF) };
  return { name: 'R', value: controlParameterR(cfg) };
}

/** "R" or "R<sub>MF</sub>": the name of a control parameter in HTML. */
export const controlParameterHtml = (name) => (name === 'R_MF' ? 'R<sub>MF</sub>' : 'R');

/** A number for display: 3 significant digits, no exponent in normal ranges. */
export function fmt(x, digits = 3) {
  if (x === null || x === undefined || !Number.isFinite(Number(x))) return '–';
  const v = Number(x);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-3) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toString();
}

/**
 * A count or a cycle as a reader wants it: whole numbers in full with
 * thousands separators (1,000,000, never 1.00000e+6), a fractional cycle
 * with at most three decimals.
 */
export function fmtCount(x) {
  if (x === null || x === undefined || !Number.isFinite(Number(x))) return '–';
  const v = Number(x);
  if (Math.abs(v) >= 1e15) return fmt(v, 6);
  return v.toLocaleString('en-US', { maximumFractionDigits: 3 });
}

/**
 * Splits an occupation sample into per-compartment, per-species counts.
 * Accepts the API's {"compartments": [{"counts": [..]}, ..]} and the engine's
 * {"counts": [[..], ..]}.
 */
export function sampleCounts(sample) {
  if (Array.isArray(sample.compartments)) return sample.compartments.map((c) => c.counts ?? []);
  if (Array.isArray(sample.counts)) return sample.counts;
  return [];
}

// The transient the page drops before the residence times and the regime
// (the regime analysis' own default): one definition for the regime badge
// (js/regime.js) and the analyses panel (js/analysis.js), so that both count
// the same switches.
export const TRANSIENT_DISCARD = 0.1;
