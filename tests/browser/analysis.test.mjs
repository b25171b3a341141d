// The analysis view of the page (web/js/analysis.js) in headless Chromium:
// starts granserve, runs a short panels4-B session through the API,
// selects it on the page, presses "Analyse" and waits for the residence
// histogram, the spectrum, the velocity distributions and the profiles to be
// plotted, dK1 and dK2 against N~ among them. Then the phase-diagram panel
// (web/js/phase.js): a bad grid shows the server's 400, a 6 x 6 phase1
// diagram is computed and drawn, a large one is cancelled. Keeps screenshots
// in $GRAN_ARTIFACTS. Environment: tests/browser/harness.mjs.
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { test } from 'node:test';

import { artifacts, launchBrowser, serverForTests, watchConsole } from './harness.mjs';

const shared = serverForTests(['--default-session', 'none']);
const call = (...args) => shared.call(...args);

test('the page plots the analyses of a session', { timeout: 180000 }, async (t) => {
  // panels4-B at the default drive: the heavy fraction crosses the 60 %
  // threshold now and then (1 to 3 switches in the first 10000 cycles on
  // its seed, depending on the engine's trajectory). The run goes on in
  // chunks of 1000 cycles until the residence analysis has a complete stay
  // to plot (at most 60000 cycles, about 1 s of simulation a 10000), so that
  // the test does not hang, or fail, on one trajectory's luck.
  const created = await call('POST', '/api/sessions', { preset: 'panels4-B', sample_every: 0.25 });
  assert.equal(created.status, 201, JSON.stringify(created.body));
  const id = created.body.id;
  let cycles = 0;
  for (let chunk = 0; chunk < 60; chunk++) {
    assert.equal((await call('POST', `/api/sessions/${id}/run`, { cycles: 1000 })).status, 200);
    cycles += 1000;
    for (let i = 0; i < 600; i++) {
      const s = await call('GET', `/api/sessions/${id}`);
      if (s.body.state !== 'running') break;
      await new Promise((r) => setTimeout(r, 100));
    }
    // As the page asks it: the first 10 % dropped as transient.
    const r = await call('GET', `/api/sessions/${id}/analysis/residence?threshold=0.6&discard=0.1`);
    if (r.status === 200 && r.body.times.length >= 1) break;  // a complete stay
  }
  t.diagnostic(`panels4-B ran ${cycles} cycles`);

  const browser = await launchBrowser({ width: 1400, height: 1400 });
  const { context } = browser;
  const problems = [];
  try {
    const page = await context.newPage();
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    page.on('console', (m) => {
      // Chromium logs every non-2xx fetch: none is expected here.
      if (m.type() === 'error') {
        problems.push(`console error: ${m.text()}`);
      }
    });
    await page.goto(`${shared.server.base}/`);
    await page.click(`#sessions tr[data-id="${id}"]`);
    await page.waitForFunction((sid) => window.granserve?.sessionId === sid, id);
    assert.equal(await page.isVisible('#analysis-view'), true);
    await page.fill('#an-threshold', '0.6');
    await page.click('#an-refresh');
    for (const box of ['residence', 'spectrum', 'velocity', 'density', 'temperature']) {
      await page.waitForFunction((b) => {
        const s = document.getElementById(`an-${b}`).dataset.state;
        return s !== 'empty';
      }, box, { timeout: 60000 });
      const state = await page.getAttribute(`#an-${box}`, 'data-state');
      const text = await page.textContent(`#an-${box} .an-note`);
      assert.equal(state, 'plotted', `${box}: ${text}`);
      assert.ok(await page.$(`#an-${box} canvas`), `${box}: no canvas`);
    }
    // The residence analysis' stays are marked on the occupation chart.
    const stays = (await call('GET', `/api/sessions/${id}/analysis/residence?threshold=0.6&discard=0.1`)).body.intervals;
    assert.ok(stays.length >= 2, `panels4-B at 0.6 after ${cycles} cycles: ${stays.length} stays`);
    await page.waitForFunction((n) => document.getElementById('chart').dataset.stays === String(n),
      stays.length);
    // 200 cycles or more make 10 energy windows or more: dK against N~ is plotted.
    await page.waitForFunction(() => document.getElementById('an-energy').dataset.state !== 'empty');
    const energyNote = await page.textContent('#an-energy .an-note');
    assert.equal(await page.getAttribute('#an-energy', 'data-state'), 'plotted', energyNote);
    assert.ok(await page.$('#an-energy canvas'), 'energy: no canvas');
    assert.match(energyNote, /windows of \d+ cycles/);
    // The strip of stays says what it is; the regime line says what it drops.
    assert.equal(await page.isVisible('#stays-legend'), true, 'the stays strip has a legend');
    await page.waitForFunction(() => /Regime: /.test(document.getElementById('an-status').textContent));
    assert.match(await page.textContent('#an-status'), /symmetric|bistable|asymmetric|oscillating/);
    assert.match(await page.textContent('#an-status'), /after the first 10 % as transient/);

    mkdirSync(artifacts, { recursive: true });
    const shot = join(artifacts, 'analysis.png');
    await page.screenshot({ path: shot, fullPage: true });
    t.diagnostic(`screenshot: ${shot}`);

    // Every plot at 1024 and 1920 px: inside its box, and its tick labels
    // (read from uPlot, which draws them on the canvas) readable: no log
    // decade labelled "0", negative values with a true minus sign.
    for (const width of [1024, 1920]) {
      await page.setViewportSize({ width, height: 1400 });
      await page.waitForTimeout(300);  // the ResizeObserver resizes the plots
      const boxes = await page.evaluate(() => window.granserveAnalysis.plotted().map((id) => {
        const box = document.getElementById(`an-${id}`).getBoundingClientRect();
        const c = document.querySelector(`#an-${id} canvas`).getBoundingClientRect();
        return { id, inside: c.left >= box.left - 1 && c.right <= box.right + 1, c: c.right, b: box.right };
      }));
      for (const b of boxes) assert.ok(b.inside, `${width} px: ${b.id} canvas ends at ${b.c}, its box at ${b.b}`);
      const ticks = await page.evaluate(() => Object.fromEntries(window.granserveAnalysis.plotted()
        .map((id) => [id, window.granserveAnalysis.ticks(id)])));
      const freq = ticks.spectrum[0].filter((v) => v !== '');
      assert.ok(freq.length >= 2, `spectrum f ticks ${freq}`);
      for (const v of freq) assert.ok(Number(v) > 0, `${width} px: spectrum f tick "${v}"`);
      // The decades below this run's range (a long run reaches 1e-4 per
      // cycle) are labelled by the same formatter: never "0".
      assert.deepEqual(await page.evaluate(() => window.granserveAnalysis.logTicks([1e-4, 1e-3, 0.01, 0.1, 1])),
        ['1e-4', '1e-3', '0.01', '0.1', '1']);
      const dK = ticks.energy[1].filter((v) => v !== '');
      assert.ok(dK.length >= 2, `dK ticks ${dK}`);
      for (const v of dK) assert.ok(!v.startsWith('-'), `${width} px: dK tick "${v}" uses a hyphen`);
      assert.ok(dK.some((v) => v.startsWith('\u2212')), `${width} px: dK ticks ${dK} (dK < 0 here)`);
      await page.screenshot({ path: join(artifacts, `analysis-${width}.png`), fullPage: true });
    }
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
  }
});

