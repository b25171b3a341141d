// What the browser tests share: where things are, granserve started on a free
// loopback port and stopped with SIGTERM, a JSON caller of its API, and
// headless Debian Chromium through playwright-core.
//
// Environment: GRANSERVE (the executable), GRAN_SOURCE_DIR (the source tree),
// GRAN_ARTIFACTS (where screenshots go), CHROMIUM (default /usr/bin/chromium).
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { after, before } from 'node:test';
import { fileURLToPath } from 'node:url';

export const root = process.env.GRAN_SOURCE_DIR ??
  join(dirname(fileURLToPath(import.meta.url)), '../..');
export const granserve = process.env.GRANSERVE ?? join(root, 'build/server/granserve');
export const artifacts = process.env.GRAN_ARTIFACTS ?? join(root, 'build/test-artifacts');
export const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';

function loadPlaywright() {
  const pkg = join(root, 'web/package.json');
  try {
    return createRequire(pkg)('playwright-core');
  } catch (e) {
    throw new Error(`playwright-core is not installed in ${root}/web/node_modules: ` +
      `run "npm install" in web/ (scripts/test does it) (${e.message})`);
  }
}

/**
 * Starts granserve --port 0 with `extraArgs` and resolves with
 * {proc, base, stderr()} once it prints that it listens (30 s at most).
 */
export function startServer(extraArgs = []) {
  assert.ok(existsSync(granserve), `GRANSERVE=${granserve} does not exist; build granserve first`);
  const proc = spawn(granserve, ['--host', '127.0.0.1', '--port', '0', '--web-root',
    join(root, 'web'), '--presets', join(root, 'assets/presets'), '--threads', '8', ...extraArgs],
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
export function stopServer(proc) {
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

/**
 * granserve started with `extraArgs` before the calling file's tests and
 * stopped after them (its exit status after SIGTERM must be 0). Returns an
 * object whose `server` ({proc, base, stderr()}) and `call` (apiCaller of
 * it) are set once the file's `before` hook has run.
 */
export function serverForTests(extraArgs = []) {
  const shared = { server: null, call: null };
  before(async () => {
    shared.server = await startServer(extraArgs);
    shared.call = apiCaller(shared.server.base);
  });
  after(async () => {
    if (!shared.server) return;
    const code = await stopServer(shared.server.proc);
    assert.equal(code, 0, `granserve exit status after SIGTERM: ${code}\n${shared.server.stderr()}`);
  });
  return shared;
}

/**
 * Collects what a page reports wrong: `problems` (page errors and console
 * errors) and `rejected` (the console lines of 400 answers, which Chromium
 * logs for every non-2xx fetch, kept apart for tests that expect some).
 */
export function watchConsole(page) {
  const problems = [];
  const rejected = [];
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    if (/status of 400/.test(m.text())) rejected.push(m.text());
    else problems.push(`console error: ${m.text()}`);
  });
  return { problems, rejected };
}

/** call(method, path, body) against `base`: resolves with {status, body (parsed JSON)}. */
export function apiCaller(base) {
  return async (method, path, body) => {
    const res = await fetch(`${base}${path}`, {
      method,
      headers: { 'Content-Type': 'application/json' },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    const text = await res.text();
    return { status: res.status, body: text ? JSON.parse(text) : null };
  };
}

/**
 * Launches headless Chromium with a fresh profile; resolves with
 * {context, close()} (close also removes the profile).
 */
export async function launchBrowser(viewport) {
  const { chromium } = loadPlaywright();
  assert.ok(existsSync(chromiumPath), `${chromiumPath} missing: apt-get install chromium`);
  const userDataDir = mkdtempSync(join(tmpdir(), 'granserve-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: chromiumPath,
    headless: true,
    viewport,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  return {
    context,
    close: async () => {
      await context.close();
      rmSync(userDataDir, { recursive: true, force: true });
    },
  };
}
