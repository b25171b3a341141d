// web/js/physics.js: the page's eq. (R) against the captions of the paper's
// figures, read from the same preset files the server uses, with the engine's
// defaults taken from a running granserve (GET /api/schema) as the page does.
import assert from 'node:assert/strict';
import { readdirSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { after, test } from 'node:test';
import { apiCaller, root, startServer, stopServer } from './harness.mjs';

const {
  controlParameter, controlParameterR, edmdDefault, effectiveR, fmt, fmtCount, meanDiameter, sampleCounts,
  setEdmdDefaults, triangleEquivalentAmplitude,
} = await import(join(root, 'web/js/physics.js'));

// Started before any test is defined: every test below needs the defaults.
const server = await startServer();
const call = apiCaller(server.base);
after(async () => assert.equal(await stopServer(server.proc), 0, server.stderr()));
{
  const { status, body } = await call('GET', '/api/schema');
  assert.equal(status, 200);
  setEdmdDefaults(body.edmd.defaults);
}

const presetsDir = join(root, 'assets/presets');
const presets = readdirSync(presetsDir)
  .filter((f) => f.endsWith('.json'))
  .map((f) => ({ name: f.slice(0, -5), doc: JSON.parse(readFileSync(join(presetsDir, f))) }));

// The status line showed "cycle 1.00000e+6": counts and cycles are written
// in full.
test('cycles and counts are written in full, never with an exponent', () => {
  assert.equal(fmtCount(1e6), '1,000,000');
  assert.equal(fmtCount(100000), '100,000');
  assert.equal(fmtCount(2.5), '2.5');
  assert.equal(fmtCount(0), '0');
  assert.equal(fmtCount(null), '–');
});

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

// The page computes R and the effective R of a preset file (which leaves out
// what it does not change) with the server's defaults; the server computes
// both from the parsed config (GET /api/presets, derived). Same formula, same
// doubles: the only difference allowed is the order of a few products.
test('the page\'s R of every preset file is the server\'s', async () => {
  const { status, body } = await call('GET', '/api/presets');
  assert.equal(status, 200);
  const served = new Map(body.presets.map((p) => [p.name, p]));
  let compared = 0;
  for (const { name, doc } of presets.filter((p) => p.doc.model === 'edmd')) {
    const derived = served.get(name)?.derived;
    assert.ok(derived, `${name} is served with its derived values`);
    const close = (a, b) => Math.abs(a - b) <= 1e-12 * Math.max(1, Math.abs(b));
    assert.ok(close(controlParameterR(doc), derived.R), `${name}: page R ${controlParameterR(doc)}, server ${derived.R}`);
    const eff = effectiveR(doc);
    if (derived.R_effective === null) assert.ok(!Number.isFinite(eff), `${name}: page R_eff ${eff}, server none`);
    else assert.ok(close(eff, derived.R_effective), `${name}: page R_eff ${eff}, server ${derived.R_effective}`);
    compared += 1;
  }
  assert.ok(compared >= 13, `every event-driven preset compared (${compared})`);
});

// A body that leaves things out (as a script's would): the page fills them
// with the served defaults, the server with its own; R and the effective R of
// the session the server creates must be the page's.
test('the page\'s R of a partial body is the one of the session it creates', async () => {
  const bodies = [{}, { drive: { frequency: 30 } }, { drive: { waveform: 'triangle', scale: 1 } },
    { box: { width: 40 }, restitution: { r: 0.9 } }, { drive: { waveform: 'none' } },
    { species: [{ count: 10, diameter: 0.4 }, { count: 5, diameter: 0.8, mass: 1 }] }];
  for (const partial of bodies) {
    const body = partial;
    const created = await call('POST', '/api/sessions', { model: 'edmd', config: partial });
    assert.equal(created.status, 201, JSON.stringify(created.body));
    const { R, R_effective: eff } = created.body.derived;
    const close = (a, b) => Math.abs(a - b) <= 1e-12 * Math.max(1, Math.abs(b));
    const what = JSON.stringify(partial);
    assert.ok(close(controlParameterR(body), R), `${what}: page R ${controlParameterR(body)}, server ${R}`);
    if (eff === null) assert.equal(effectiveR(body), Infinity, what);
    else assert.ok(close(effectiveR(body), eff), `${what}: page R_eff ${effectiveR(body)}, server ${eff}`);
    assert.equal((await call('DELETE', `/api/sessions/${created.body.id}`)).status, 204);
  }
});

test('the defaults are read before use and cannot be changed by a caller', () => {
  const wave = edmdDefault('drive.waveform');
  assert.ok(['triangle', 'sawtooth', 'sine', 'none'].includes(wave), wave);
  assert.throws(() => { edmdDefault('drive').waveform = 'none'; }, TypeError);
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