/** Polls GET /api/phase-diagrams/{id} until the job ends; resolves with it. */
async function phaseJob(id) {
  for (let i = 0; i < 600; i++) {
    const r = await call('GET', `/api/phase-diagrams/${id}`);
    assert.equal(r.status, 200, JSON.stringify(r.body));
    if (r.body.state !== 'queued' && r.body.state !== 'running') return r.body;
    await new Promise((res) => setTimeout(res, 100));
  }
  throw new Error(`phase diagram ${id} did not finish in 60 s`);
}

test('the page computes, draws and cancels phase diagrams', { timeout: 180000 }, async (t) => {
  // The oracle: the same 6 x 6 phase1 diagram through the API (the mean
  // field is deterministic, so the page's job gives the same grid).
  const posted = await call('POST', '/api/phase-diagrams',
    { preset: 'phase1', config: { sweep: { nx: 6, ny: 6 } } });
  assert.equal(posted.status, 202, JSON.stringify(posted.body));
  const oracle = await phaseJob(posted.body.id);
  assert.equal(oracle.state, 'done', JSON.stringify(oracle.error));
  assert.equal((await call('DELETE', `/api/phase-diagrams/${posted.body.id}`)).status, 204);
  const result = oracle.result;
  assert.equal(result.grid.length, 36);
  const classes = [...new Set(result.grid.map((p) => p.regime))].sort();
  const unconverged = result.grid.filter((p) => p.converged === false).length;
  // phase1 (fig. phase1) has a symmetric region at low R_MF and an
  // asymmetric one at high R_MF for every mass ratio on its grid.
  assert.ok(classes.includes('symmetric') && classes.includes('asymmetric'), classes.join());
  const lineKeys = [...new Set(result.transitions.map((tr) => `${tr.below}|${tr.above}`))].sort();
  assert.ok(lineKeys.length > 0, 'phase1 has transitions');

  const browser = await launchBrowser({ width: 1400, height: 1400 });
  const { context } = browser;
  try {
    const page = await context.newPage();
    // Chromium logs every non-2xx fetch: one 400 is expected.
    const { problems, rejected } = watchConsole(page);
    await page.goto(`${shared.server.base}/`);
    await page.waitForFunction(() => document.getElementById('preset').options.length > 0);
    assert.equal(await page.isVisible('#phase-view'), true, 'there for an event-driven preset too');
    await page.selectOption('#preset', 'mft_solut-A');
    await page.waitForSelector('#phase-view', { state: 'visible' });
    await page.selectOption('#preset', 'phase1');
    assert.equal(await page.inputValue('#pd-preset'), 'phase1');

    // A grid beyond the server's bound: its 400 message is shown in the panel.
    await page.fill('#pd-nx', '65');
    await page.fill('#pd-ny', '6');
    await page.click('#pd-compute');
    await page.waitForSelector('#pd-error', { state: 'visible' });
    assert.match(await page.textContent('#pd-error'), /config\.sweep\.nx = 65: allowed at most 64/);
    assert.equal(await page.getAttribute('#phase-view', 'data-state'), 'error');
    assert.equal(rejected.length, 1, rejected.join('\n'));

    await page.fill('#pd-nx', '6');
    await page.click('#pd-compute');
    await page.waitForFunction(() => {
      const s = document.getElementById('phase-view').dataset.state;
      return s === 'drawn' || s === 'error';
    }, null, { timeout: 60000 });
    assert.equal(await page.getAttribute('#phase-view', 'data-state'), 'drawn',
      await page.textContent('#pd-error'));
    assert.equal(await page.isVisible('#pd-error'), false, 'the old error is cleared');
    assert.equal(await page.getAttribute('#pd-canvas', 'data-drawn'), '36');
    // Points without a verdict keep their best guess's colour and are hatched.
    assert.equal(await page.getAttribute('#pd-canvas', 'data-unconverged'), String(unconverged));
    assert.equal((await page.$$('#pd-legend li[data-hatch]')).length, unconverged > 0 ? 1 : 0);

    // The legend lists exactly the regimes of the result and its transition kinds.
    const legend = await page.$$eval('#pd-legend li[data-regime]',
      (lis) => lis.map((li) => ({ regime: li.dataset.regime, colour: li.dataset.colour })));
    assert.deepEqual(legend.map((l) => l.regime).sort(), classes);
    assert.deepEqual((await page.$$eval('#pd-legend li[data-line]', (lis) => lis.map((li) => li.dataset.line))).sort(),
      lineKeys);

    // Every regime's colour covers canvas pixels: a 6 x 6 grid cell is about
    // 100 x 50 device pixels (the plot is ~600 x 300), the lines and markers
    // cross only part of it, so 500 pixels is a fraction of one cell;
    // distinct colours must be distinct.
    assert.equal(new Set(legend.map((l) => l.colour)).size, legend.length);
    const pixels = await page.evaluate((colours) => {
      const c = document.getElementById('pd-canvas');
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      const want = colours.map((h) => [1, 3, 5].map((k) => parseInt(h.slice(k, k + 2), 16)));
      const n = colours.map(() => 0);
      let background = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (d[i] === 255 && d[i + 1] === 255 && d[i + 2] === 255) background++;
        want.forEach((w, k) => {
          if (d[i] === w[0] && d[i + 1] === w[1] && d[i + 2] === w[2]) n[k]++;
        });
      }
      return { counts: n, background, total: d.length / 4 };
    }, legend.map((l) => l.colour));
    legend.forEach((l, k) => assert.ok(pixels.counts[k] >= 500,
      `${l.regime} (${l.colour}): ${pixels.counts[k]} pixels`));
    // The cells fill the plot: the white margins (axes, labels) are less than half.
    assert.ok(pixels.background < pixels.total / 2, JSON.stringify(pixels));

    // The download link holds the result.
    const downloaded = await page.evaluate(async () => {
      const a = document.getElementById('pd-download');
      return { href: a.href, name: a.download, doc: await (await fetch(a.href)).json() };
    });
    assert.match(downloaded.name, /phase1-6x6\.json$/);
    assert.deepEqual(downloaded.doc.x, result.x);
    assert.deepEqual(downloaded.doc.grid.map((p) => p.regime), result.grid.map((p) => p.regime));

    mkdirSync(artifacts, { recursive: true });
    const shot = join(artifacts, 'phase-diagram.png');
    await (await page.$('#phase-view')).screenshot({ path: shot });
    t.diagnostic(`screenshot: ${shot}`);

    // Cancel: a 64 x 64 job is stopped and forgotten (the finished one was
    // deleted once drawn), so the server keeps no job of this page.
    await page.fill('#pd-nx', '64');
    await page.fill('#pd-ny', '64');
    await page.click('#pd-compute');
    await page.waitForFunction(() => /queued|running/.test(document.getElementById('phase-view').dataset.state));
    await page.waitForSelector('#pd-cancel:enabled');
    await page.click('#pd-cancel');
    await page.waitForFunction(() => document.getElementById('phase-view').dataset.state === 'cancelled');
    assert.equal(await page.isEnabled('#pd-compute'), true);
    const list = await call('GET', '/api/phase-diagrams');
    assert.deepEqual(list.body.phase_diagrams, []);
    assert.equal(await page.getAttribute('#pd-canvas', 'data-drawn'), '36', 'the drawn diagram stays');
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
  }
});

