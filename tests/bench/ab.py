#!/usr/bin/env python3
"""Alternating A/B rounds of gran_bench binaries; medians per benchmark.

usage: tests/bench/ab.py --filter REGEX [--rounds 3] [--min-time 1]
                         [--counter cycles_per_s ...] NAME=BINARY ...

Each round runs every binary once, in turn, so that a change in the
machine's load hits all of them alike, and the order rotates from round to
round: the binary that runs first in a round was measured up to ~5 % slow
(docs/performance.md). Use an even number of rounds for two binaries. Prints, per
benchmark and counter, the median over the rounds for each binary and the
ratio of each to the first.
"""
import argparse
import json
import statistics
import subprocess
import sys


def run(binary, flt, min_time):
    out = subprocess.run(
        [binary, f"--benchmark_filter={flt}", f"--benchmark_min_time={min_time}",
         "--benchmark_format=json"],
        check=True, capture_output=True, text=True).stdout
    return {b["name"]: b for b in json.loads(out)["benchmarks"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--filter", required=True)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--min-time", default="1")
    ap.add_argument("--counter", action="append")
    ap.add_argument("binaries", nargs="+", help="NAME=PATH")
    a = ap.parse_args()
    counters = a.counter or ["cycles_per_s", "collisions_per_s", "events_per_s"]
    bins = [b.split("=", 1) for b in a.binaries]
    results = {name: [] for name, _ in bins}
    for r in range(a.rounds):
        k = r % len(bins)
        for name, path in bins[k:] + bins[:k]:
            results[name].append(run(path, a.filter, a.min_time))
            print(f"round {r + 1}/{a.rounds}: {name} done", file=sys.stderr)
    names = list(results[bins[0][0]][0].keys())
    for c in counters:
        print(f"\n{c} (median of {a.rounds}; ratio to {bins[0][0]})")
        print("| benchmark | " + " | ".join(n for n, _ in bins) + " |")
        print("| --- |" + " --- |" * len(bins))
        for bench in names:
            meds = []
            for name, _ in bins:
                vals = [rd[bench][c] for rd in results[name] if bench in rd and c in rd[bench]]
                meds.append(statistics.median(vals) if vals else float("nan"))
            cells = []
            for k, m in enumerate(meds):
                if m < 100:
                    s = f"{m:.3g}"  # ratios such as events per collision
                elif m < 1e4:
                    s = f"{m:.0f}"
                elif m < 1e6:
                    s = f"{m / 1e3:.1f} k"
                else:
                    s = f"{m / 1e6:.2f} M"
                if k > 0 and meds[0] > 0:
                    s += f" ({m / meds[0]:.2f}x)"
                cells.append(s)
            print(f"| {bench} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
