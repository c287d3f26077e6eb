#!/usr/bin/env python3
"""Throughput of `sweep` on the paper scenario (rk45, rtol 1e-6, summary only).

Runs the same sweep of identical paper-scenario runs with 1 thread, 2 threads, and 1 and
2 MPI ranks of 1 thread each, alternately, several times, and prints for each the median
runs per second (wall clock), the CPU time per run (user + system of the sweep and its
children), and the share of the elapsed time the workers spent in runs (what the writer
and the pool cost is the rest). Alternating spreads the load of a shared machine over
all of them. On a machine whose other users take most of the cores, the wall-clock rates
measure the share the scheduler grants, not the sweep; the CPU time per run does not
depend on it, and a pool that scales keeps it constant from 1 to 2 workers.

Each repeat also times the right-hand sides of one paper run (quadsim_bench's
BM_PaperRunRhsEvaluations: the 25,094 (t, x) the integrator evaluates, evaluated again
in turn), with the sweeps, so that the CPU time per run is set against its RHS
evaluations' cost measured under the same load, repeat by repeat (the median of the
per-repeat ratios is printed, for 1 thread and for 2). Where the rest goes:
bench/sweep_breakdown.py.

Usage: sweep_throughput.py [--bin build/bin] [--runs 300] [--repeats 5] [--no-mpi]
"""
import json
import argparse
import os
import pathlib
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile

import h5py
import numpy as np

PAPER_SWEEP = """[integrator]
name = "rk45"
rtol = 1e-6
[sweep]
samples = {runs}
"""


def cpu_of_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def one(cmd, runs):
    before = cpu_of_children()
    out = subprocess.run(cmd, capture_output=True, text=True)
    cpu = cpu_of_children() - before
    if out.returncode != 0:
        sys.exit(f"sweep_throughput: {' '.join(cmd)} failed:\n{out.stdout}{out.stderr}")
    rate = float(re.search(r"([0-9.]+) runs/s on", out.stdout).group(1))
    share = float(re.search(r"the runs' own time: [0-9.]+ s, ([0-9.]+) %", out.stdout).group(1))
    return rate, share, cpu / runs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--runs", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-mpi", action="store_true")
    args = ap.parse_args()
    sweep = str(pathlib.Path(args.bin) / "sweep")
    mpirun = shutil.which("mpirun")
    with tempfile.TemporaryDirectory() as tmp:
        spec = pathlib.Path(tmp) / "paper.toml"
        spec.write_text(PAPER_SWEEP.format(runs=args.runs))
        out = str(pathlib.Path(tmp) / "out.h5")
        modes = {
            "1 thread": [sweep, str(spec), "--out", out, "--overwrite", "--threads", "1"],
            "2 threads": [sweep, str(spec), "--out", out, "--overwrite", "--threads", "2"],
        }
        if mpirun and not args.no_mpi:
            extra = ["--oversubscribe"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])
            for n in (1, 2):
                modes[f"{n} MPI rank{'s' if n > 1 else ''}"] = [mpirun, *extra, "-np", str(n), sweep, str(spec), "--out",
                                                               out, "--overwrite", "--threads", "1"]
        results = {m: [] for m in modes}
        rhs_ns = []
        bench = pathlib.Path(args.bin) / "quadsim_bench"
        for r in range(args.repeats):
            for m, cmd in modes.items():
                results[m].append(one(cmd, args.runs))
                print(f"repeat {r + 1}: {m}: {results[m][-1][0]:.1f} runs/s", file=sys.stderr)
            if bench.exists():
                b = subprocess.run([str(bench), "--benchmark_filter=BM_PaperRunRhsEvaluations$",
                                    "--benchmark_min_time=0.5", "--benchmark_format=json"],
                                   capture_output=True, text=True, check=True)
                run_rhs = json.loads(b.stdout)["benchmarks"][0]
                rhs_ns.append(run_rhs["cpu_time"] * 1e6 / run_rhs["rhs_evals"])  # ms per run -> ns per evaluation
        with h5py.File(out, "r") as f:
            rhs_evals = float(np.median(f["sweep/rhs_evals"][()]))
    med = {m: statistics.median(v[0] for v in vals) for m, vals in results.items()}
    print(f"sweep of {args.runs} paper-scenario runs (rk45, rtol 1e-6), medians of {args.repeats}:")
    for m, vals in results.items():
        share = statistics.median(v[1] for v in vals)
        cpu = statistics.median(v[2] for v in vals)
        print(f"  {m:12} {med[m]:7.1f} runs/s   {cpu * 1e3:6.2f} ms CPU per run   "
              f"runs' own time {share:5.1f} % of workers x elapsed")
    cpu = {m: statistics.median(v[2] for v in vals) for m, vals in results.items()}
    print(f"  2 threads / 1 thread: {med['2 threads'] / med['1 thread']:.2f}x wall clock; "
          f"CPU per run {cpu['2 threads'] / cpu['1 thread']:.3f}x")
    if "2 MPI ranks" in med:
        print(f"  2 MPI ranks / 1 MPI rank: {med['2 MPI ranks'] / med['1 MPI rank']:.2f}x wall clock; "
              f"CPU per run {cpu['2 MPI ranks'] / cpu['1 MPI rank']:.3f}x")
    if rhs_ns:
        ns = statistics.median(rhs_ns)
        rhs_ms = rhs_evals * ns * 1e-6
        print(f"  a run's RHS evaluations: {rhs_evals:.0f} at {ns:.1f} ns (median of {len(rhs_ns)}): {rhs_ms:.2f} ms")
        # The ratio repeat by repeat (the sweeps and the RHS benchmark of one repeat see the
        # same machine), then the median of those ratios: a drift of the machine's speed
        # between repeats does not enter it.
        for m in ("1 thread", "2 threads"):
            ratios = [v[2] * 1e3 / (rhs_evals * r * 1e-6) for v, r in zip(results[m], rhs_ns)]
            print(f"  CPU per run ({m}) / its RHS evaluations' cost: {statistics.median(ratios):.3f} "
                  f"(median of {len(ratios)} repeats; {min(ratios):.3f} .. {max(ratios):.3f})")
    load = os.getloadavg()[0]
    print(f"  load average at the end: {load:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