test('a locked session gets words, not an empty histogram', { timeout: 120000 }, async () => {
  // snapshot clusters in its first few hundred cycles at the default drive and
  // stays: no heavy switch, so no complete residence time in 200 cycles.
  const created = await call('POST', '/api/sessions', { preset: 'snapshot' });
  assert.equal(created.status, 201, JSON.stringify(created.body));
  const id = created.body.id;
  assert.equal((await call('POST', `/api/sessions/${id}/run`, { cycles: 200 })).status, 200);
  for (let i = 0; i < 600; i++) {
    if ((await call('GET', `/api/sessions/${id}`)).body.state !== 'running') break;
    await new Promise((r) => setTimeout(r, 100));
  }
  const browser = await launchBrowser({ width: 1400, height: 1400 });
  try {
    const page = await browser.context.newPage();
    await page.goto(`${shared.server.base}/`);
    await page.click(`#sessions tr[data-id="${id}"]`);
    await page.waitForFunction((sid) => window.granserve?.sessionId === sid, id);
    await page.click('#an-refresh');
    await page.waitForFunction(() => document.getElementById('an-residence').dataset.state !== 'empty',
      null, { timeout: 60000 });
    const text = await page.textContent('#an-residence .an-note');
    assert.match(text, /No complete residence time yet: 0 switches/);
    // What would give one: a longer run (or, locked, a larger box).
    assert.match(text, /run several times longer|locked on one side/);
    assert.notEqual(await page.getAttribute('#an-residence', 'data-state'), 'plotted');
    assert.equal(await page.$('#an-residence canvas'), null, 'an empty histogram was drawn');
    // Without residence times there is no synthetic dichotomic spectrum: the
    // legend lists only the curves that are drawn.
    await page.waitForFunction(() => document.getElementById('an-spectrum').dataset.state !== 'empty',
      null, { timeout: 60000 });
    const legend = await page.locator('#an-spectrum .u-legend .u-label').allTextContents();
    assert.ok(!legend.includes('synthetic dichotomic'), `legend: ${legend.join(', ')}`);
  } finally {
    await browser.close();
  }
});

