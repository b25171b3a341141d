// The sweep panel of the page (web/js/sweep.js) in headless Chromium against
// granserve's /api/sweeps: shown for event-driven presets only; a bad axis
// shows the server's 400 message word for word; a 3 x 2 sweep of panels4-B
// over drive.frequency runs to 6 / 6 points, its plot holds one marker per
// point with the records' values (and the mean over the seeds), its axes name
// the key and the quantity, and the CSV link gives the points table; a failed
// point is listed, not plotted; Cancel stops a long sweep and leaves nothing
// on the server. Keeps screenshots in $GRAN_ARTIFACTS. Environment:
// tests/browser/harness.mjs (GRANSERVE must have the sweep API, 99fad3a).
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { artifacts, launchBrowser, serverForTests, watchConsole } from './harness.mjs';

const shared = serverForTests(['--default-session', 'none']);
const call = (...args) => shared.call(...args);

/** Polls GET /api/sweeps/{id} until the sweep ends; resolves with it. */
async function sweepDone(id) {
  // 100 ms x 1200: 6 points of 300 panels4-B cycles take well under a second
  // (~0.02 s a point here); two minutes leaves room for a loaded machine or a
  // sanitizer build.
  for (let i = 0; i < 1200; i++) {
    const r = await call('GET', `/api/sweeps/${id}`);
    assert.equal(r.status, 200, JSON.stringify(r.body));
    if (r.body.state !== 'queued' && r.body.state !== 'running') return r.body;
    await new Promise((res) => setTimeout(res, 100));
  }
  throw new Error(`sweep ${id} did not finish in 120 s`);
}

/** The page: console errors other than the expected 400s are problems. */
async function openPage(context) {
  const page = await context.newPage();
  const { problems, rejected } = watchConsole(page);
  await page.goto(`${shared.server.base}/`);
  await page.waitForFunction(() => document.getElementById('sw-preset').options.length > 0);
  return { page, problems, rejected };
}

// The plot as x, the markers (one series per regime, merged back into one
// column: each point is in exactly one) and the means (the last series).
const plotData = (page) => page.evaluate(() => {
  const u = window.granserveSweep.plot();
  if (!u) return u;
  const marks = u.data.slice(1, -1);
  const merged = u.data[0].map((_, i) => marks.map((m) => m[i]).find((v) => v != null) ?? null);
  const markerSeries = u.series.slice(1, -1).map((s) => ({ label: s.label, stroke: s.stroke(u, 1) }));
  return { data: [u.data[0], merged, u.data.at(-1)], x: u.axes[0].label, y: u.axes[1].label,
    each: marks.map((m) => m.filter((v) => v != null).length), markerSeries };
});

