// The browser frontend end to end in headless Chromium: starts granserve on a
// free port, opens the page, creates a panels4-C session, runs it, and waits
// for the chart to receive points from the stream and the snapshot to load.
// Keeps a screenshot in $GRAN_ARTIFACTS (build/test-artifacts/).
//
// Then a saved session is restored from a file through the page.
//
// Environment: tests/browser/harness.mjs. Skips only when the server has no
// event-driven engine yet (POST /api/sessions answers 404 or 501); every
// other problem fails.
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, test } from 'node:test';

import { apiCaller, artifacts, launchBrowser, startServer, stopServer } from './harness.mjs';

const PRESET = 'panels4-C';

let server;
let engineMissing = null;

before(async () => {
  server = await startServer();
  // Does the server have an event-driven engine? Only a missing route or
  // 501 counts as "not landed yet".
  const res = await fetch(`${server.base}/api/sessions`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ model: 'edmd', preset: PRESET }),
  });
  const text = await res.text();
  if (res.status === 404 || res.status === 501) {
    engineMissing = `POST /api/sessions answers ${res.status}: ${text}`;
    return;
  }
  assert.equal(res.status, 201, `POST /api/sessions: ${text}`);
  const probe = JSON.parse(text);
  const del = await fetch(`${server.base}/api/sessions/${probe.id}`, { method: 'DELETE' });
  assert.equal(del.status, 204);
});

after(async () => {
  if (!server) return;
  const code = await stopServer(server.proc);
  assert.equal(code, 0, `granserve exit status after SIGTERM: ${code}\n${server.stderr()}`);
});

