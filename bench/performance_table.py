#!/usr/bin/python3
"""Measures the performance targets of the engine side by side and prints them as a
Markdown table (docs/performance.md §17).

Usage:
    /usr/bin/python3 bench/performance_table.py [--bin build/bin] [--rounds 9] [--quick]
                                                [--process-runs 5] [--peer] [--json FILE]

Builds nothing: it runs the binaries of an existing build (`build/bin` by default).
Every round runs, in an order reversed from round to round, so that all of them see
the same machine load:
  quadsim_bench              RHS per reaching law and actuator, the paper scenario per
                             integrator, event mode against tanh eps = 1e-3, the analytic
                             Jacobian on the stiff dc_motor case, the run with and without
                             its HDF5 file, and with the same file written by bare HDF5
                             calls (BM_PaperScenarioOutput)
  quadsim_bench_handwritten  the same closed loop written by hand (bench/handwritten/)
  simulate                   whole processes, `simulate --set integrator.name=NAME --out
                             f.h5` for each integrator, --process-runs times each, wall
                             and CPU time and peak RSS from the child's rusage; and the
                             rk45 run at t_final = 20 s and 2000 s for the peak RSS
  (--peer)                   bench/peer/quadsim_scipy.py as a whole process
Figures are medians over the rounds (benchmarks: Google Benchmark's mean time of one
round; processes: every run). A ratio to the hand-written loop is the median of the
per-round ratios, both sides measured in the same round. Each speed limit was set as a
ratio to the hand-written loop's time on this machine (TARGET_BASIS); the last column
judges the measured ratio against that ratio, which does not depend on how fast the
machine is at the moment. The load average before and after is printed with the table:
the machine may be shared.
--quick: 3 rounds, shorter benchmark times, 2 process runs: a check that everything
runs, not a measurement.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
INTEGRATORS = ("rk45", "rk4", "cvode_bdf", "cvode_adams")
HAND_INTEGRATORS = ("rk45", "rk4", "cvode_bdf")  # what bench/handwritten/ implements
RHS_NAME = "BM_ClosedLoopRhs/reaching_law:{}/actuator:{}"
# The hand-written loop's times on this machine when the targets were set (s): each limit
# is a ratio to one of them, which the table also gives, since the machine's speed varies
# with its load and the hand-written loop is measured in the same rounds.
TARGET_BASIS = {"rhs": 127e-9, "rk45": 5.4e-3, "rk4": 16.3e-3, "cvode_bdf": 34.8e-3}
REACHING_LAWS = ("nominal", "adaptive", "adaptive_offset", "adaptive_integral", "super_twisting")
ACTUATORS = ("ideal", "saturated", "dc_motor")
ENGINE_FILTER = ("^BM_ClosedLoopRhs/|^BM_ClosedLoopRhsAlongRun$|^BM_PaperScenario/|^BM_PaperScenarioOutput/|^BM_PaperSwitching/"
                 "|^BM_CvodeBdfJacobian/stiff_dc_motor")
UNIT = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def fail(message):
    raise SystemExit(f"performance_table: {message}")


def run_benchmarks(binary, flt, min_time):
    """{name: (real s, cpu s, counters)} of one Google Benchmark run."""
    cmd = [str(binary), "--benchmark_format=json", f"--benchmark_min_time={min_time}"]
    if flt:
        cmd.append(f"--benchmark_filter={flt}")
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"{binary} exited with {p.returncode}: {p.stderr.strip()[-500:]}")
    out = {}
    for b in json.loads(p.stdout)["benchmarks"]:
        if b.get("error_occurred"):
            fail(f"{b['name']}: {b.get('error_message', 'error')}")
        scale = UNIT[b["time_unit"]]
        counters = {k: v for k, v in b.items() if k in ("rhs_evals", "steps", "events", "jacobian_evals")}
        out[b["name"]] = (b["real_time"] * scale, b["cpu_time"] * scale, counters)
    return out


def run_process(cmd):
    """(wall s, CPU s, peak RSS bytes) of one child process, from its own rusage."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    err = p.stderr.read().decode(errors="replace")
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        fail(f"{' '.join(map(str, cmd))} exited with {p.returncode}: {err.strip()[-500:]}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss * 1024


def simulate_cmd(simulate, integrator, out, t_final=None):
    cmd = [str(simulate), "--set", f"integrator.name={integrator}"]
    if t_final is not None:
        cmd += ["--set", f"scenario.t_final={t_final!r}"]
    return cmd + ["--out", str(out), "--overwrite", "-q"]


def med(values):
    return statistics.median(values) if values else float("nan")


def fmt_t(s):
    if s != s:
        return "n/a"
    if s < 1e-6:
        return f"{s * 1e9:.0f} ns"
    if s < 1e-3:
        return f"{s * 1e6:.2f} us"
    if s < 1.0:
        return f"{s * 1e3:.1f} ms"
    return f"{s:.2f} s"


def measure(args, tmp):
    engine, hand, simulate = (args.bin / n for n in ("quadsim_bench", "quadsim_bench_handwritten", "simulate"))
    for b in (engine, hand, simulate):
        if not b.exists():
            fail(f"{b} not found: build first (cmake --build build), or give --bin")
    peer = HERE / "peer" / "quadsim_scipy.py"
    data = {"engine": {}, "hand": {}, "process": {}, "rss": {}, "counters": {}}

    def add(where, name, value):
        data[where].setdefault(name, []).append(value)

    def bench_engine():
        for name, (real, cpu, counters) in run_benchmarks(engine, ENGINE_FILTER, args.min_time).items():
            add("engine", name, (real, cpu))
            data["counters"][("engine", name)] = counters

    def bench_hand():
        for name, (real, cpu, counters) in run_benchmarks(hand, "", args.min_time).items():
            add("hand", name, (real, cpu))
            data["counters"][("hand", name)] = counters

    def processes():
        out = tmp / "f.h5"
        for _ in range(args.process_runs):
            for integrator in INTEGRATORS:
                # `--out f.h5` as a user runs it, to a new file: replacing the previous one
                # would add the file system's cost of deleting it to the process.
                out.unlink(missing_ok=True)
                add("process", integrator, run_process(simulate_cmd(simulate, integrator, out)))
        if args.peer:
            add("process", "scipy", run_process([args.python, str(peer), "--out", str(tmp / "peer.npz"), "-q"]))

    def memory():
        for t_final in (20.0, 2000.0):
            add("rss", t_final, run_process(simulate_cmd(simulate, "rk45", tmp / "m.h5", t_final))[2])

    steps = [bench_engine, bench_hand, processes, memory]
    for r in range(args.rounds):
        for step in steps if r % 2 == 0 else reversed(steps):
            if step is memory and r >= args.memory_rounds:
                continue
            step()
        print(f"round {r + 1}/{args.rounds} done (load average {os.getloadavg()[0]:.2f})", file=sys.stderr)
    return data


CLOCK = {"cpu": 1, "wall": 0}  # index into the (wall, CPU[, RSS]) tuples


def per_round_ratio(num, den, k):
    return med([a[k] / b[k] for a, b in zip(num, den)])


def per_round_ratio_of_costs(d, with_a, with_b, without, k):
    """Median over the rounds of (a - without) / (b - without): what a adds against what b adds."""
    return med([(a[k] - w[k]) / (b[k] - w[k]) for a, b, w in zip(d[with_a], d[with_b], d[without])
                if b[k] > w[k]])


def report(args, data, load_before, load_after):
    e, h = data["engine"], data["hand"]
    k = CLOCK[args.clock]
    other = 1 - k
    # the clock the targets are judged on, and the other one for the record
    judged = lambda d, n: med([x[k] for x in d.get(n, [])])  # noqa: E731
    alt = lambda d, n: med([x[other] for x in d.get(n, [])])  # noqa: E731
    ratio = lambda num, den: per_round_ratio(num, den, k)  # noqa: E731
    both = lambda d, n: f"{fmt_t(judged(d, n))} ({other_name} {fmt_t(alt(d, n))})"  # noqa: E731
    other_name = "wall" if args.clock == "cpu" else "CPU"
    evals = lambda who, n: data["counters"].get((who, n), {}).get("rhs_evals", float("nan"))  # noqa: E731
    rows = []

    def row(target, limit, measured, ratio_text, met, allowed=None, ratio_value=None):
        by_ratio = "-" if allowed is None else (f"{allowed:.2f}x: " + ("yes" if ratio_value <= allowed else "**no**"))
        rows.append((target, limit, measured, ratio_text, "yes" if met else "**no**", by_ratio))

    rhs = RHS_NAME.format(0, 0)
    e_rhs, h_rhs = judged(e, rhs), judged(h, rhs)
    r = ratio(e[rhs], h[rhs])
    row("one closed-loop RHS (nominal, tanh, ideal)", "<= 140 ns", both(e, rhs), f"{r:.2f}x ({fmt_t(h_rhs)})",
        e_rhs <= 140e-9, 140e-9 / TARGET_BASIS["rhs"], r)
    limits = {"rk45": ("rk45 rtol 1e-6", 6.5e-3), "rk4": ("rk4 h 1e-3", 18.5e-3),
              "cvode_bdf": ("cvode_bdf rtol 1e-6", 37e-3)}
    for integrator, (label, limit) in limits.items():
        n = f"BM_PaperScenario/{integrator}"
        t, r = judged(e, n), ratio(e[n], h[n])
        row(f"paper scenario in-process, {label} ({evals('engine', n) / 1e3:.1f}k RHS; hand-written "
            f"{evals('hand', n) / 1e3:.1f}k)", f"<= {fmt_t(limit)}", both(e, n),
            f"{r:.2f}x ({fmt_t(judged(h, n))})", t <= limit, limit / TARGET_BASIS[integrator], r)
    for integrator in INTEGRATORS:
        ev, th = f"BM_PaperSwitching/event_{integrator}", f"BM_PaperSwitching/tanh1e-3_{integrator}"
        if ev in e and th in e:
            r = ratio(e[ev], e[th])
            row(f"event mode / tanh eps 1e-3, {integrator} ({fmt_t(judged(e, ev))} / {fmt_t(judged(e, th))})",
                "<= 2x", f"{r:.2f}x", "-", r <= 2.0)
    dq, an = ("BM_CvodeBdfJacobian/stiff_dc_motor_difference_quotient", "BM_CvodeBdfJacobian/stiff_dc_motor_analytic")
    if dq in e and an in e:
        r = ratio(e[dq], e[an])
        row(f"analytic Jacobian, stiff dc_motor (k_m 5000, rtol 1e-8): difference quotients / analytic "
            f"({fmt_t(judged(e, dq))} / {fmt_t(judged(e, an))})", "> 1 (analytic faster)", f"{r:.3f}x", "-", r > 1.0)
    proc = data["process"]
    rk45_proc = med([x[k] for x in proc.get("rk45", [])])
    row("whole process `simulate --set integrator.name=rk45 --out f.h5`", "<= 30 ms",
        f"{fmt_t(rk45_proc)} ({other_name} {fmt_t(med([x[other] for x in proc.get('rk45', [])]))})", "-",
        rk45_proc <= 30e-3)
    if "scipy" in proc:
        r = med([x[k] for x in proc["scipy"]]) / rk45_proc
        row(f"scipy whole process / simulate rk45 whole process ({fmt_t(med([x[k] for x in proc['scipy']]))})",
            ">= 35x", f"{r:.1f}x", "-", r >= 35.0)
    rss = data["rss"]
    if rss.get(20.0) and rss.get(2000.0):
        r20, r2000 = med(rss[20.0]), med(rss[2000.0])
        row(f"peak RSS, simulate rk45, t_final 2000 s / 20 s ({r2000 / 2**20:.1f} MiB / {r20 / 2**20:.1f} MiB)",
            "<= 1.5x", f"{r2000 / r20:.2f}x", "-", r2000 / r20 <= 1.5)
    out_hdf5, out_none = "BM_PaperScenarioOutput/hdf5", "BM_PaperScenarioOutput/discarded"
    plain = "BM_PaperScenario/rk45"
    out_bare = "BM_PaperScenarioOutput/bare_hdf5"
    write_share = ratio(e[out_hdf5], e[plain]) - 1.0

    def write_row(label, with_file, with_bare, without):
        share = ratio(e[with_file], e[without]) - 1.0
        if with_bare in e:
            # the floor of the layout: the same file with bare HDF5 calls (bench/bare_hdf5/)
            bare_share = ratio(e[with_bare], e[without]) - 1.0
            floor_text = f"bare HDF5 calls, the same file: {bare_share * 100:+.1f} % ({fmt_t(judged(e, with_bare))})"
            floor_met = "+10 % with bare calls: " + ("yes" if bare_share <= 0.10 else "**no**")
        else:
            floor_text = floor_met = "-"
        rows.append((f"writing the results, {label} ({fmt_t(judged(e, with_file))} with the HDF5 file, "
                     f"{fmt_t(judged(e, without))} without)", "<= +10 %", f"{share * 100:+.1f} %", floor_text,
                     "yes" if share <= 0.10 else "**no**", floor_met))

    write_row("rk45 paper run", out_hdf5, out_bare, plain)
    if "BM_PaperScenarioOutput/hdf5_cvode_bdf" in e:
        write_row("paper run at its defaults, cvode_bdf", "BM_PaperScenarioOutput/hdf5_cvode_bdf",
                  "BM_PaperScenarioOutput/bare_hdf5_cvode_bdf", "BM_PaperScenario/cvode_bdf")

    print(f"{'CPU' if args.clock == 'cpu' else 'Wall-clock'} times (the other clock in brackets), medians of "
          f"{args.rounds} alternating rounds; load average {load_before[0]:.2f} "
          f"(5 min {load_before[1]:.2f}) before, {load_after[0]:.2f} ({load_after[1]:.2f}) after, "
          f"{os.cpu_count()} cores.\n")
    print("| target | limit | measured (median) | engine / hand-written (hand-written) | met? "
          "| limit as a ratio to the hand-written loop: met? |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")

    along = "BM_ClosedLoopRhsAlongRun"
    e_along, h_along = judged(e, along), judged(h, along)
    print(f"\nIntegrator overhead, (run time - RHS evaluations x RHS time) / run time, paper scenario, with the "
          f"mean RHS time along the run ({along}: engine {fmt_t(e_along)}, hand-written {fmt_t(h_along)}, "
          f"{ratio(e[along], h[along]):.2f}x):\n")
    print("| integrator | engine: run, RHS evals, overhead | hand-written: run, RHS evals, overhead |")
    print("|---|---|---|")
    for integrator in INTEGRATORS:
        n = f"BM_PaperScenario/{integrator}"
        cells = []
        for who, d, t_rhs in (("engine", e, e_along), ("hand", h, h_along)):
            if n not in d:
                cells.append("-")
                continue
            t, count = judged(d, n), evals(who, n)
            cells.append(f"{fmt_t(t)}, {count / 1e3:.1f}k, {(t - count * t_rhs) / t * 100:.0f} %")
        print(f"| {integrator} | " + " | ".join(cells) + " |")

    print("\nRHS per reaching law and actuator (engine, tanh eps 0.01):\n")
    print("| reaching law | " + " | ".join(ACTUATORS) + " |")
    print("|---|" + "---|" * len(ACTUATORS))
    for i, law in enumerate(REACHING_LAWS):
        print(f"| {law} | " + " | ".join(fmt_t(judged(e, RHS_NAME.format(i, j))) for j in range(len(ACTUATORS))) + " |")

    print("\nWhole processes, `simulate --set integrator.name=NAME --out f.h5` (wall; CPU; peak RSS):\n")
    print("| integrator | wall | CPU | peak RSS |")
    print("|---|---|---|---|")
    for name in INTEGRATORS + (("scipy",) if "scipy" in proc else ()):
        runs = proc.get(name, [])
        print(f"| {name} | {fmt_t(med([x[0] for x in runs]))} | {fmt_t(med([x[1] for x in runs]))} | "
              f"{med([x[2] for x in runs]) / 2**20:.1f} MiB |")
    file_share = ratio(e[out_hdf5], e[out_none]) - 1.0
    print(f"\nWrite share: the HDF5 run takes {write_share * 100:+.1f} % against BM_PaperScenario/rk45 "
          f"(all rows kept in memory, no attributes), {file_share * 100:+.1f} % against the same streamed run "
          f"with its attributes and a sink that drops the rows ({fmt_t(judged(e, out_none))}); "
          f"{other_name} {fmt_t(alt(e, out_hdf5))} against {fmt_t(alt(e, plain))}.")
    if out_bare in e:
        engine_cost = judged(e, out_hdf5) - judged(e, out_none)
        bare_cost = judged(e, out_bare) - judged(e, out_none)
        print(f"Against the same sink, the write costs {fmt_t(engine_cost)} through ResultsFile and "
              f"{fmt_t(bare_cost)} with bare HDF5 calls ({ratio(e[out_bare], e[out_none]) * 100 - 100:+.1f} %; "
              f"ResultsFile / bare, per round: {per_round_ratio_of_costs(e, out_hdf5, out_bare, out_none, k):.2f}x).")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--bin", type=Path, default=HERE.parent / "build" / "bin", help="folder of the built binaries")
    ap.add_argument("--rounds", type=int, default=9, help="alternating rounds (default 9)")
    ap.add_argument("--process-runs", type=int, default=5, help="simulate runs per integrator per round (default 5)")
    ap.add_argument("--memory-rounds", type=int, default=3, help="rounds that also measure peak RSS (default 3)")
    ap.add_argument("--min-time", default="0.3", help="--benchmark_min_time of each benchmark (s, default 0.3)")
    ap.add_argument("--peer", action="store_true", help="also time the numpy/scipy peer as a whole process")
    ap.add_argument("--python", default="/usr/bin/python3", help="interpreter of the peer (default /usr/bin/python3)")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                    help="the time the targets are judged on (default cpu: on a shared machine wall time "
                         "measures the scheduler as much as the program)")
    ap.add_argument("--quick", action="store_true", help="3 rounds, 2 process runs, min time 0.05 s: a smoke test")
    ap.add_argument("--json", type=Path, help="also write every measured value to this file")
    ap.add_argument("--from-json", type=Path, help="measure nothing: print the tables of a file written by --json")
    args = ap.parse_args()
    if args.quick:
        args.rounds, args.process_runs, args.memory_rounds, args.min_time = 3, 2, 1, "0.05"
    if args.rounds < 1 or args.process_runs < 1:
        fail("--rounds and --process-runs must be at least 1")
    if args.from_json:
        dump = json.loads(args.from_json.read_text())
        data = {"engine": dump["engine"], "hand": dump["hand"], "process": dump["process"],
                "rss": {float(t): v for t, v in dump["rss"].items()},
                "counters": {tuple(key.split(":", 1)): c for key, c in dump["counters"].items()}}
        args.rounds, args.clock = dump["rounds"], dump.get("clock", args.clock)
        report(args, data, dump["load_average"]["before"], dump["load_average"]["after"])
        return
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="quadsim_perf_") as tmp:
        data = measure(args, Path(tmp))
    load_after = os.getloadavg()
    if args.json:
        dump = {k: v for k, v in data.items() if k != "counters"}
        dump["counters"] = {f"{who}:{name}": c for (who, name), c in data["counters"].items()}
        dump["rss"] = {str(k): v for k, v in data["rss"].items()}
        dump["load_average"] = {"before": load_before, "after": load_after}
        dump["rounds"], dump["clock"] = args.rounds, args.clock
        args.json.write_text(json.dumps(dump, indent=1))
    report(args, data, load_before, load_after)


if __name__ == "__main__":
    main()