// Layout at 1024 px: the phase-diagram canvas stays inside its panel, and a
// mean-field session shows only the analyses that apply to it (no particle
// boxes saying "not for the mean-field model").
test('at 1024 px the phase canvas fits its panel; mean-field sessions hide particle analyses',
  { timeout: 300000 }, async () => {
    const created = await call('POST', '/api/sessions', { preset: 'mft_solut-C' });
    assert.equal(created.status, 201, JSON.stringify(created.body));
    const id = created.body.id;
    assert.equal((await call('POST', `/api/sessions/${id}/run`, { cycles: 100 })).status, 200);
    const browser = await launchBrowser({ width: 1024, height: 1000 });
    try {
      const page = await browser.context.newPage();
      await page.goto(`${shared.server.base}/`);
      await page.waitForSelector(`#sessions tr[data-id="${id}"]`);
      await page.click(`#sessions tr[data-id="${id}"]`);
      await page.waitForFunction((sid) => window.granserve?.sessionId === sid, id);
      // Hidden once the page knows the kinds (fetched at its start; 5 s at most).
      await page.waitForFunction(() => ['velocity', 'density', 'temperature', 'energy']
        .every((b) => document.getElementById(`an-${b}`)?.hidden), null, { timeout: 5000 })
        .catch(() => {});
      for (const box of ['velocity', 'density', 'temperature', 'energy']) {
        assert.equal(await page.isVisible(`#an-${box}`), false, `${box} is hidden`);
      }
      for (const box of ['residence', 'spectrum']) {
        assert.equal(await page.isVisible(`#an-${box}`), true, `${box} is shown`);
      }
      // Its own units (it wore "t = 2000 s", "cycle", "events/s", "Run ... cycles").
      assert.equal(await page.textContent('#st-t-unit'), 'τ_s');
      assert.equal(await page.textContent('#cycles-unit'), 'τ_s');
      assert.equal(await page.textContent('#st-eps-unit'), 'steps/s');
      assert.equal(await page.isVisible('#st-cycle'), false, 'no drive cycles');

      await page.selectOption('#preset', 'phase1');
      await page.waitForSelector('#phase-view', { state: 'visible' });
      await page.fill('#pd-nx', '4');
      await page.fill('#pd-ny', '4');
      await page.click('#pd-compute');
      // 16 mean-field runs: a second or two, but the sanitizer build on a
      // loaded machine once took more than 90 s (the jobs run one at a time).
      await page.waitForFunction(() => document.getElementById('phase-view').dataset.state === 'drawn',
        null, { timeout: 240000 });
      const box = await page.evaluate(() => {
        const c = document.getElementById('pd-canvas').getBoundingClientRect();
        const p = document.getElementById('phase-view').getBoundingClientRect();
        return { canvasRight: c.right, panelRight: p.right, canvasLeft: c.left, panelLeft: p.left };
      });
      assert.ok(box.canvasLeft >= box.panelLeft - 0.5 && box.canvasRight <= box.panelRight + 0.5,
        `canvas ${box.canvasLeft}..${box.canvasRight} inside panel ${box.panelLeft}..${box.panelRight}`);
      mkdirSync(artifacts, { recursive: true });
      await page.screenshot({ path: join(artifacts, 'layout-1024.png'), fullPage: true });
    } finally {
      await browser.close();
    }
  });