test('the page runs a preset session: chart points from the stream and a live snapshot',
  { timeout: 180000 }, async (t) => {
    if (engineMissing) {
      t.skip(`the event-driven engine has not landed: ${engineMissing}`);
      return;
    }
    const browser = await launchBrowser({ width: 1400, height: 950 });
    const { context } = browser;
    const problems = [];
    try {
      const page = await context.newPage();
      page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
      page.on('console', (m) => {
        // An API answer the page handles (e.g. a 409 an analysis explains)
        // is logged by Chromium as "Failed to load resource"; the page's own
        // error toast is checked below instead.
        const handled = /^Failed to load resource/.test(m.text()) &&
          /\/api\//.test(m.location()?.url ?? '');
        if (m.type() === 'error' && !handled) problems.push(`console error: ${m.text()}`);
      });
      page.on('requestfailed', (r) => {
        // Streams (occupation and frames) and image fetches are cancelled on
        // purpose when the page switches sessions, stops watching or closes.
        if (!/\/stream|\/frames|snapshot\.png/.test(r.url())) problems.push(`request failed: ${r.url()}`);
      });

      await page.goto(`${server.base}/`);
      await page.waitForSelector(`#preset option[value="${PRESET}"]`, { state: 'attached' });
      await page.selectOption('#preset', PRESET);
      // The control parameter as the paper prints it for panels4-C.
      await page.waitForFunction(() => document.getElementById('cp-value').textContent === '23.4');

      // Editing A updates R as you type: R ~ 1/A^2. Beside it the R at the
      // drive as it acts, the server's R_effective for the preset.
      await page.fill('[data-path="drive.amplitude"]', '0.4');
      assert.equal(await page.textContent('#cp-value'), '5.85');
      await page.fill('[data-path="drive.amplitude"]', '0.2');
      assert.equal(await page.textContent('#cp-value'), '23.4');
      const derived = (await apiCaller(server.base)('GET', `/api/presets/${PRESET}`)).body.derived;
      const effective = Number(/as it acts: ([0-9.e+]+)/.exec(await page.textContent('#cp-effective'))?.[1]);
      assert.ok(Math.abs(effective - derived.R_effective) <= 0.005 * derived.R_effective,
        `page ${effective}, server ${derived.R_effective}`);

      // granserve may start with a default session, which the page shows.
      const shown = await page.evaluate(() => window.granserve?.sessionId ?? null);
      await page.click('#create');
      await page.waitForFunction((old) => {
        const id = window.granserve?.sessionId ?? null;
        return id !== null && id !== old;
      }, shown);
      const id = await page.evaluate(() => window.granserve.sessionId);
      await page.waitForFunction((sid) => document.getElementById('session-title').textContent
        .includes(sid), id);
      await page.fill('#cycles', '400');
      await page.click('#run');

      // The chart receives samples from the SSE stream, the snapshot loads.
      await page.waitForFunction(() => window.granserve.points >= 5, null, { timeout: 120000 });
      await page.waitForFunction(() => {
        const img = document.getElementById('snapshot');
        return window.granserve.snapshotsLoaded >= 1 && img.complete && img.naturalWidth > 0;
      }, null, { timeout: 60000 });

      // Watch mode: the pace control sets the session's pace on the server,
      // and back to as fast as possible.
      await page.selectOption('#pace', '1');
      await page.waitForFunction(async (sid) => (await (await fetch(`/api/sessions/${sid}`)).json())
        .pace === 1, id, { timeout: 10000, polling: 200 });
      await page.selectOption('#pace', '');
      await page.waitForFunction(async (sid) => (await (await fetch(`/api/sessions/${sid}`)).json())
        .pace === null, id, { timeout: 10000, polling: 200 });

      // A live change of nu on the running (or just finished) session.
      const before = await page.evaluate(() => window.granserve.points);
      await page.fill('input[type="range"][data-path="drive.frequency"]', '50');
      await page.waitForFunction(async (sid) => {
        const r = await fetch(`/api/sessions/${sid}`);
        const s = await r.json();
        return (s.changes ?? []).length >= 1;
      }, id, { timeout: 30000, polling: 500 });

      // The chart's series carry numbers, not just x values.
      const sample = await page.evaluate(() => {
        const el = document.getElementById('chart');
        return { points: Number(el.dataset.points), legend: el.textContent };
      });
      assert.ok(sample.points >= before, `chart points ${sample.points}`);
      assert.match(sample.legend, /left_light/);
      // The paper's view by default: the left compartment only, no dashes.
      assert.doesNotMatch(sample.legend, /right/);

      // The share of each species on the left: one curve per species in [0, 1].
      await page.selectOption('#chart-view', 'fraction');
      await page.waitForFunction(() => document.getElementById('chart').dataset.view === 'fraction');
      // The legend's values follow at the next draw ('–' until then: 1 run in 5 read it).
      await page.waitForFunction(() => [...document.querySelectorAll('#chart .u-legend .u-value')]
        .slice(1).every((e) => e.textContent !== '–'));
      const shares = await page.evaluate(() => [...document.querySelectorAll('#chart .u-legend .u-value')]
        .slice(1).map((e) => e.textContent));
      assert.match(await page.textContent('#chart'), /left_heavy \/ heavy/);
      for (const v of shares) assert.ok(Number(v) >= 0 && Number(v) <= 1, `share ${v}`);
      // Both compartments: two panels, the left one above the right one
      // (tests/browser/charts.test.mjs zooms them together).
      await page.selectOption('#chart-view', 'both');
      await page.waitForFunction(() => document.getElementById('chart').dataset.view === 'both');
      const panels = await page.evaluate(() => [...document.querySelectorAll('#chart .chart-panel')]
        .map((p) => [...p.querySelectorAll('.u-legend .u-label')].slice(1).map((l) => l.textContent)));
      assert.deepEqual(panels, [['left_light', 'left_heavy'], ['right_light', 'right_heavy']]);
      // The last 100 cycles of the 400 run: the x axis starts at the latest
      // point - 100, not at 0.
      await page.selectOption('#chart-window', '100');
      await page.selectOption('#chart-view', 'left');
      await page.waitForFunction(() => {
        const r = window.granserve.chartRange;
        return r && r.last > 150 && Math.abs(r.min - (r.last - 100)) < 1e-6;
      });

      // Downloads point at the session's data.
      assert.match(await page.getAttribute('#dl-csv', 'href'), new RegExp(`/api/sessions/${id}/occupation.*format=csv`));
      const csv = await page.evaluate(async (href) => (await fetch(href)).text(),
        await page.getAttribute('#dl-csv', 'href'));
      assert.ok(csv.split('\n').length >= 3, `CSV download: ${csv.slice(0, 200)}`);
      // The movie of the whole run (made small here: a few frames); a build
      // without libavcodec (-DGRAN_MOVIE=OFF) answers 501 naming the package.
      const movie = await page.getAttribute('#dl-movie', 'href');
      assert.match(movie, new RegExp(`/api/sessions/${id}/movie\\?caption=1$`));
      const mp4 = await page.evaluate(async (href) => {
        const res = await fetch(`${href}&every=100&width=96&height=64`);
        return { status: res.status, type: res.headers.get('Content-Type'), text: res.ok ? '' : await res.text() };
      }, movie);
      if (mp4.status === 501) {
        assert.match(mp4.text, /libavcodec-dev/);
      } else {
        assert.deepEqual(mp4, { status: 200, type: 'video/mp4', text: '' });
      }
      // Clicking the link says what happens (a movie took 6-40 s with nothing
      // on the page): "making the movie", then ready (or why not).
      await page.evaluate(() => {
        const a = document.getElementById('dl-movie');
        a.href = `${a.href}&every=100&width=96&height=64`;
      });
      await page.click('#dl-movie');
      await page.waitForFunction(() => /movie ready|no movie/.test(
        document.getElementById('dl-progress').textContent), null, { timeout: 60000 });
      const said = await page.textContent('#dl-progress');
      if (mp4.status === 501) assert.match(said, /libavcodec-dev/);
      else assert.match(said, /movie ready: s\d+-cycles-/);

      mkdirSync(artifacts, { recursive: true });
      const shot = join(artifacts, 'frontend.png');
      await page.screenshot({ path: shot, fullPage: true });
      t.diagnostic(`screenshot: ${shot}`);
      assert.equal(await page.isVisible('#toast'), false,
        `the page shows an error: ${await page.textContent('#toast')}`);

      assert.deepEqual(problems, []);

      // Reset empties the chart; delete removes the session from the server.
      // (A status poll in flight may meet the deleted session's 404, which
      // Chromium logs: from here on only page errors count.)
      problems.length = 0;
      await page.waitForFunction(() => document.getElementById('state').textContent !== 'running',
        null, { timeout: 120000 });
      await page.click('#reset');
      await page.waitForFunction(() => window.granserve.points === 0);
      await page.click('#delete');
      await page.waitForFunction(() => window.granserve.sessionId === null);
      const gone = await fetch(`${server.base}/api/sessions/${id}`);
      assert.equal(gone.status, 404);
      assert.deepEqual(problems.filter((p) => p.startsWith('page error')), []);
    } finally {
      await browser.close();
    }
  });