test('the sweep panel runs a sweep, plots it and links its CSV', { timeout: 300000 }, async (t) => {
  // The oracle for the message: the server's own answer to the same body.
  const badBody = { preset: 'panels4-B', axes: ['drive.frekuency=40,50'], seeds: [1], cycles: 300 };
  const bad = await call('POST', '/api/sweeps', badBody);
  assert.notEqual(bad.status, 404, 'GRANSERVE has no /api/sweeps: build it from 99fad3a or later');
  assert.equal(bad.status, 400, JSON.stringify(bad.body));
  assert.equal(bad.body.error.field, 'axes');

  const browser = await launchBrowser({ width: 1400, height: 1400 });
  let id;
  try {
    const { page, problems, rejected } = await openPage(browser.context);
    // Shown for the form's event-driven preset, hidden for a mean-field one
    // (a sweep runs the EDMD model); the panel's preset follows the form's.
    await page.waitForSelector('#sweep-view', { state: 'visible' });
    const offered = await page.$$eval('#sw-preset option', (os) => os.map((o) => o.value));
    assert.ok(offered.includes('panels4-B') && !offered.includes('phase1'), offered.join());
    await page.selectOption('#preset', 'mft_solut-A');
    await page.waitForSelector('#sweep-view', { state: 'hidden' });
    await page.selectOption('#preset', 'panels4-B');
    await page.waitForSelector('#sweep-view', { state: 'visible' });
    assert.equal(await page.inputValue('#sw-preset'), 'panels4-B');

    // A bad axis: the server's 400 message, word for word, next to the form.
    await page.fill('#sw-key', 'drive.frekuency');
    await page.fill('#sw-values', '40,50');
    await page.fill('#sw-seeds', '1');
    await page.fill('#sw-cycles', '300');
    await page.click('#sw-start');
    await page.waitForSelector('#sw-error', { state: 'visible' });
    assert.equal(await page.textContent('#sw-error'), bad.body.error.message);
    assert.equal(await page.getAttribute('#sweep-view', 'data-state'), 'error');
    assert.equal(rejected.length, 1, rejected.join('\n'));
    // Seeds the page cannot turn into an array are refused before any request.
    await page.fill('#sw-seeds', '3:1');
    await page.click('#sw-start');
    await page.waitForFunction(() => /^seeds: "3:1"/.test(document.getElementById('sw-error').textContent));
    assert.equal(rejected.length, 1, 'no request for bad seeds');
    assert.deepEqual((await call('GET', '/api/sweeps')).body.sweeps, [], 'a refused sweep is not kept');

    // 3 frequencies x 2 seeds = 6 points of 300 cycles.
    await page.fill('#sw-key', 'drive.frequency');
    await page.fill('#sw-values', '40,50,60');
    await page.fill('#sw-seeds', '1:2');
    await page.click('#sw-start');
    // Two minutes: see sweepDone.
    await page.waitForFunction(() => !/submitting|queued|running/
      .test(document.getElementById('sweep-view').dataset.state), null, { timeout: 120000 });
    assert.equal(await page.getAttribute('#sweep-view', 'data-state'), 'done',
      await page.textContent('#sw-error'));
    assert.equal(await page.isVisible('#sw-error'), false, 'the old error is cleared');
    assert.match(await page.textContent('#sw-status'), /^sweep w\d+ done: 6 \/ 6 points done, in /);
    assert.equal(await page.getAttribute('#sweep-view', 'data-done'), '6');
    assert.equal(await page.getAttribute('#sweep-view', 'data-points'), '6');

    id = await page.getAttribute('#sweep-view', 'data-sweep');
    const oracle = await sweepDone(id);
    assert.equal(oracle.state, 'done');
    assert.equal(oracle.points.length, 6);
    // One marker per point, in axis order and then seed order, with the
    // record's value; the mean over the two seeds once per frequency.
    const expect = (key) => oracle.points
      .map((p) => ({ x: p.values['drive.frequency'], seed: p.seed, y: key(p.record) }))
      .sort((a, b) => a.x - b.x || a.seed - b.seed);
    const heavy = expect((r) => r.heavy_left_sd);
    let shown = await plotData(page);
    // The axes by the form's names, with their units.
    assert.equal(shown.x, 'ν = drive.frequency (Hz)');
    assert.equal(shown.y, 'heavy left fraction, sd (0 to 0.5)', 'the default: the spread, which tells clustering apart');
    assert.deepEqual(shown.data[0], heavy.map((e) => e.x));
    assert.deepEqual(shown.data[1], heavy.map((e) => e.y));
    assert.equal(shown.data[1].filter((v) => v != null).length, 6);
    assert.equal(await page.getAttribute('#sw-plot', 'data-markers'), '6');
    // Coloured by regime: one marker series per regime the records have,
    // each holding that regime's points, in distinct colours.
    const regimes = [...new Set(oracle.points.map((p) => p.record.regime))];
    const order = ['symmetric', 'asymmetric', 'bistable', 'oscillating', ''];
    regimes.sort((a, b) => order.indexOf(a) - order.indexOf(b));
    assert.equal(await page.getAttribute('#sw-plot', 'data-regimes'),
      regimes.map((r) => r || 'none').join(','));
    assert.deepEqual(shown.each, regimes.map((r) => oracle.points.filter((p) => p.record.regime === r).length));
    assert.deepEqual(shown.markerSeries.map((m) => m.label.split(' (')[0]), regimes.map((r) => r || 'no regime'));
    assert.equal(new Set(shown.markerSeries.map((m) => m.stroke)).size, regimes.length);
    const means = shown.data[2].filter((v) => v != null);
    assert.equal(means.length, 3);
    // The page's mean of two doubles against this one: same operations, but
    // allow for the last bit of a different summation order.
    means.forEach((m, k) => assert.ok(Math.abs(m - (heavy[2 * k].y + heavy[2 * k + 1].y) / 2) < 1e-12,
      `mean at ${heavy[2 * k].x}: ${m}`));

    // Another quantity: the heavy species' temperature (panels4-B's species 1).
    await page.selectOption('#sw-quantity', 'temperature.1');
    await page.waitForFunction(() => document.getElementById('sw-plot').dataset.quantity === 'temperature.1');
    shown = await plotData(page);
    assert.equal(shown.y, 'T of heavy, time average (erg)');
    assert.deepEqual(shown.data[1], expect((r) => r.temperature[1]).map((e) => e.y));
    assert.equal(await page.getAttribute('#sw-plot', 'data-markers'), '6');
    await page.selectOption('#sw-quantity', 'heavy_left_mean');

    // The CSV link: the header line and one row per point.
    const csv = await page.evaluate(async () => {
      const a = document.getElementById('sw-csv');
      const res = await fetch(a.href);
      return { href: a.getAttribute('href'), name: a.download, visible: !a.hidden,
        type: res.headers.get('content-type'), text: await res.text() };
    });
    assert.equal(csv.href, `/api/sweeps/${id}?format=csv`);
    assert.equal(csv.name, `granserve-sweep-${id}-points.csv`);
    assert.ok(csv.visible);
    assert.match(csv.type, /^text\/csv/);
    const lines = csv.text.trim().split('\n');
    assert.match(lines[0], /^id,drive\.frequency,seed,status,heavy_left_mean,/);
    assert.equal(lines.length, 1 + 6, csv.text);
    for (const row of lines.slice(1)) assert.match(row, /^\d+,(40|50|60),[12],done,/);

    mkdirSync(artifacts, { recursive: true });
    const shot = join(artifacts, 'sweep.png');
    await (await page.$('#sweep-view')).screenshot({ path: shot });
    t.diagnostic(`screenshot: ${shot}`);
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
  }
  // The page keeps its last sweep on the server (for the CSV link).
  assert.equal((await call('DELETE', `/api/sweeps/${id}`)).status, 204);
});

