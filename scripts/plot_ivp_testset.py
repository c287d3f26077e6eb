#!/usr/bin/python3
"""Work-precision plots of an ivp_testset results file.

One PNG per problem: significant correct digits (scd, Test Set for IVP Solvers
definition) against wall time and against RHS evaluations, one line per integrator
(points ordered by tolerance or step; runs that did not finish are left out and named
in the legend).

    /usr/bin/python3 scripts/plot_ivp_testset.py [results/ivp_testset.h5] --out DIR

DIR defaults to results/ivp_testset; --out-dir is an older name of --out. Bad input (a
missing file, one that is not HDF5 or has no /problems group) is one line on stderr and
exit code 2.
"""

import argparse
import os
import sys
from collections import Counter

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # plot_common.py beside this file, also when loaded by path
from plot_common import PlotInputError, open_results  # noqa: E402

STYLES = {  # integrator -> (colour, marker)
    "cvode_bdf": ("tab:blue", "o"),
    "cvode_adams": ("tab:orange", "s"),
    "rk45": ("tab:green", "^"),
    "rk4": ("tab:red", "D"),
}


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def read_runs(group):
    """{integrator: dict of 1-D arrays} of one /problems/<name> group."""
    runs = {}
    for integrator, g in group.items():
        runs[integrator] = {name: g[name][()] for name in g.keys() if name != "status"}
        runs[integrator]["status"] = [text(s).split(":")[0] for s in g["status"][()]]
    return runs


def plot_problem(name, group, out_dir):
    runs = read_runs(group)
    fig, (ax_time, ax_rhs) = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    for integrator in sorted(runs, key=lambda i: list(STYLES).index(i) if i in STYLES else 99):
        r = runs[integrator]
        ok = np.array([s == "ok" for s in r["status"]]) & np.isfinite(r["scd"])
        colour, marker = STYLES.get(integrator, ("tab:gray", "x"))
        failed = Counter(s for s in r["status"] if s != "ok")
        label = integrator + (" (fixed h)" if integrator == "rk4" else "")
        if failed:
            label += " [" + ", ".join(f"{n}x {s}" for s, n in sorted(failed.items())) + "]"
        if not ok.any():
            # Still in the legend, so that a reader sees it was run.
            ax_time.plot([], [], color=colour, marker=marker, linestyle="none", label=label)
            continue
        for ax, x in ((ax_time, r["wall_time_s"]), (ax_rhs, r["rhs_evals"])):
            ax.plot(np.asarray(x)[ok], np.asarray(r["scd"])[ok], color=colour, marker=marker,
                    linewidth=1.5, markersize=5, label=label if ax is ax_time else None)
    ax_time.set_xscale("log")
    ax_rhs.set_xscale("log")
    ax_time.set_xlabel("wall time (s)")
    ax_rhs.set_xlabel("RHS evaluations")
    ax_time.set_ylabel("scd = -log10(max relative error at t_end)")
    for ax in (ax_time, ax_rhs):
        ax.grid(True, which="both", alpha=0.3)
        ax.axhline(0.0, color="black", linewidth=0.5)
    description = text(group.attrs.get("description", ""))
    fig.suptitle(f"{name}: {description}\nadaptive methods at rtol = 1e-4 .. 1e-10, rk4 at "
                 "h = (t_end - t0) / 2^k", fontsize=11)
    ax_time.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path = os.path.join(out_dir, f"{name}.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", nargs="?", default="results/ivp_testset.h5")
    parser.add_argument("--out", "--out-dir", dest="out", default="results/ivp_testset",
                        help="folder for the PNG files (created; default results/ivp_testset)")
    args = parser.parse_args()

    def fail(message):
        print(f"plot_ivp_testset.py: {message}", file=sys.stderr)
        return 2

    try:
        f = open_results(args.file)
    except (FileNotFoundError, PlotInputError) as exc:
        return fail(str(exc))
    with f:
        if "problems" not in f:
            return fail(f"{args.file}: no /problems group (a results file of ivp_testset is expected)")
        try:
            os.makedirs(args.out, exist_ok=True)
        except OSError as exc:
            return fail(f"{args.out}: cannot make the figures folder ({exc.strerror or exc})")
        for name, group in f["problems"].items():
            print(plot_problem(name, group, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