test('the page restores a saved session from its state file', { timeout: 180000 }, async (t) => {
  if (engineMissing) {
    t.skip(`the event-driven engine has not landed: ${engineMissing}`);
    return;
  }
  const call = apiCaller(server.base);
  const created = await call('POST', '/api/sessions', { preset: 'snapshot', seed: 7 });
  assert.equal(created.status, 201, JSON.stringify(created.body));
  const id = created.body.id;
  assert.equal((await call('POST', `/api/sessions/${id}/run`, { cycles: 30 })).status, 200);
  for (let i = 0; i < 600 && (await call('GET', `/api/sessions/${id}`)).body.state === 'running'; i++) {
    await new Promise((r) => setTimeout(r, 100));
  }
  const saved = await call('GET', `/api/sessions/${id}/state`);
  assert.equal(saved.status, 200);
  const original = (await call('GET', `/api/sessions/${id}/occupation`)).body.samples;
  assert.equal(original.length, 30);

  const browser = await launchBrowser({ width: 1400, height: 950 });
  const problems = [];
  try {
    const page = await browser.context.newPage();
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    await page.goto(`${server.base}/`);
    await page.waitForSelector(`#sessions tr[data-id="${id}"]`);

    // Not JSON: the page says so and names the file; no session is made.
    const before = (await call('GET', '/api/sessions')).body.sessions.length;
    await page.setInputFiles('#restore-file',
      { name: 'notes.txt', mimeType: 'text/plain', buffer: Buffer.from('grains!') });
    await page.waitForSelector('#toast', { state: 'visible' });
    assert.match(await page.textContent('#toast'), /^notes\.txt: not a JSON file/);
    // JSON, but not a state: the server's 400 names the bad key.
    const wrong = { ...saved.body, format: 'something-else' };
    await page.setInputFiles('#restore-file', { name: 'wrong.json', mimeType: 'application/json',
      buffer: Buffer.from(JSON.stringify(wrong)) });
    await page.waitForFunction(() => /^wrong\.json: /.test(document.getElementById('toast').textContent));
    assert.match(await page.textContent('#toast'), /state\.format/);
    assert.equal((await call('GET', '/api/sessions')).body.sessions.length, before);

    // The real file: a new session with the same series, shown at once.
    await page.setInputFiles('#restore-file', { name: `granserve-${id}-state.json`,
      mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(saved.body)) });
    await page.waitForFunction((old) => {
      const sid = window.granserve?.sessionId;
      return sid && sid !== old && window.granserve.points === 30;
    }, id);
    const copy = await page.evaluate(() => window.granserve.sessionId);
    await page.waitForSelector(`#sessions tr[data-id="${copy}"].selected`);
    const restored = (await call('GET', `/api/sessions/${copy}/occupation`)).body.samples;
    assert.deepEqual(restored, original);
    assert.equal((await call('GET', `/api/sessions/${copy}`)).body.cycle, saved.body.cycle);
    assert.deepEqual(problems, []);
  } finally {
    await browser.close();
  }
});

