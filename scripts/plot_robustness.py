#!/usr/bin/env python3
"""Figures and tables of a robustness sweep (docs/sweeps.md §8).

Reads the summary table of a sweep with a `variant` axis (the controllers) and a
`scenario.disturbance_amplitude` grid axis, and draws

  robustness_tracking.png   RMS position error on the metrics window against the
                            disturbance amplitude, per controller: median and 10-90 % band
                            (a run that left the envelope counts as an infinite error)
  robustness_failures.png   the failure map: one panel per controller, every run at its
                            amplitude and disturbance frequency, marked where it left the
                            envelope (ENVELOPE) or failed otherwise
  robustness_cost.png       cost per run: RHS evaluations against amplitude, wall time
                            per controller

and prints the medians per amplitude, the runs lost, and each controller's rejection
limit: the largest amplitude up to which the median error stays within twice the
straight line through its values at A = 0 and A = q0/2 (small disturbances are
attenuated in proportion; beyond the limit the error grows faster).

Usage: plot_robustness.py RESULTS.h5 --out DIR   (default DIR: results/figures)

Bad input (a missing file, one that is not HDF5, no /sweep table or a column missing) is
one line on stderr and exit code 2.
"""
import argparse
import math
import os
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # plot_common.py beside this file, also when loaded by path
import plot_common  # noqa: E402
from plot_common import open_or_fail  # noqa: E402

plt.rcParams.update({"font.size": 11, "axes.titlesize": 12})

ENVELOPE = 7
REJECTION_FACTOR = 2.0
SCRIPT = "plot_robustness.py"


def fail(message):
    plot_common.fail(SCRIPT, message)


def open_sweep(path):
    """The file, opened for SWMR reading (a partial file of a running or killed sweep
    too), or one line and exit code 2."""
    f = open_or_fail(SCRIPT, path, swmr=True)
    if "sweep" not in f or "columns" not in f["sweep"].attrs:
        f.close()
        fail(f"{path}: no /sweep table (a results file of the sweep binary is expected)")
    return f


def load(path):
    with open_sweep(path) as f:
        s = f["sweep"]
        n = len(s["index"])  # complete rows (a partial file may have longer columns)
        cols = {}
        for name in s.attrs["columns"].split(","):
            d = s[name]
            if d.dtype.kind in ("S", "O"):
                cols[name] = d.asstr()[:n]
            else:
                cols[name] = d[:n]
        axes = f.attrs.get("sweep.axes", "")
        configuration = f.attrs.get("configuration", "")
        q0 = float(configuration.split("q0 = ")[1].split()[0]) if "q0 = " in configuration else 2.0
    return cols, axes, q0


def percentiles(values, qs):
    """Percentiles with lost runs (NaN) counted as +inf."""
    v = np.sort(np.where(np.isnan(values), np.inf, values))
    if len(v) == 0:
        return [np.nan for _ in qs]
    # The lower of the two middle values where an interpolation would meet inf - inf.
    with np.errstate(invalid="ignore"):
        return [np.percentile(v, q, method="lower") if np.isinf(v[-1]) else np.percentile(v, q) for q in qs]


def summarize(cols, q0):
    laws = list(dict.fromkeys(cols["variant"]))
    amps = np.unique(cols["scenario.disturbance_amplitude"])
    table = {}
    for law in laws:
        m = cols["variant"] == law
        rows = []
        for a in amps:
            k = m & (cols["scenario.disturbance_amplitude"] == a)
            e = cols["rms_position_error"][k]
            p10, p50, p90 = percentiles(e, [10, 50, 90])
            lost = int(np.sum(cols["status_code"][k] == ENVELOPE))
            other = int(np.sum((cols["status_code"][k] != 0) & (cols["status_code"][k] != ENVELOPE)))
            rows.append((a, p10, p50, p90, lost, other, int(np.sum(k))))
        table[law] = rows
    return laws, amps, table


