#!/usr/bin/env python3
"""granserve beside the fastest public 2D peer, in alternating rounds.

usage: tests/bench/peer.py --peer /tmp/peer/a.out [--bench build/tests/gran_bench]
                           [--rounds 5] [--sizes 1000,10000,100000,1000000]
                           [--window 4]

The peer is Syrocco/Graphical-EDMD, built by hand from its own Makefile
(docs/performance.md says how). It is a yardstick: never a dependency, never
a source. The system is the one both run: elastic monodisperse disks,
periodic, area fraction 0.3.

- granserve: `BM_EnginePeriodic/N`, its `collisions_per_s`, counted after 2
  collisions per disk.
- The peer: `./a.out -N N --phi 0.3 -x 0 -r 1 -t 1e9 -D 1e9 -o 1e9 -v 4`
  (-x 0 monodisperse, -r 1 elastic; it grows the disks to their radius over
  t = 0-10). It writes nothing while it runs, so its global collision
  counter `ncol` is read from /proc/PID/mem (found by `nm`; this needs the
  right to read the process's memory, which a parent has under Yama's
  default ptrace scope 1). The process runs on. Counting starts once t > 11
  and 2 collisions per disk have passed (the same age as ours), and lasts
  `--window` wall seconds. The rate is per second of the process's CPU
  time (/proc/PID/schedstat), as Google Benchmark's rates are. Its peak
  RSS per disk is read at the end.

Each round runs both codes at every size, one after the other, so that a
change in the machine's load hits both alike; which one goes first turns
from round to round. Prints every round and a
Markdown table of the medians, with each round's ratio's spread.
"""
import argparse
import os
import statistics
import struct
import subprocess
import sys
import time

import ab  # tests/bench/ab.py: one gran_bench run, its benchmarks by name


def ours(bench, n, min_time):
    name = f"BM_EnginePeriodic/{n}"
    b = ab.run(bench, f"{name}$", min_time).get(name)
    if b is None:
        sys.exit(f"peer.py: {bench} has no benchmark {name}")
    return b["collisions_per_s"], b["bytes_per_disk"]


def symbols(binary):
    out = subprocess.run(["nm", binary], check=True, capture_output=True, text=True).stdout
    syms = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            syms[parts[2]] = int(parts[0], 16)
    for name in ("ncol", "t"):
        if name not in syms:
            sys.exit(f"peer.py: {binary} has no symbol '{name}' (is it Graphical-EDMD's a.out?)")
    return syms


def cpu_seconds(pid):
    # The process's time on a CPU, in ns, from the scheduler: the time
    # Google Benchmark divides our counters by is CPU time too.
    with open(f"/proc/{pid}/schedstat") as f:
        return int(f.read().split()[0]) * 1e-9


def peer(binary, syms, n, window, timeout=600.0):
    binary = os.path.abspath(binary)
    p = subprocess.Popen(
        [binary, "-N", str(n), "--phi", "0.3", "-x", "0", "-r", "1", "-t", "1e9", "-D", "1e9",
         "-o", "1e9", "-v", "4"],
        cwd=os.path.dirname(binary), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env=dict(os.environ, OMP_NUM_THREADS="1"))
    try:
        base = None
        start = time.monotonic()
        while base is None:
            if p.poll() is not None or time.monotonic() - start > 10:
                sys.exit(f"peer.py: the peer at N = {n} did not start")
            with open(f"/proc/{p.pid}/maps") as maps:
                for line in maps:
                    if line.rstrip().endswith(binary):  # the first mapping is the image's base
                        base = int(line.split("-")[0], 16)
                        break
            time.sleep(0.01)
        with open(f"/proc/{p.pid}/mem", "rb", buffering=0) as mem:
            def read(name, fmt):
                mem.seek(base + syms[name])
                return struct.unpack(fmt, mem.read(struct.calcsize(fmt)))[0]

            while not (read("t", "d") > 11.0 and read("ncol", "Q") > 2 * n):
                if p.poll() is not None or time.monotonic() - start > timeout:
                    sys.exit(f"peer.py: the peer at N = {n} ended or stalled before counting")
                time.sleep(0.01)
            s0, c0 = cpu_seconds(p.pid), read("ncol", "Q")
            time.sleep(window)
            s1, c1 = cpu_seconds(p.pid), read("ncol", "Q")
        with open(f"/proc/{p.pid}/status") as status:
            hwm = next(int(l.split()[1]) for l in status if l.startswith("VmHWM"))
        return (c1 - c0) / (s1 - s0), hwm * 1024.0 / n
    finally:
        p.kill()
        p.wait()


def fmt_rate(r):
    return f"{r / 1e6:.2f} M"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--peer", required=True, help="the peer's a.out")
    ap.add_argument("--bench", default="build/tests/gran_bench")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--sizes", default="1000,10000,100000,1000000")
    ap.add_argument("--window", type=float, default=4.0, help="the peer's counting, wall seconds")
    ap.add_argument("--min-time", default="2", help="granserve's --benchmark_min_time")
    a = ap.parse_args()
    sizes = [int(s) for s in a.sizes.split(",")]
    syms = symbols(a.peer)
    res = {n: {"ours": [], "peer": [], "ours_b": [], "peer_b": []} for n in sizes}
    for r in range(a.rounds):
        for n in sizes:
            # The order turns from round to round: the code that runs first
            # in a round was measured up to ~5 % slow (ab.py).
            if r % 2 == 0:
                rate, b = ours(a.bench, n, a.min_time)
                prate, pb = peer(a.peer, syms, n, a.window)
            else:
                prate, pb = peer(a.peer, syms, n, a.window)
                rate, b = ours(a.bench, n, a.min_time)
            res[n]["ours"].append(rate)
            res[n]["ours_b"].append(b)
            res[n]["peer"].append(prate)
            res[n]["peer_b"].append(pb)
            print(f"round {r + 1}/{a.rounds} N = {n}: granserve {fmt_rate(rate)}, "
                  f"peer {fmt_rate(prate)}, ratio {rate / prate:.2f}", file=sys.stderr)
    print(f"\nmedians of {a.rounds} alternating rounds; ratio = granserve / peer\n")
    print("| N | granserve collisions/s | peer collisions/s | ratio | rounds' ratios | "
          "granserve B/disk (engine state) | peer B/disk (peak RSS) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for n in sizes:
        o, p = res[n]["ours"], res[n]["peer"]
        ratios = sorted(x / y for x, y in zip(o, p))
        size = f"1e{len(str(n)) - 1}" if str(n).strip("0") == "1" else str(n)
        print(f"| {size} | {fmt_rate(statistics.median(o))} | {fmt_rate(statistics.median(p))} | "
              f"{statistics.median(o) / statistics.median(p):.2f} | "
              f"{ratios[0]:.2f} to {ratios[-1]:.2f} | {statistics.median(res[n]['ours_b']):.0f} | "
              f"{statistics.median(res[n]['peer_b']):.0f} |")


if __name__ == "__main__":
    main()