// The paper's picture at the door: the default session s1 (the snapshot
// preset, Lx = 34 sigma) clusters when the page's Run is pressed once (its
// default of 2000 cycles). Judged as the scorecard judges a clustered run:
// over the last 1000 cycles at least 80 % of the samples have 80 % of the
// heavy grains on one side (a symmetric gas of 30 grains: about 1e-3). The
// wall time is printed, not asserted (a slow machine is no failure).
test('the default session clusters after one press of Run', { timeout: 180000 }, async (t) => {
  if (engineMissing) {
    t.skip(`the event-driven engine has not landed: ${engineMissing}`);
    return;
  }
  const call = apiCaller(server.base);
  const s1 = await call('GET', '/api/sessions/s1');
  if (s1.status === 404) {
    t.skip('no default session s1 (deleted by an earlier test)');
    return;
  }
  const browser = await launchBrowser({ width: 1400, height: 950 });
  try {
    const page = await browser.context.newPage();
    await page.goto(`${server.base}/`);
    await page.waitForSelector('#sessions tr[data-id="s1"]');
    await page.click('#sessions tr[data-id="s1"]');
    await page.waitForFunction(() => window.granserve?.sessionId === 's1');
    const before = (await call('GET', '/api/sessions/s1')).body.cycle ?? 0;
    const started = Date.now();
    await page.click('#run');
    let info;
    for (let i = 0; i < 1200; i++) {
      info = (await call('GET', '/api/sessions/s1')).body;
      if (info.state !== 'running' && info.cycle >= before + 1999) break;
      await new Promise((r) => setTimeout(r, 100));
    }
    const seconds = (Date.now() - started) / 1000;
    t.diagnostic(`s1: ${info.cycle} cycles in ${seconds.toFixed(1)} s wall`);
    const samples = (await call('GET', '/api/sessions/s1/occupation')).body.samples;
    const last = samples.slice(-1000);
    assert.ok(last.length >= 900, `${last.length} samples`);
    const decided = last.filter((s) => {
      const left = s.compartments[0].counts[1], right = s.compartments[1].counts[1];
      const f = left / (left + right);
      return f >= 0.8 || f <= 0.2;
    }).length;
    assert.ok(decided >= 0.8 * last.length,
      `heavy grains 80 % on one side in ${decided} of the last ${last.length} samples`);
    await page.waitForTimeout(1500);  // the snapshot of the clustered box
    mkdirSync(artifacts, { recursive: true });
    await page.screenshot({ path: join(artifacts, 'default-session-clustered.png') });
  } finally {
    await browser.close();
  }
});