def rejection_limit(rows, q0):
    """The largest amplitude up to which the median error stays within REJECTION_FACTOR
    times the straight line through its values at A = 0 and A = q0/2: where small
    disturbances are attenuated in proportion, and beyond which the error grows faster."""
    a = np.array([r[0] for r in rows])
    med = np.array([r[2] for r in rows])
    half = int(np.argmin(np.abs(a - q0 / 2)))
    slope = (med[half] - med[0]) / (a[half] - a[0])
    limit = a[0]
    for ak, mk in zip(a, med):
        if mk <= REJECTION_FACTOR * (med[0] + slope * ak):
            limit = ak
        else:
            break
    return limit, slope


def failure_map(cols, laws, q0):
    """The failure map: one panel per controller, three to a row, each with its legend;
    every run at its amplitude and disturbance frequency (or sample), marked where it
    left the envelope or failed otherwise."""
    freq = cols.get("scenario.disturbance_frequency")
    ncols = min(3, len(laws))
    nrows = math.ceil(len(laws) / ncols)
    fig, axs = plt.subplots(nrows, ncols, figsize=(5.0 * ncols, 4.2 * nrows + 0.6), sharex=True, sharey=True,
                            squeeze=False)
    rng = np.random.default_rng(0)  # horizontal jitter only, for legibility
    for ax, law in zip(axs.flat, laws):
        m = cols["variant"] == law
        a = cols["scenario.disturbance_amplitude"][m] / q0
        jitter = rng.uniform(-0.04, 0.04, size=a.size)
        y = freq[m] if freq is not None else cols["sample"][m]
        code = cols["status_code"][m]
        envelope, other = code == ENVELOPE, (code != 0) & (code != ENVELOPE)
        inside = code == 0
        ax.scatter((a + jitter)[inside], y[inside], s=9, color="0.6", label=f"ok ({int(inside.sum())})")
        ax.scatter((a + jitter)[envelope], y[envelope], s=30, marker="x", color="tab:red",
                   label=f"left the envelope ({int(envelope.sum())})")
        if other.any():
            ax.scatter((a + jitter)[other], y[other], s=30, marker="+", color="tab:purple",
                       label=f"failed otherwise ({int(other.sum())})")
        ax.set_title(f"{law}: {int(envelope.sum() + other.sum())} of {int(m.sum())} lost")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=9, framealpha=0.9, ncol=3 if other.any() else 2)
    for ax in axs.flat[len(laws):]:
        ax.set_visible(False)
    # Head room for the legends above the highest points (the axes are shared).
    low, high = axs.flat[0].get_ylim()
    axs.flat[0].set_ylim(low, high + 0.18 * (high - low))
    for ax in axs[-1]:
        ax.set_xlabel("disturbance amplitude / q0")
    for row in axs:
        row[0].set_ylabel("disturbance frequency (rad/s)" if freq is not None else "sample")
    # The last row's x labels where a hidden panel leaves its neighbour above without one.
    for ax in axs.flat[len(laws) - ncols:len(laws)] if nrows > 1 else []:
        ax.xaxis.set_tick_params(labelbottom=True)
        ax.set_xlabel("disturbance amplitude / q0")
    fig.suptitle("Failure map: every run at its disturbance amplitude and frequency, per controller")
    fig.tight_layout()
    return fig


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results")
    ap.add_argument("--out", default="results/figures")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    cols, _, q0 = load(args.results)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(f"{out}: cannot make the figures folder ({exc.strerror or exc})")
    for needed in ("variant", "scenario.disturbance_amplitude", "rms_position_error", "status_code", "rhs_evals",
                   "wall_time_s", "sample"):
        if needed not in cols:
            fail(f"{args.results}: the sweep table has no column {needed} (a sweep with a variant axis and a "
                 "scenario.disturbance_amplitude grid axis is expected, as experiments/configs/robustness.toml)")
    laws, amps, table = summarize(cols, q0)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = [("o", "-"), ("s", "--"), ("^", "-"), ("D", "--"), ("x", ":"), ("v", "-.")]  # laws can coincide

    # Tracking error against amplitude.
    fig, ax = plt.subplots(figsize=(8, 5))
    for i, law in enumerate(laws):
        rows = table[law]
        a = np.array([r[0] for r in rows])
        p10, p50, p90 = (np.array([r[j] for r in rows], dtype=float) for j in (1, 2, 3))
        marker, line = styles[i % len(styles)]
        ax.plot(a / q0, p50, marker=marker, ls=line, color=colors[i % len(colors)], label=law)
        ax.fill_between(a / q0, p10, np.where(np.isinf(p90), 1e3, p90), color=colors[i % len(colors)], alpha=0.15)
    ax.set_yscale("log")
    ax.set_ylim(top=10.0)
    ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("disturbance amplitude / q0")
    ax.set_ylabel("RMS position error on [10, 20] s (m)")
    ax.set_title("Tracking error: median and 10-90 % of the perturbed vehicles (lost runs: infinite)")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "robustness_tracking.png", dpi=120)
    plt.close(fig)

    fig = failure_map(cols, laws, q0)
    fig.savefig(out / "robustness_failures.png", dpi=120)
    plt.close(fig)

    # Cost per run.
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for i, law in enumerate(laws):
        m = cols["variant"] == law
        med = [np.median(cols["rhs_evals"][m & (cols["scenario.disturbance_amplitude"] == a)]) for a in amps]
        marker, line = styles[i % len(styles)]
        a1.plot(amps / q0, med, marker=marker, ls=line, color=colors[i % len(colors)], label=law)
    a1.set_xlabel("disturbance amplitude / q0")
    a1.set_ylabel("RHS evaluations per run (median)")
    a1.set_yscale("log")
    a1.legend(fontsize=8)
    data_t = [cols["wall_time_s"][cols["variant"] == law] * 1e3 for law in laws]
    a2.boxplot(data_t, labels=laws, whis=(5, 95), showfliers=False)
    a2.set_ylabel("wall time per run (ms)")
    a2.set_yscale("log")
    a2.tick_params(axis="x", rotation=20)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    fig.suptitle("Cost per run: RHS evaluations against amplitude; wall time (median, quartiles, 5-95 %)")
    fig.tight_layout()
    fig.savefig(out / "robustness_cost.png", dpi=120)
    plt.close(fig)

    # Tables.
    print("median RMS position error on [10, 20] s (m), [10 %, 90 %], lost runs")
    header = "A/q0  " + "".join(f"{law:>26}" for law in laws)
    print(header)
    for j, a in enumerate(amps):
        line = f"{a / q0:4.2f}  "
        for law in laws:
            _, p10, p50, p90, lost, other, n = table[law][j]
            cell = f"{p50:.3g} [{p10:.2g},{p90:.2g}] {lost + other}"
            line += f"{cell:>26}"
        print(line)
    print(f"\nrejection limit (median error within {REJECTION_FACTOR:g}x the line through A = 0 and q0/2), lost runs, cost:")
    for law in laws:
        m = cols["variant"] == law
        lost = int(np.sum(cols["status_code"][m] != 0))
        limit, slope = rejection_limit(table[law], q0)
        print(f"  {law:18} A/q0 <= {limit / q0:.2f} (slope below q0/2: {slope * 1e3:.1f} mm per m/s^2)   "
              f"lost {lost:4d} of {int(m.sum())}   median {np.median(cols['wall_time_s'][m]) * 1e3:.1f} ms, "
              f"{np.median(cols['rhs_evals'][m]):.0f} RHS per run")
    print(f"\nwrote {out / 'robustness_tracking.png'}, {out / 'robustness_failures.png'}, {out / 'robustness_cost.png'}")


if __name__ == "__main__":
    main()
