// The analysis view of the page (web/js/analysis.js) in headless Chromium:
// starts granserve, runs a short snapshot-preset session through the API,
// selects it on the page, presses "Analyse" and waits for the residence
// histogram, the spectrum, the velocity distributions and the profiles to be
// plotted, dK1 and dK2 against N~ among them. Keeps a
// screenshot in $GRAN_ARTIFACTS. Environment as tests/browser/frontend.test.mjs.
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

function startServer() {
  assert.ok(existsSync(granserve), `GRANSERVE=${granserve} does not exist; build granserve first`);
  const proc = spawn(granserve, ['--host', '127.0.0.1', '--port', '0', '--web-root',
    join(root, 'web'), '--presets', join(root, 'assets/presets'), '--threads', '8',
    '--default-session', 'none'], { stdio: ['ignore', 'pipe', 'pipe'] });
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

before(async () => {
  server = await startServer();
});

after(async () => {
  if (!server) return;
  const code = await stopServer(server.proc);
  assert.equal(code, 0, `granserve exit status after SIGTERM: ${code}\n${server.stderr()}`);
});

async function call(method, path, body) {
  const res = await fetch(`${server.base}${path}`, {
    method,
    headers: { 'Content-Type': 'application/json' },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await res.text();
  return { status: res.status, body: text ? JSON.parse(text) : null };
}

test('the page plots the analyses of a session', { timeout: 180000 }, async (t) => {
  const created = await call('POST', '/api/sessions', { preset: 'snapshot', sample_every: 0.25 });
  assert.equal(created.status, 201, JSON.stringify(created.body));
  const id = created.body.id;
  assert.equal((await call('POST', `/api/sessions/${id}/run`, { cycles: 200 })).status, 200);
  for (let i = 0; i < 600; i++) {
    const s = await call('GET', `/api/sessions/${id}`);
    if (s.body.state !== 'running') break;
    await new Promise((r) => setTimeout(r, 100));
  }

  const { chromium } = createRequire(join(root, 'web/package.json'))('playwright-core');
  assert.ok(existsSync(chromiumPath), `${chromiumPath} missing: apt-get install chromium`);
  const userDataDir = mkdtempSync(join(tmpdir(), 'granserve-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: chromiumPath,
    headless: true,
    viewport: { width: 1400, height: 1400 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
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
    await page.goto(`${server.base}/`);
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
    // 200 cycles make 10 energy windows of 20 cycles: dK against N~ is plotted.
    await page.waitForFunction(() => document.getElementById('an-energy').dataset.state !== 'empty');
    const energyNote = await page.textContent('#an-energy .an-note');
    assert.equal(await page.getAttribute('#an-energy', 'data-state'), 'plotted', energyNote);
    assert.ok(await page.$('#an-energy canvas'), 'energy: no canvas');
    assert.match(energyNote, /windows of 20 cycles/);
    await page.waitForFunction(() => /Regime: /.test(document.getElementById('an-status').textContent));
    assert.match(await page.textContent('#an-status'), /symmetric|bistable|asymmetric|oscillating/);

    mkdirSync(artifacts, { recursive: true });
    const shot = join(artifacts, 'analysis.png');
    await page.screenshot({ path: shot, fullPage: true });
    t.diagnostic(`screenshot: ${shot}`);
    assert.deepEqual(problems, []);
  } finally {
    await context.close();
    rmSync(userDataDir, { recursive: true, force: true });
  }
});