test('failed points are listed, not plotted; Cancel stops a sweep', { timeout: 300000 }, async (t) => {
  const browser = await launchBrowser({ width: 1400, height: 1400 });
  try {
    const { page, problems } = await openPage(browser.context);
    await page.waitForSelector('#sweep-view', { state: 'visible' });
    // A preset does not stall within a short run, so the server's answer is
    // rewritten here: point 1 of a 2-point sweep reported failed, as the
    // server reports a stalled run (status "failed" and its message).
    await page.route(/\/api\/sweeps\/w\d+$/, async (route) => {
      const res = await route.fetch();
      const body = await res.json();
      if (body.points?.[1]) {
        Object.assign(body.points[1], { status: 'failed', record: null, message: 'stalled (test)' });
        body.progress.failed = 1;
        body.progress.done = body.points.filter((p) => p.status === 'done').length;
      }
      await route.fulfill({ response: res, json: body });
    });
    await page.selectOption('#sw-preset', 'panels4-B');
    await page.fill('#sw-key', 'drive.frequency');
    await page.fill('#sw-values', '40,50');
    await page.fill('#sw-seeds', '1');
    await page.fill('#sw-cycles', '100');
    await page.click('#sw-start');
    // Two minutes: see sweepDone.
    await page.waitForFunction(() => document.getElementById('sweep-view').dataset.state === 'done',
      null, { timeout: 120000 });
    assert.equal(await page.getAttribute('#sweep-view', 'data-failed'), '1');
    assert.match(await page.textContent('#sw-status'), /1 \/ 2 points done, 1 failed/);
    const failed = await page.$$eval('#sw-failed li', (lis) => lis.map((li) => li.textContent));
    assert.deepEqual(failed, ['point 1 (drive.frequency=50, seed 1) failed: stalled (test)']);
    assert.equal(await page.getAttribute('#sw-plot', 'data-markers'), '1');
    assert.deepEqual((await plotData(page)).data[0], [40]);
    await page.unroute(/\/api\/sweeps\/w\d+$/);

    // Cancel: panels4-C for 10^6 cycles a point would run for many minutes;
    // the DELETE stops it within a chunk of events and the server forgets it.
    // The earlier sweeps stay on the server (their results are not lost).
    const before = (await call('GET', '/api/sweeps')).body.sweeps.map((s) => s.id);
    assert.ok(before.length >= 1, 'the failed-point sweep is kept');
    await page.fill('#sw-cycles', '1000000');
    await page.selectOption('#sw-preset', 'panels4-C');
    await page.click('#sw-start');
    await page.waitForFunction(() => /queued|running/.test(document.getElementById('sweep-view').dataset.state));
    await page.waitForSelector('#sw-cancel:enabled');
    // The previous sweep's plot and failed point went with it.
    assert.equal(await page.getAttribute('#sw-plot', 'data-markers'), '0');
    assert.equal(await page.isVisible('#sw-failed'), false);
    const listed = (await call('GET', '/api/sweeps')).body.sweeps.map((s) => s.id);
    assert.equal(listed.length, before.length + 1, `sweeps kept: ${listed}`);
    await page.click('#sw-cancel');
    await page.waitForFunction(() => document.getElementById('sweep-view').dataset.state === 'cancelled');
    assert.match(await page.textContent('#sw-status'), /cancelled after 0 \/ 2 points/);
    assert.equal(await page.isEnabled('#sw-start'), true);
    const left = (await call('GET', '/api/sweeps')).body.sweeps.map((s) => s.id);
    assert.deepEqual(left, before, 'the cancelled sweep is forgotten, the earlier ones kept');
    assert.equal(await page.isVisible('#sw-csv'), false, 'no link to a forgotten sweep');
    await page.screenshot({ path: join(artifacts, 'sweep-page.png'), fullPage: true });
    t.diagnostic(`screenshot: ${join(artifacts, 'sweep-page.png')}`);
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
  }
});

