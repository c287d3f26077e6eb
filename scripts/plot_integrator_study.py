#!/usr/bin/python3
"""Draw the integrator-study figures from a quadsim results file.

Usage:
    /usr/bin/python3 scripts/plot_integrator_study.py RESULTS.h5 --out FIGDIR [--dpi 120]

RESULTS.h5 is the file written by `build/bin/integrator_study`: one group per run under
/runs/<name> (docs/results_format.md §2) with the study's summary numbers as `study.*` attributes, plus
/runs/reference. Writes, with STEM the results file's name without extension:
    STEM_work_precision.png  max state error vs RHS evaluations and vs wall time (log-log)
    STEM_chattering.png      TV of U2 on accepted steps and on the output grid vs rtol / h
    STEM_steps.png           accepted and rejected steps vs rtol / h
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # non-interactive: files only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # plot_common.py beside this file, also when loaded by path
import plot_common  # noqa: E402
from plot_common import open_or_fail  # noqa: E402

ORDER = ("cvode_bdf", "cvode_adams", "rk45", "rk4")
COLORS = {"cvode_bdf": "tab:blue", "cvode_adams": "tab:orange", "rk45": "tab:green", "rk4": "tab:red"}
MARKERS = {"cvode_bdf": "o", "cvode_adams": "s", "rk45": "^", "rk4": "D"}
U2 = 1  # column of U2 in the U1..U4 arrays

plt.rcParams.update({"font.size": 11, "axes.titlesize": 12, "legend.fontsize": 9.5})


def fail(message):
    plot_common.fail("plot_integrator_study.py", message)


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def load(path):
    """{integrator: [run dict sorted loosest first]}, the reference run dict, file attrs."""
    f = open_or_fail("plot_integrator_study.py", path)
    with f:
        if "runs" not in f or "reference" not in f["runs"]:
            fail(f"{path}: no /runs/reference (not an integrator_study file)")
        file_attrs = {k: f.attrs[k] for k in f.attrs}
        by_integrator, reference = {}, None
        for name, group in f["runs"].items():
            a = group.attrs
            if "study.integrator" not in a:
                continue
            run = {
                "name": name,
                "integrator": text(a["study.integrator"]),
                "rtol": float(a["study.rtol"]),
                "h": float(a["study.h"]),
                "ok": text(a["status"]) == "ok",
                "err_ap": float(a["study.max_error_angles_positions"]),
                "err_rates": float(a["study.max_error_rates"]),
                "tv_steps": np.asarray(a["study.tv_U_steps"], dtype=float),
                "tv_grid": np.asarray(a["study.tv_U_grid"], dtype=float),
                "window": np.asarray(a["study.chattering_window"], dtype=float),
                "acc_window": np.asarray(a["study.accuracy_window"], dtype=float),
                "rhs": float(a["rhs_evals"]),
                "wall": float(a["wall_time_s"]),
                "steps": float(a["steps"]),
                "rejected": float(a["rejected_steps"]),
            }
            if int(a["study.is_reference"]):
                reference = run
            else:
                by_integrator.setdefault(run["integrator"], []).append(run)
    for runs in by_integrator.values():
        runs.sort(key=lambda r: -(r["h"] if r["integrator"] == "rk4" else r["rtol"]))
    return by_integrator, reference, file_attrs


def setting(run):
    return run["h"] if run["integrator"] == "rk4" else run["rtol"]


def scientific(value):
    """1e-4 -> '1e-4', 2.5e-5 -> '2.5e-5': tolerances as the study names its runs (rk45_rtol1e-4)."""
    mantissa, exponent = f"{value:.5e}".split("e")
    if "." in mantissa:
        mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}e{int(exponent)}"


def decimal(value):
    """1e-5 -> '0.00001', 0.00025 -> '0.00025': steps as the study names its runs (rk4_h0.001)."""
    if value == 0 or not np.isfinite(value):
        return f"{value:g}"
    text = f"{value:.{max(0, 5 - int(np.floor(np.log10(abs(value)))))}f}"
    return text.rstrip("0").rstrip(".") if "." in text else text


def sweep_label(name, runs):
    """'rk45 (rtol 1e-4 .. 1e-10)': the integrator and the range of its finished settings."""
    if name == "rk4":
        return f"rk4 (h {decimal(runs[0]['h'])} .. {decimal(runs[-1]['h'])} s)"
    return f"{name} (rtol {scientific(runs[0]['rtol'])} .. {scientific(runs[-1]['rtol'])})"


def ordered(by_integrator):
    names = [n for n in ORDER if n in by_integrator] + sorted(n for n in by_integrator if n not in ORDER)
    return [(n, by_integrator[n]) for n in names]


def positive(values):
    """NaN for values that a log axis cannot show (failed runs, exact zeros)."""
    v = np.asarray(values, dtype=float)
    return np.where(np.isfinite(v) & (v > 0), v, np.nan)


def subtitle(file_attrs, reference):
    mode = text(file_attrs.get("study.switching_mode", ""))
    ref = text(file_attrs.get("study.reference", "cvode_bdf"))
    a, b = reference["acc_window"]
    return f"{mode} switching; reference {ref}; errors on [{a:g}, {b:g}] s"


def work_precision(by_integrator, reference, file_attrs, path, dpi):
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5), sharex="col")
    rows = (("err_ap", "max error, angles and positions [rad, m]"), ("err_rates", "max error, rates [rad/s, m/s]"))
    cols = (("rhs", "RHS evaluations"), ("wall", "wall time [s]"))
    for i, (ekey, elabel) in enumerate(rows):
        for j, (ckey, clabel) in enumerate(cols):
            ax = axes[i, j]
            for name, runs in ordered(by_integrator):
                ok = [r for r in runs if r["ok"]]
                if not ok:
                    continue
                x = positive([r[ckey] for r in ok])
                y = positive([r[ekey] for r in ok])
                ax.loglog(x, y, marker=MARKERS.get(name, "o"), color=COLORS.get(name), label=sweep_label(name, ok),
                          lw=1.6, ms=5)
            ax.grid(True, which="both", alpha=0.3)
            if i == 1:
                ax.set_xlabel(clabel)
            if j == 0:
                ax.set_ylabel(elabel)
    axes[0, 0].legend(loc="best")
    fig.suptitle("Work-precision: max |x - x_ref| over the grid against cost\n" + subtitle(file_attrs, reference))
    if int(file_attrs.get("study.reference_outlier", 0)):
        fig.text(0.5, 0.005, "The tightest runs agree with each other far better than with the reference: these errors "
                 "are distances to the reference's trajectory (see the study.verdict attribute).",
                 ha="center", va="bottom", color="darkred", fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def sweep_axes(by_integrator):
    """The panels to draw: adaptive methods against rtol, rk4 against h (only those present)."""
    panels = []
    adaptive = [(n, r) for n, r in ordered(by_integrator) if n != "rk4"]
    if adaptive:
        panels.append(("rtol (atol = rtol * 1e-2)", adaptive))
    if "rk4" in by_integrator:
        panels.append(("rk4 step h [s]", [("rk4", by_integrator["rk4"])]))
    return panels


def label_settings(ax, group):
    """rk4 panels: a tick at every step size (a log axis over less than a decade shows none)."""
    if len(group) == 1 and group[0][0] == "rk4":
        hs = sorted({setting(r) for r in group[0][1]})
        ax.set_xticks(hs)
        ax.set_xticklabels([decimal(h) for h in hs], rotation=30)
        ax.minorticks_off()


def chattering(by_integrator, reference, file_attrs, path, dpi):
    panels = sweep_axes(by_integrator)
    fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 6.6), squeeze=False, sharey=True)
    a, b = reference["window"]
    for ax, (xlabel, group) in zip(axes[0], panels):
        for name, runs in group:
            ok = [r for r in runs if r["ok"]]
            x = [setting(r) for r in ok]
            c = COLORS.get(name)
            ax.semilogx(x, [r["tv_steps"][U2] for r in ok], marker=MARKERS.get(name, "o"), color=c, lw=1.6,
                        label=f"{name}, accepted steps")
            ax.semilogx(x, [r["tv_grid"][U2] for r in ok], marker=MARKERS.get(name, "o"), color=c, lw=1.2,
                        ls="--", mfc="none", label=f"{name}, output grid")
        ax.axhline(reference["tv_steps"][U2], color="0.35", lw=1.0, label="reference, accepted steps")
        ax.axhline(reference["tv_grid"][U2], color="0.35", lw=1.0, ls="--", label="reference, output grid")
        label_settings(ax, group)
        ax.invert_xaxis()  # tighter to the right
        ax.set_xlabel(xlabel + "  (tighter →)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    axes[0][0].set_ylabel(f"total variation of U2 per second on [{a:g}, {b:g}] s [N/s]")
    fig.suptitle("Chattering of U2: accepted steps (solid) and output grid (dashed)\n"
                 + subtitle(file_attrs, reference).split(";")[0])
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def steps(by_integrator, reference, file_attrs, path, dpi):
    panels = sweep_axes(by_integrator)
    fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 6.4), squeeze=False)
    for ax, (xlabel, group) in zip(axes[0], panels):
        for name, runs in group:
            x = [setting(r) for r in runs]
            c = COLORS.get(name)
            ax.loglog(x, positive([r["steps"] for r in runs]), marker=MARKERS.get(name, "o"), color=c, lw=1.6,
                      label=f"{name}, accepted")
            if name != "rk4":
                ax.loglog(x, positive([r["rejected"] for r in runs]), marker=MARKERS.get(name, "o"), color=c,
                          lw=1.2, ls="--", mfc="none", label=f"{name}, rejected")
            for r, xv in zip(runs, x):
                if not r["ok"]:
                    ax.annotate("failed", (xv, max(r["steps"], 1.0)), fontsize=8, color=c)
        ax.axhline(reference["steps"], color="0.35", lw=1.0, label="reference, accepted")
        label_settings(ax, group)
        ax.invert_xaxis()
        ax.set_xlabel(xlabel + "  (tighter →)")
        ax.set_ylabel("steps over the run")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    fig.suptitle("Steps against tolerance / step size\n" + subtitle(file_attrs, reference).split(";")[0])
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("results", help="HDF5 file written by integrator_study")
    parser.add_argument("--out", required=True, help="folder for the PNG files (created)")
    parser.add_argument("--dpi", type=int, default=120)
    args = parser.parse_args()
    by_integrator, reference, file_attrs = load(args.results)
    if reference is None or not by_integrator:
        fail(f"{args.results}: no study runs")
    os.makedirs(args.out, exist_ok=True)
    stem = os.path.splitext(os.path.basename(args.results))[0]
    written = []
    for suffix, draw in (("work_precision", work_precision), ("chattering", chattering), ("steps", steps)):
        path = os.path.join(args.out, f"{stem}_{suffix}.png")
        draw(by_integrator, reference, file_attrs, path, args.dpi)
        written.append(path)
    print("figures: " + ", ".join(written))


if __name__ == "__main__":
    main()
