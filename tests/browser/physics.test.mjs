// web/js/physics.js: the page's eq. (R) against the captions of the paper's
// figures, read from the same preset files the server uses.
import assert from 'node:assert/strict';
import { readdirSync, readFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { test } from 'node:test';
import { fileURLToPath } from 'node:url';

const root = process.env.GRAN_SOURCE_DIR ?? join(dirname(fileURLToPath(import.meta.url)), '../..');
const {
  EDMD_DEFAULTS, controlParameter, controlParameterR, effectiveR, fmt, meanDiameter, sampleCounts,
  triangleEquivalentAmplitude,
} = await import(join(root, 'web/js/physics.js'));

const presetsDir = join(root, 'assets/presets');
const presets = readdirSync(presetsDir)
  .filter((f) => f.endsWith('.json'))
  .map((f) => ({ name: f.slice(0, -5), doc: JSON.parse(readFileSync(join(presetsDir, f))) }));

test('R of every event-driven preset matches the caption of its figure', () => {
  const withCaption = presets.filter((p) => p.doc.model === 'edmd' && p.doc.caption?.R);
  assert.ok(withCaption.length >= 8, 'panels4 and panels4dp carry R in their captions');
  for (const { name, doc } of withCaption) {
    const R = controlParameterR(doc);
    // Captions print R with one decimal: the paper rounds, e.g. 5.85 -> 5.8,
    // so half a unit of the last digit plus float noise.
    assert.ok(Math.abs(R - doc.caption.R) <= 0.05 + 1e-9, `${name}: R = ${R}, caption ${doc.caption.R}`);
  }
});

test('R follows eq. (R) in each ingredient', () => {
  const base = { gravity: 981, barrier: { height: 6 }, drive: { amplitude: 0.2, frequency: 47 },
    restitution: { r: 0.85 }, box: { width: 40 },
    species: [{ count: 60, diameter: 0.5 }, { count: 30, diameter: 0.5 }] };
  const R0 = controlParameterR(base);
  const scaled = (patch) => controlParameterR({ ...base, ...patch }) / R0;
  assert.ok(Math.abs(scaled({ drive: { amplitude: 0.4, frequency: 47 } }) - 0.25) < 1e-12);
  assert.ok(Math.abs(scaled({ drive: { amplitude: 0.2, frequency: 94 } }) - 0.25) < 1e-12);
  assert.ok(Math.abs(scaled({ box: { width: 80 } }) - 0.25) < 1e-12);
  assert.ok(Math.abs(scaled({ barrier: { height: 12 } }) - 2) < 1e-12);
  assert.ok(Math.abs(scaled({ restitution: { r: 1 } })) < 1e-12);
});

// The effective R (core/analysis/control_parameter.h): the triangle at scale
// 1 is the caption's R, a scale s divides it by s^2, the sawtooth rises at
// half the triangle's speed (R x 4), the sine's mean speed is the triangle's.
test('the effective R uses the triangle-equivalent amplitude', () => {
  const base = { gravity: 981, barrier: { height: 6 },
    drive: { waveform: 'triangle', amplitude: 0.2, frequency: 47, scale: 1 },
    restitution: { r: 0.85 }, box: { width: 40 },
    species: [{ count: 60, diameter: 0.5 }, { count: 30, diameter: 0.5 }] };
  const R = controlParameterR(base);
  const with_ = (drive) => effectiveR({ ...base, drive: { ...base.drive, ...drive } }) / R;
  assert.ok(Math.abs(with_({}) - 1) < 1e-12);
  assert.ok(Math.abs(with_({ scale: 0.5 }) - 4) < 1e-12);
  assert.ok(Math.abs(with_({ waveform: 'sawtooth', scale: 0.5 }) - 16) < 1e-12);
  assert.ok(Math.abs(with_({ waveform: 'sine', scale: 0.5 }) - 4) < 1e-12);
  assert.equal(with_({ waveform: 'none' }), Infinity);
  assert.equal(triangleEquivalentAmplitude({ waveform: 'sawtooth', amplitude: 0.2, scale: 0.6 }), 0.06);
});

// The page's defaults are the engine's (core/edmd/config.h, DriveDef).
test('the page\'s drive defaults are the engine\'s', () => {
  const header = readFileSync(join(root, 'core/edmd/config.h'), 'utf8');
  const drive = header.slice(header.indexOf('struct DriveDef'), header.indexOf('};', header.indexOf('struct DriveDef')));
  const wave = /Waveform waveform = Waveform::k(\w+);/.exec(drive)[1].toLowerCase();
  const scale = Number(/double scale = ([0-9.]+);/.exec(drive)[1]);
  const amplitude = Number(/double amplitude = ([0-9.]+);/.exec(drive)[1]);
  assert.equal(EDMD_DEFAULTS.drive.waveform, wave);
  assert.equal(EDMD_DEFAULTS.drive.scale, scale);
  assert.equal(EDMD_DEFAULTS.drive.amplitude, amplitude);
});

test('sigma is the number-weighted mean diameter', () => {
  assert.equal(meanDiameter([{ count: 30, diameter: 1 }, { count: 10, diameter: 3 }]), 1.5);
  assert.ok(Number.isNaN(meanDiameter([])));
});

test('mean-field presets show R_MF from the preset', () => {
  const mf = presets.find((p) => p.name === 'mft_solut-B').doc;
  assert.deepEqual(controlParameter('meanfield', mf), { name: 'R_MF', value: 12 });
});

test('numbers are shown with three significant digits', () => {
  assert.equal(fmt(23.4123), '23.4');
  assert.equal(fmt(0), '0');
  assert.equal(fmt(NaN), '–');
  assert.equal(fmt(1234567), '1.23e+6');
});

test('samples of either layout give counts per compartment and species', () => {
  assert.deepEqual(sampleCounts({ compartments: [{ counts: [1, 2] }, { counts: [3, 4] }] }),
    [[1, 2], [3, 4]]);
  assert.deepEqual(sampleCounts({ counts: [[1, 2], [3, 4]] }), [[1, 2], [3, 4]]);
});
