// Idle and slow connections against /api/health (a benchmark, not a test:
// it reports, it never fails on a figure). Starts the built granserve,
// measures REQUESTS sequential health answers alone, then with IDLE
// connections open: half of them send nothing, half trickle a request head
// one byte every 500 ms. Reports p50, p99 and max latency of each.
//
//   node tests/bench/idle.mjs [IDLE=1000] [REQUESTS=300]
//
// Environment as tests/browser/harness.mjs (GRANSERVE, GRAN_SOURCE_DIR).
import net from 'node:net';

import { startServer, stopServer } from '../browser/harness.mjs';

const idle = Number(process.argv[2] ?? 1000);
const requests = Number(process.argv[3] ?? 300);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function healthLatencies(base, n) {
  const out = [];
  for (let k = 0; k < n; k++) {
    const t0 = performance.now();
    const res = await fetch(`${base}/api/health`);
    await res.arrayBuffer();
    if (res.status !== 200) throw new Error(`health answered ${res.status}`);
    out.push(performance.now() - t0);
  }
  out.sort((a, b) => a - b);
  const at = (q) => out[Math.min(out.length - 1, Math.floor(q * out.length))];
  return { p50: at(0.5), p99: at(0.99), max: out.at(-1) };
}

const show = (r) => `p50 ${r.p50.toFixed(2)} ms, p99 ${r.p99.toFixed(2)} ms, max ${r.max.toFixed(2)} ms`;

const server = await startServer(['--threads', '32']);
const port = Number(new URL(server.base).port);
console.log(`health alone (${requests} requests): ${show(await healthLatencies(server.base, requests))}`);

const sockets = [];
for (let k = 0; k < idle; k++) {
  const s = net.connect(port, '127.0.0.1');
  s.on('error', () => {});
  sockets.push(s);
}
await sleep(500);
const head = `GET /api/health HTTP/1.1\r\nX-Slow: ${'a'.repeat(400)}`;
let i = 0;
const trickle = setInterval(() => {
  for (let k = 0; k < sockets.length; k += 2) {
    if (!sockets[k].destroyed) sockets[k].write(head[i % head.length]);
  }
  i++;
}, 500);
const loaded = await healthLatencies(server.base, requests);
console.log(`health with ${idle} connections open (${idle / 2} idle, ${idle / 2} trickling a byte every 500 ms): ${show(loaded)}`);
clearInterval(trickle);
for (const s of sockets) s.destroy();
await stopServer(server.proc);