// The default sweep teaches the right lesson (issue #25, item 5): on the
// default preset (snapshot or panels4-C: the panels4 mixture), Start with the
// form as it comes sweeps the box width over the paper's four panels (Lx =
// 62, 80, 120, 160 sigma), 20000 cycles a point, and the points cross from
// clustered to symmetric: more than one regime colour, and the heavy
// fraction's spread falls from the narrowest box to the widest (measured:
// 0.47 and 0 at 31 cm, 0.12 at 80 cm, seeds 1 and 2). About 12 s here.
test('the default sweep shows a regime change', { timeout: 300000 }, async () => {
  const browser = await launchBrowser({ width: 1280, height: 1000 });
  try {
    const { page, problems } = await openPage(browser.context);
    await page.waitForSelector('#sweep-view', { state: 'visible' });
    // The form's preset (the default session's, snapshot) or the panel's own
    // default (panels4-C): the same mixture either way.
    assert.match(await page.inputValue('#sw-preset'), /^(snapshot|panels4-[A-D])$/);
    assert.equal(await page.inputValue('#sw-key'), 'box.width');
    await page.click('#sw-start');
    await page.waitForFunction(() => document.getElementById('sweep-view').dataset.state === 'done',
      null, { timeout: 240000 });
    const regimes = (await page.getAttribute('#sw-plot', 'data-regimes')).split(',');
    assert.ok(regimes.length >= 2, `one regime only: ${regimes}`);
    const shown = await plotData(page);
    assert.equal(shown.x, 'Lₓ = box.width (cm)');
    const at = (w) => shown.data[1].filter((_, i) => shown.data[0][i] === w);
    const mean = (a) => a.reduce((x, y) => x + y, 0) / a.length;
    assert.ok(mean(at(31)) > mean(at(80)) + 0.1,
      `heavy left sd ${mean(at(31))} at 31 cm, ${mean(at(80))} at 80 cm`);
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
  }
});