// The race of the page issue: the page loads while s1's history is still on
// its way, the user creates a session within a second, and the late s1 load
// used to switch the live stream back to s1 (the new chart froze for good).
// s1's history is held back 3 s here, so the race happens every time.
test('a late history of the previous session never takes the stream back', { timeout: 180000 },
  async (t) => {
    if (engineMissing) {
      t.skip(`the event-driven engine has not landed: ${engineMissing}`);
      return;
    }
    const call = apiCaller(server.base);
    if ((await call('GET', '/api/sessions/s1')).status === 404) {
      t.skip('no default session s1 (deleted by an earlier test)');
      return;
    }
    const browser = await launchBrowser({ width: 1400, height: 950 });
    try {
      const page = await browser.context.newPage();
      const streams = [];
      page.on('request', (r) => {
        if (/\/stream/.test(r.url())) streams.push(new URL(r.url()).pathname);
      });
      await page.route('**/api/sessions/s1/occupation**', async (route) => {
        await new Promise((r) => setTimeout(r, 3000));
        await route.continue();
      });
      await page.goto(`${server.base}/`);
      await page.waitForSelector(`#preset option[value="${PRESET}"]`, { state: 'attached' });
      await page.selectOption('#preset', PRESET);
      await page.click('#create');
      await page.waitForFunction(() => window.granserve?.sessionId && window.granserve.sessionId !== 's1');
      const id = await page.evaluate(() => window.granserve.sessionId);
      await page.fill('#cycles', '300');
      await page.click('#run');
      // Past s1's delayed history: the page must still show the new session.
      await page.waitForTimeout(4500);
      assert.equal(await page.evaluate(() => window.granserve.sessionId), id);
      assert.equal(streams.at(-1), `/api/sessions/${id}/stream`, `streams opened: ${streams}`);
      await page.waitForFunction(() => window.granserve.points >= 300, null, { timeout: 60000 });
      assert.equal((await call('DELETE', `/api/sessions/${id}`)).status, 204);
    } finally {
      await browser.close();
    }
  });

