// The browser frontend end to end in headless Chromium: starts granserve on a
// free port, opens the page, creates a panels4-C session, runs it, and waits
// for the chart to receive points from the stream and the snapshot to load.
// Keeps a screenshot in $GRAN_ARTIFACTS (build/test-artifacts/).
//
// Environment: GRANSERVE (the executable), GRAN_SOURCE_DIR (the source tree),
// GRAN_ARTIFACTS (where the screenshot goes), CHROMIUM (default
// /usr/bin/chromium). Skips only when the server has no event-driven engine
// yet (POST /api/sessions answers 404 or 501); every other problem fails.
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { after, before, test } from 'node:test';
import { fileURLToPath } from 'node:url';

const root = process.env.GRAN_SOURCE_DIR ?? join(dirname(fileURLToPath(import.meta.url)), '../..');
const granserve = process.env.GRANSERVE ?? join(root, 'build/server/granserve');
const artifacts = process.env.GRAN_ARTIFACTS ?? join(root, 'build/test-artifacts');
const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';
const PRESET = 'panels4-C';

function loadPlaywright() {
  const pkg = join(root, 'web/package.json');
  try {
    return createRequire(pkg)('playwright-core');
  } catch (e) {
    throw new Error(`playwright-core is not installed in ${root}/web/node_modules: ` +
      `run "npm install" in web/ (scripts/test does it) (${e.message})`);
  }
}

/** Starts granserve --port 0 and resolves with {proc, base} once it listens. */
function startServer() {
  assert.ok(existsSync(granserve), `GRANSERVE=${granserve} does not exist; build granserve first`);
  const proc = spawn(granserve, ['--host', '127.0.0.1', '--port', '0', '--web-root',
    join(root, 'web'), '--presets', join(root, 'assets/presets'), '--threads', '8'],
  { stdio: ['ignore', 'pipe', 'pipe'] });
  let stderr = '';
  proc.stderr.on('data', (d) => { stderr += d; });
  return new Promise((resolve, reject) => {
    let out = '';
    const timer = setTimeout(() => reject(new Error(`granserve did not start in 30 s: ${stderr}`)), 30000);
    proc.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/granserve listening on (http:\/\/[^\s]+)/);
      if (m) {
        clearTimeout(timer);
        resolve({ proc, base: m[1], stderr: () => stderr });
      }
    });
    proc.on('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`granserve exited with ${code} before listening: ${stderr}`));
    });
  });
}

/** Sends SIGTERM and resolves with the exit code (rejects after 20 s). */
function stopServer(proc) {
  if (proc.exitCode !== null) return Promise.resolve(proc.exitCode);
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => {
      proc.kill('SIGKILL');
      reject(new Error('granserve did not stop within 20 s of SIGTERM'));
    }, 20000);
    proc.on('exit', (code, signal) => {
      clearTimeout(timer);
      resolve(code ?? signal);
    });
    proc.kill('SIGTERM');
  });
}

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
    const { chromium } = loadPlaywright();
    assert.ok(existsSync(chromiumPath), `${chromiumPath} missing: apt-get install chromium`);
    const userDataDir = mkdtempSync(join(tmpdir(), 'granserve-chromium-'));
    const context = await chromium.launchPersistentContext(userDataDir, {
      executablePath: chromiumPath,
      headless: true,
      viewport: { width: 1400, height: 950 },
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
        '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    });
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
        // Streams and image fetches are cancelled on purpose when the page
        // switches sessions or closes.
        if (!/\/stream|snapshot\.png/.test(r.url())) problems.push(`request failed: ${r.url()}`);
      });

      await page.goto(`${server.base}/`);
      await page.waitForSelector(`#preset option[value="${PRESET}"]`, { state: 'attached' });
      await page.selectOption('#preset', PRESET);
      // The control parameter as the paper prints it for panels4-C.
      await page.waitForFunction(() => document.getElementById('cp-value').textContent === '23.4');

      // Editing A updates R as you type: R ~ 1/A^2.
      await page.fill('[data-path="drive.amplitude"]', '0.4');
      assert.equal(await page.textContent('#cp-value'), '5.85');
      await page.fill('[data-path="drive.amplitude"]', '0.2');
      assert.equal(await page.textContent('#cp-value'), '23.4');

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
      assert.match(sample.legend, /N1 left/);

      // Downloads point at the session's data.
      assert.match(await page.getAttribute('#dl-csv', 'href'), new RegExp(`/api/sessions/${id}/occupation.*format=csv`));
      const csv = await page.evaluate(async (href) => (await fetch(href)).text(),
        await page.getAttribute('#dl-csv', 'href'));
      assert.ok(csv.split('\n').length >= 3, `CSV download: ${csv.slice(0, 200)}`);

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
      await context.close();
      rmSync(userDataDir, { recursive: true, force: true });
    }
  });
