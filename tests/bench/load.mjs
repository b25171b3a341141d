// Load benchmark of granserve (a benchmark, not a test: it reports, it
// never fails on a figure). Starts the built granserve, measures a running
// session's cycles/s alone, then runs CLIENTS concurrent clients for SECONDS
// mixing event streams, snapshots, status reads, occupation pages and live
// PATCHes, and reports per route p50/p99 latency and errors, the server's
// peak RSS, and the session's cycles/s under the load.
//
//   node tests/bench/load.mjs [CLIENTS=50] [SECONDS=60]
//
// Environment as tests/browser/harness.mjs (GRANSERVE, GRAN_SOURCE_DIR).
import { readFileSync } from 'node:fs';

import { apiCaller, startServer, stopServer } from '../browser/harness.mjs';

const clients = Number(process.argv[2] ?? 50);
const seconds = Number(process.argv[3] ?? 60);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function peakRssMiB(pid) {
  const m = readFileSync(`/proc/${pid}/status`, 'utf8').match(/VmHWM:\s+(\d+) kB/);
  return m ? Number(m[1]) / 1024 : NaN;
}

async function cyclesPerSecond(call, id, ms) {
  const a = (await call('GET', `/api/sessions/${id}`)).body.cycle;
  const t0 = Date.now();
  await sleep(ms);
  const b = (await call('GET', `/api/sessions/${id}`)).body.cycle;
  return (b - a) / ((Date.now() - t0) / 1000);
}

const server = await startServer(['--threads', '32', '--default-session', 'none']);
const call = apiCaller(server.base);
const ids = [];
for (const preset of ['panels4-C', 'snapshot']) {
  ids.push((await call('POST', '/api/sessions', { preset })).body.id);
}
for (const id of ids) await call('POST', `/api/sessions/${id}/run`, {});
await sleep(2000);
const alone = await cyclesPerSecond(call, ids[0], 10000);

const stats = new Map();  // route -> {ms: [], errors}
function record(route, ms, ok) {
  if (!stats.has(route)) stats.set(route, { ms: [], errors: 0 });
  const s = stats.get(route);
  s.ms.push(ms);
  if (!ok) s.errors += 1;
}
async function timed(route, fn) {
  const t0 = performance.now();
  let ok = false;
  try {
    ok = await fn();
  } catch {
    ok = false;
  }
  record(route, performance.now() - t0, ok);
}

const deadline = Date.now() + seconds * 1000;
const streams = Math.max(1, Math.floor(clients / 10));
async function streamer(k) {
  const id = ids[k % ids.length];
  while (Date.now() < deadline) {
    const ctrl = new AbortController();
    const t0 = performance.now();
    try {
      const res = await fetch(`${server.base}/api/sessions/${id}/stream?since=0`, { signal: ctrl.signal });
      record('GET stream (first bytes)', performance.now() - t0, res.ok);
      const reader = res.body.getReader();
      const until = Math.min(deadline, Date.now() + 5000);
      while (Date.now() < until) {
        const { done } = await reader.read();
        if (done) break;
      }
      ctrl.abort();
    } catch {
      record('GET stream (first bytes)', performance.now() - t0, false);
    }
  }
}
async function worker(k) {
  const id = ids[k % ids.length];
  let since = 0;
  while (Date.now() < deadline) {
    const r = Math.random();
    if (r < 0.4) {
      await timed('GET session', async () => (await call('GET', `/api/sessions/${id}`)).status === 200);
    } else if (r < 0.6) {
      await timed('GET snapshot.png', async () => {
        const res = await fetch(`${server.base}/api/sessions/${id}/snapshot.png?width=640&height=480`);
        await res.arrayBuffer();
        return res.ok;
      });
    } else if (r < 0.85) {
      await timed('GET occupation', async () => {
        const res = await call('GET', `/api/sessions/${id}/occupation?since=${since}&limit=500`);
        since = res.body?.next ?? since;
        return res.status === 200;
      });
    } else if (r < 0.95) {
      await timed('PATCH config', async () => (await call('PATCH', `/api/sessions/${id}/config`,
        { drive: { frequency: 45 + 5 * Math.random() } })).status === 200);
    } else {
      await timed('GET health', async () => (await call('GET', '/api/health')).status === 200);
    }
  }
}
const loaded = cyclesPerSecond(call, ids[0], (seconds - 5) * 1000);
await Promise.all([
  ...Array.from({ length: streams }, (_, k) => streamer(k)),
  ...Array.from({ length: clients - streams }, (_, k) => worker(k)),
]);
const under = await loaded;
const rss = peakRssMiB(server.proc.pid);
const code = await stopServer(server.proc);

const pct = (a, p) => {
  const s = [...a].sort((x, y) => x - y);
  return s.length ? s[Math.min(s.length - 1, Math.floor(p * s.length))] : NaN;
};
console.log(`granserve load: ${clients} clients (${streams} streaming) for ${seconds} s, ` +
  `2 running sessions, --threads 32`);
console.log('| route | requests | p50 ms | p99 ms | errors |');
console.log('| --- | --- | --- | --- | --- |');
for (const [route, s] of [...stats.entries()].sort()) {
  console.log(`| ${route} | ${s.ms.length} | ${pct(s.ms, 0.5).toFixed(1)} | ${pct(s.ms, 0.99).toFixed(1)} | ${s.errors} |`);
}
console.log(`peak RSS ${rss.toFixed(0)} MiB; panels4-C ${alone.toFixed(0)} cycles/s alone, ` +
  `${under.toFixed(0)} cycles/s under load; exit status ${code}`);