test('each preset says on the page what it reproduces, claim by claim', { timeout: 120000 },
  async () => {
    const browser = await launchBrowser({ width: 1400, height: 950 });
    const call = apiCaller(server.base);
    try {
      const page = await browser.context.newPage();
      await page.goto(`${server.base}/`);
      await page.waitForSelector('#preset option[value="panels4-C"]', { state: 'attached' });
      const marks = { yes: 'reproduced', no: 'not reproduced', 'calibration target': 'calibrated on it',
        'not judged': 'reported' };
      for (const name of ['panels4-C', 'distribu']) {
        const preset = (await call('GET', `/api/presets/${name}`)).body;
        await page.selectOption('#preset', name);
        const items = page.locator('#preset-reproduces li');
        await page.waitForFunction((n) => document.querySelectorAll('#preset-reproduces li').length === n,
          preset.reproduces.length + 1);
        const texts = await items.allTextContents();
        // One line per claim of the preset file, as the file has it, then who
        // measured them (the command, the commit, the seeds).
        preset.reproduces.forEach((c, k) => {
          assert.ok(texts[k].startsWith(`${marks[c.ours]} ${c.claim}: ${c.measured}`), texts[k]);
        });
        const by = preset.reproduces[0].measured_by;
        assert.ok(texts.at(-1).includes(by.command) && texts.at(-1).includes(by.commit), texts.at(-1));
        assert.ok(texts.at(-1).includes(`seeds ${by.seeds.join(', ')}`), texts.at(-1));
        // The drive's departures from the text, in words, beside the preset.
        const departures = await page.locator('#preset-departures li').allTextContents();
        assert.deepEqual(departures, preset.derived.departures);
        const head = await page.locator('#preset-departures p').textContent();
        assert.match(head, preset.derived.departures.length ? /departs from the paper's text/
          : /follows the paper's text/);
      }
      mkdirSync(artifacts, { recursive: true });
      await page.locator('.setup').screenshot({ path: join(artifacts, 'frontend-reproduces.png') });
    } finally {
      await browser.close();
    }
  });

// The start screen describes one run: the session pane's title names the
// session, its preset and its R, and the form starts on that preset (the
// user's own pick in the form wins until a session is picked in the table).
test('the start screen shows the session preset and R, and the form starts on it',
  { timeout: 120000 }, async (t) => {
    const call = apiCaller(server.base);
    const s1 = await call('GET', '/api/sessions/s1');
    if (s1.status === 404) {
      t.skip('no default session s1 (deleted by an earlier test)');
      return;
    }
    const preset = s1.body.preset;
    const R = s1.body.derived.R;
    const browser = await launchBrowser({ width: 1024, height: 900 });
    try {
      const page = await browser.context.newPage();
      await page.goto(`${server.base}/`);
      await page.waitForFunction(() => window.granserve?.sessionId === 's1');
      await page.waitForFunction((p) => document.getElementById('preset').value === p, preset);
      const title = await page.textContent('#session-title');
      assert.match(title, /^Session s1 · /);
      assert.ok(title.includes(preset), `title "${title}" names the preset ${preset}`);
      // R as the page prints it (3 significant digits), from the API's derived R.
      const shown = Number(/R = ([0-9.]+)/.exec(title)?.[1]);
      assert.ok(Math.abs(shown - R) <= 0.005 * R, `title "${title}" shows R = ${R}`);
      // The form describes the same preset: its R is the session's.
      assert.equal(Number(await page.textContent('#cp-value')), shown);
      // The user's pick stays; a click on the session in the table brings its preset back.
      await page.selectOption('#preset', 'panels4-D');
      await page.click('#sessions tr[data-id="s1"]');
      await page.waitForFunction((p) => document.getElementById('preset').value === p, preset);
      if (s1.body.samples > 0) await page.waitForFunction(() => window.granserve.points > 0);
      await page.evaluate(() => window.scrollTo(0, 0));
      mkdirSync(artifacts, { recursive: true });
      await page.screenshot({ path: join(artifacts, 'frontend-start-1024.png') });
    } finally {
      await browser.close();
    }
  });

// A long run does not swamp the page: the chart holds at most ~40000 points
// (the history decimated by ?every=, the live stream coarsened as it grows),
// while the API keeps every sample.
test('a long run keeps the chart bounded by decimation', { timeout: 240000 }, async () => {
  const call = apiCaller(server.base);
  const created = await call('POST', '/api/sessions', { preset: 'panels4-C', sample_every: 0.25 });
  assert.equal(created.status, 201, JSON.stringify(created.body));
  const id = created.body.id;
  const browser = await launchBrowser({ width: 1400, height: 950 });
  try {
    const page = await browser.context.newPage();
    const streams = [];
    page.on('request', (r) => {
      if (/\/stream/.test(r.url())) streams.push(new URL(r.url()).searchParams.get('every'));
    });
    await page.goto(`${server.base}/`);
    await page.waitForSelector(`#sessions tr[data-id="${id}"]`);
    await page.click(`#sessions tr[data-id="${id}"]`);
    await page.waitForFunction((sid) => window.granserve?.sessionId === sid, id);
    // 12500 cycles at 4 samples per cycle: 50000 samples.
    assert.equal((await call('POST', `/api/sessions/${id}/run`, { cycles: 12500 })).status, 200);
    for (let i = 0; i < 1200; i++) {
      if ((await call('GET', `/api/sessions/${id}`)).body.state !== 'running') break;
      await new Promise((r) => setTimeout(r, 100));
    }
    const total = (await call('GET', `/api/sessions/${id}`)).body.samples;
    assert.equal(total, 50000);
    // The page says how much the server keeps: 50,000 samples, 2.5 % of --max-samples.
    await page.waitForFunction(() => /^50,000 samples \(2\.5 % of the limit\)$/
      .test(document.getElementById('st-series').textContent));
    // An unlimited run: the progress bar is indeterminate (no value), not stuck at 0.
    assert.equal((await call('POST', `/api/sessions/${id}/run`, {})).status, 200);
    await page.waitForFunction(() => !document.getElementById('st-progress').hasAttribute('value'),
      null, { timeout: 10000 });
    assert.equal((await call('POST', `/api/sessions/${id}/pause`, {})).status, 200);
    await page.waitForFunction(() => window.granserve.chartRange?.last >= 12400, null, { timeout: 60000 });
    const points = await page.evaluate(() => window.granserve.points);
    assert.ok(points <= 40001 && points >= 10000, `chart points ${points} of ${total} samples`);
    assert.ok(streams.some((e) => Number(e) >= 2), `stream strides ${streams.join(',')}`);
  } finally {
    await browser.close();
  }
});
