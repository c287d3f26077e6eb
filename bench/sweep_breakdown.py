#!/usr/bin/env python3
"""Where a sweep's CPU time goes: the paper-scenario sweep of bench/sweep_throughput.py (rk45,
rtol 1e-6, summary only) on one thread under callgrind, its instructions split by what
spends them (inclusive costs of the functions named below):

  RHS            ClosedLoop's right-hand sides, the evaluations the integrator asks for
  integrator     the rk45 stepper and session around them (advance_to without RHS and recording)
  recording      the output samples (Recorder: diagnostics and rows, the peaks outside the window)
  metrics        summarize_run (the metric registry: tracking, chattering, the spectra)
  row, pool      compute_row without the run and its summary (expansion, row by name), the pool
  writer         the writer loop (rows to the partial file, flushes) and the final file
  start-up       the rest: the process, the key table, the specification, HDF5

and the RHS's share gives the target's ratio: CPU per run / the RHS evaluations' cost
(docs/performance.md §16). Instructions, not seconds: callgrind counts the same on a loaded
machine, which is what a breakdown on a shared machine needs; the ratio of the sweep's
CPU time to its RHS evaluations' measured cost is bench/sweep_throughput.py's and
quadsim_bench's.

Usage: sweep_breakdown.py [--bin build/bin] [--runs 60]
"""
import argparse
import pathlib
import re
import subprocess
import sys
import tempfile

SPECIFICATION_TEMPLATE = """[integrator]
name = "rk45"
rtol = 1e-6
[sweep]
samples = {runs}
"""

# (component, a regular expression of the function whose inclusive cost it is)
PARTS = [
    ("RHS", r"quadsim::ClosedLoop::rhs\(double"),
    ("advance", r"quadsim::IntegratorSession::advance_to\(double\)"),
    ("recording", r"Recorder::record_with<"),
    ("metrics", r"quadsim::summarize_run"),
    ("compute_row", r"quadsim::ensemble::compute_row\("),
    ("simulate", r"quadsim::simulate\(quadsim::Scenario const&"),
    ("run_sweep", r"quadsim::ensemble::run_sweep\("),
    ("finalize", r"\(anonymous namespace\)::finalize\("),
    ("pool", r"quadsim::ensemble::WorkerPool::WorkerPool\(int"),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--runs", type=int, default=60)
    args = ap.parse_args()
    sweep = pathlib.Path(args.bin) / "sweep"
    with tempfile.TemporaryDirectory() as tmp:
        spec = pathlib.Path(tmp) / "paper.toml"
        spec.write_text(SPECIFICATION_TEMPLATE.format(runs=args.runs))
        out, profile = pathlib.Path(tmp) / "out.h5", pathlib.Path(tmp) / "callgrind.out"
        p = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={profile}", str(sweep), str(spec),
                            "--out", str(out), "--threads", "1", "-q"], capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"sweep_breakdown: the sweep under callgrind failed:\n{p.stderr[-2000:]}")
        text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(profile)],
                              capture_output=True, text=True, check=True).stdout
    total = None
    cost = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([\s\d.]+%\)\s+(.*)", line)
        if not m:
            continue
        n, name = int(m.group(1).replace(",", "")), m.group(2)
        if "PROGRAM TOTALS" in name:
            total = n
            continue
        for part, pattern in PARTS:
            if part not in cost and re.search(pattern, name):
                cost[part] = n
    missing = [p for p, _ in PARTS if p not in cost and p not in ("finalize", "pool")]
    if total is None or missing:
        sys.exit(f"sweep_breakdown: not found in the profile: {missing or 'the totals'}")
    runs = args.runs
    rhs, advance, recording = cost["RHS"], cost["advance"], cost["recording"]
    metrics, row, simulate = cost["metrics"], cost["compute_row"], cost["simulate"]
    # The workers' threads run compute_row; the main thread runs run_sweep: the writer
    # loop, the flushes, the final file (callgrind's inclusive costs are per thread).
    parts = [
        ("RHS evaluations", rhs),
        ("integrator (stepper, session)", advance - rhs - recording),
        ("recording (output samples)", recording),
        ("run set-up (validate, ClosedLoop)", simulate - advance),
        ("metrics (summarize_run)", metrics),
        ("row (expansion, by name)", row - simulate - metrics),
        ("writer loop, final file", cost["run_sweep"]),
        ("start-up and the rest", total - cost["run_sweep"] - row),
    ]
    print(f"sweep of {runs} paper-scenario runs (rk45, rtol 1e-6), one thread, under callgrind: "
          f"{total / runs / 1e6:.2f} M instructions per run")
    for name, n in parts:
        print(f"  {name:34} {n / runs / 1e6:7.2f} M per run  {100.0 * n / total:5.1f} %")
    print(f"  all / RHS evaluations: {total / rhs:.3f} (in instructions)")


if __name__ == "__main__":
    main()
