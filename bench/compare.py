#!/usr/bin/env python3
"""Runs two builds of quadsim_bench side by side, alternating, and prints the median
time of every benchmark for each and their ratio. On a shared, noisy machine this is
the honest way to compare two versions: both see the same load.

Usage: bench/compare.py OLD_BENCH NEW_BENCH [--rounds N] [--filter REGEX] [--min-time S] [--each]

--each: alternate per benchmark instead of per round of all of them: each benchmark
alone, old and new in turn, N times (short runs, --min-time 0.1 by default). Slower in
all, but the two sides of a pair run seconds apart rather than a whole round apart: on
a machine whose speed shifts from one minute to the next, a round of every benchmark
can give the two binaries different conditions. Prints the median of the per-pair
ratios beside the medians.
"""
import argparse
import json
import re
import statistics
import subprocess
import sys


def run(binary, flt, min_time):
    cmd = [binary, "--benchmark_format=json", f"--benchmark_min_time={min_time}"]
    if flt:
        cmd.append(f"--benchmark_filter={flt}")
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    return {b["name"]: (b["real_time"], b["time_unit"]) for b in json.loads(out)["benchmarks"]}


def names_of(binary, flt):
    cmd = [binary, "--benchmark_list_tests"]
    if flt:
        cmd.append(f"--benchmark_filter={flt}")
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    return [line.strip() for line in out.splitlines() if line.strip()]


def compare_each(args):
    in_new = set(names_of(args.new, args.filter))
    names = [n for n in names_of(args.old, args.filter) if n in in_new]
    min_time = args.min_time if args.min_time is not None else "0.1"
    width = max(len(n) for n in names) if names else 10
    print(f"{'benchmark':<{width}}  {'old':>12}  {'new':>12}  {'new/old':>8}  {'pairs':>8}   "
          f"(medians of {args.rounds} alternating pairs per benchmark; pairs: median of the per-pair ratios)")
    for n in names:
        # Google Benchmark's regex rejects some of Python's escapes ("\-"): escape only
        # the metacharacters.
        exact = "^" + re.sub(r"([.^$|?*+()\[\]{}\\])", r"\\\1", n) + "$"
        old, new, ratios = [], [], []
        unit = ""
        for r in range(args.rounds):
            order = (("old", args.old), ("new", args.new)) if r % 2 == 0 else (("new", args.new), ("old", args.old))
            pair = {}
            for which, binary in order:
                result = run(binary, exact, min_time)
                t, unit = result[n]
                pair[which] = t
            old.append(pair["old"])
            new.append(pair["new"])
            ratios.append(pair["new"] / pair["old"])
        o, w = statistics.median(old), statistics.median(new)
        print(f"{n:<{width}}  {o:>10.4g}{unit:>2}  {w:>10.4g}{unit:>2}  {w / o:>8.3f}  {statistics.median(ratios):>8.3f}",
              flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--filter", default="")
    ap.add_argument("--min-time", default=None, help="seconds per benchmark run (default 0.3; 0.1 with --each)")
    ap.add_argument("--each", action="store_true", help="alternate per benchmark (see above)")
    args = ap.parse_args()
    if args.each:
        compare_each(args)
        return
    if args.min_time is None:
        args.min_time = "0.3"
    times = {"old": {}, "new": {}}
    units = {}
    for r in range(args.rounds):
        for which, binary in (("old", args.old), ("new", args.new)) if r % 2 == 0 else (("new", args.new), ("old", args.old)):
            for name, (t, unit) in run(binary, args.filter, args.min_time).items():
                times[which].setdefault(name, []).append(t)
                units[name] = unit
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    names = [n for n in times["old"] if n in times["new"]]
    width = max(len(n) for n in names) if names else 10
    print(f"{'benchmark':<{width}}  {'old':>12}  {'new':>12}  {'new/old':>8}   (medians of {args.rounds} alternating rounds)")
    for n in names:
        o, w = statistics.median(times["old"][n]), statistics.median(times["new"][n])
        print(f"{n:<{width}}  {o:>10.4g}{units[n]:>2}  {w:>10.4g}{units[n]:>2}  {w / o:>8.3f}")


if __name__ == "__main__":
    main()
