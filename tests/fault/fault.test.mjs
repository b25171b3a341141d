// Faults a real granserve process must survive without losing data (the
// hardening issue): a SIGKILL in the middle of a run, a full disk, a data
// dir full of garbage. Runs the built granserve (GRANSERVE) through
// tests/browser/harness.mjs; needs no browser.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync, readFileSync, readdirSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { test } from 'node:test';

import { apiCaller, startServer, stopServer } from '../browser/harness.mjs';

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function killHard(proc) {
  return new Promise((resolve) => {
    proc.on('exit', (code, signal) => resolve(signal ?? code));
    proc.kill('SIGKILL');
  });
}

test('a SIGKILL mid-run loses at most the save interval; deleted sessions stay deleted',
  { timeout: 120000 }, async () => {
    const dir = mkdtempSync(join(tmpdir(), 'granserve-kill-'));
    try {
      const server = await startServer(['--data-dir', dir, '--save-interval', '1']);
      const call = apiCaller(server.base);
      const made = await call('POST', '/api/sessions', { preset: 'panels4-C', seed: 3 });
      assert.equal(made.status, 201);
      const id = made.body.id;
      const gone = await call('POST', '/api/sessions', { preset: 'snapshot' });
      assert.equal((await call('DELETE', `/api/sessions/${gone.body.id}`)).status, 204);
      assert.equal((await call('POST', `/api/sessions/${id}/run`, {})).status, 200);
      await sleep(3500);  // three save intervals into the run
      const before = (await call('GET', `/api/sessions/${id}`)).body;
      assert.equal(await killHard(server.proc), 'SIGKILL');

      const again = await startServer(['--data-dir', dir]);
      const call2 = apiCaller(again.base);
      const back = await call2('GET', `/api/sessions/${id}`);
      assert.equal(back.status, 200, JSON.stringify(back.body));
      // At most one interval (1 s) of the run lost: at least a third of it kept.
      assert.ok(back.body.cycle > 0.3 * before.cycle,
        `restored at cycle ${back.body.cycle}, was at ${before.cycle} when killed`);
      assert.equal(back.body.state, 'paused');
      assert.equal((await call2('GET', `/api/sessions/${gone.body.id}`)).status, 404);
      // The id of the deleted session is not given out again.
      const next = await call2('POST', '/api/sessions', { preset: 'snapshot' });
      assert.ok(Number(next.body.id.slice(1)) > Number(gone.body.id.slice(1)), next.body.id);
      assert.equal(await stopServer(again.proc), 0);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  });

// A save wrote the whole series as JSON under the session's lock: with
// --save-interval 1, 10 of 10 kills of a mean-field session filling 2e6
// samples came back at 0 samples. The series is appended to a file beside a
// small document now. Kills at seeded random moments of a fast-sampling
// run: each restart has at least the samples the run had 2 s (the interval,
// and a second for the save itself) before its kill, and the download has
// exactly the samples the status counts.
test('SIGKILLs at random moments lose at most about the save interval of samples',
  { timeout: 240000 }, async () => {
    const dir = mkdtempSync(join(tmpdir(), 'granserve-kills-'));
    let seed = 12345;  // a fixed LCG: the same moments on every run
    const random = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648);
    try {
      let server = await startServer(['--data-dir', dir, '--save-interval', '1', '--max-samples', '10000000']);
      let call = apiCaller(server.base);
      const made = await call('POST', '/api/sessions', { preset: 'mft_solut-C', sample_every: 5 });
      assert.equal(made.status, 201);
      const id = made.body.id;
      for (let round = 0; round < 4; round++) {
        assert.equal((await call('POST', `/api/sessions/${id}/run`, {})).status, 200);
        const seen = [];
        const start = Date.now();
        const killAt = 1500 + 2500 * random();
        while (Date.now() - start < killAt) {
          const st = (await call('GET', `/api/sessions/${id}`)).body;
          seen.push({ at: Date.now() - start, samples: st.samples });
          await sleep(100);
        }
        const killed = Date.now() - start;
        const t0 = Date.now();
        assert.equal(await killHard(server.proc), 'SIGKILL');
        const owed = Math.max(0, ...seen.filter((s) => s.at <= killed - 2000).map((s) => s.samples));
        server = await startServer(['--data-dir', dir, '--save-interval', '1', '--max-samples', '10000000']);
        call = apiCaller(server.base);
        const back = (await call('GET', `/api/sessions/${id}`)).body;
        assert.ok(back.samples >= owed,
          `round ${round}: killed at ${killed} ms with ${seen.at(-1).samples} samples; ` +
          `restored ${back.samples}, at least ${owed} were 2 s old`);
        // The download, counted as it streams (it may be 100 MB).
        const csv = await fetch(`${server.base}/api/sessions/${id}/occupation?format=csv`);
        let newlines = 0;
        for await (const chunk of csv.body) {
          for (let at = chunk.indexOf(10); at >= 0; at = chunk.indexOf(10, at + 1)) newlines++;
        }
        assert.equal(newlines - 1, back.samples, `round ${round}: the download's rows`);
      }
      assert.equal(await stopServer(server.proc), 0);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  });

test('a garbage data dir is set aside, never deleted, and granserve still starts',
  { timeout: 60000 }, async () => {
    const dir = mkdtempSync(join(tmpdir(), 'granserve-garbage-'));
    try {
      mkdirSync(join(dir, 'sessions'));
      writeFileSync(join(dir, 'sessions', 's1.json'), '{"format": "granserve-session", trunc');
      writeFileSync(join(dir, 'sessions', 's2.json'), JSON.stringify({ format: 'nope' }));
      writeFileSync(join(dir, 'sessions', 's3.json'), '[' .repeat(100000));
      writeFileSync(join(dir, 'sessions', 'notes.json'), '{}');
      writeFileSync(join(dir, 'next-session-number'), 'zebra');
      const server = await startServer(['--data-dir', dir]);
      const call = apiCaller(server.base);
      const list = (await call('GET', '/api/sessions')).body.sessions;
      assert.equal(list.length, 1);  // none restored: the default session
      const files = readdirSync(join(dir, 'sessions')).sort();
      for (const f of ['s1.json', 's2.json', 's3.json', 'notes.json']) {
        assert.ok(files.includes(`${f}.unreadable`), `${f} kept aside: ${files}`);
      }
      assert.equal(await stopServer(server.proc), 0);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
  });

test('a full disk keeps the last good copy and granserve says so with its exit status',
  { timeout: 120000 }, async (t) => {
    const dir = mkdtempSync(join(tmpdir(), 'granserve-full-'));
    const mounted = process.getuid?.() === 0 &&
      spawnSync('mount', ['-t', 'tmpfs', '-o', 'size=2m', 'tmpfs', dir]).status === 0;
    if (!mounted) {
      rmSync(dir, { recursive: true, force: true });
      t.skip('needs root and tmpfs: mount -t tmpfs -o size=2m tmpfs DIR failed or not root');
      return;
    }
    try {
      const server = await startServer(['--data-dir', dir, '--save-interval', '3600',
        '--default-session', 'none']);
      const call = apiCaller(server.base);
      const made = await call('POST', '/api/sessions', { preset: 'snapshot', sample_every: 1 });
      assert.equal(made.status, 201);
      const id = made.body.id;
      const file = join(dir, 'sessions', `${id}.json`);
      const first = readFileSync(file, 'utf8');
      JSON.parse(first);
      // Fill the disk, then grow the series far beyond what is left.
      spawnSync('dd', ['if=/dev/zero', `of=${join(dir, 'filler')}`, 'bs=4k', 'count=100000']);
      // Nothing is confirmed that is not on disk: a create is refused (503)
      // and health says why.
      const refused = await call('POST', '/api/sessions', { preset: 'snapshot' });
      assert.equal(refused.status, 503, JSON.stringify(refused.body));
      assert.match(refused.body.error.message, /--data-dir/);
      const health = await call('GET', '/api/health');
      assert.equal(health.body.status, 'degraded', JSON.stringify(health.body));
      assert.equal((await call('POST', `/api/sessions/${id}/run`, { cycles: 20000 })).status, 200);
      for (let i = 0; i < 600; i++) {
        if ((await call('GET', `/api/sessions/${id}`)).body.state !== 'running') break;
        await sleep(100);
      }
      const code = await stopServer(server.proc);
      assert.equal(code, 1, `exit status on a failed save: ${code}\n${server.stderr()}`);
      assert.match(server.stderr(), /session \S+ not saved to/);
      // The last good copy, whole and parseable; no temporary file left.
      assert.equal(readFileSync(file, 'utf8'), first);
      assert.ok(!existsSync(`${file}.tmp`));
    } finally {
      spawnSync('umount', [dir]);
      rmSync(dir, { recursive: true, force: true });
    }
  });
