#!/usr/bin/python3
"""Draw the paper-reproduction figures from a quadsim results file.

Usage:
    /usr/bin/python3 scripts/plot_paper.py RESULTS.h5 --out FIGDIR [--format png] [--dpi 120]

RESULTS.h5 is the file written by `build/bin/paper_reproduction` (docs/results_format.md §2): one group
per run under /runs/<name>, at least nominal, adaptive, adaptive_offset and adaptive_integral
(scripts/plot_run.py draws the figures of any one run). The figures follow section IV of
the source paper (Fig. 1-7), each file named after the law it shows:

    fig1_adaptive_gain                       q_phi of the adaptive laws (Fig. 1)
    fig2_trajectory_3d_nominal               3-D tracking, nominal (Fig. 2)
    fig3_trajectory_3d_adaptive_integral     3-D tracking, adaptive_integral (Fig. 3)
    fig3b_trajectory_3d_<law>                the same for adaptive and adaptive_offset
    fig4_x_nominal, fig5_y_nominal           x, y and their errors, nominal (Fig. 4-7)
    fig6_x_adaptive_integral, fig7_y_adaptive_integral

and diagnostic plots: surfaces and controls (one row of panels per run, each panel on its
own scale), controls_zoom (the controls on [10, 11] s, a marker at every accepted step of
the runs' steps/ groups), tracking_errors, events (the event-mode run, when present).
Labels come from the `columns` / `units` attributes of the datasets. Besides the figures,
FIGDIR/index.txt lists every figure with a one-line caption. Bad input (a missing file,
one that is not HDF5, no /runs, a missing run) is one line on stderr and exit code 2.
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # non-interactive: files only
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # plot_common.py beside this file, also when loaded by path
import plot_common  # noqa: E402
from plot_common import open_or_fail  # noqa: E402

REQUIRED_RUNS = ("nominal", "adaptive", "adaptive_offset", "adaptive_integral")
ADAPTIVE_RUNS = ("adaptive", "adaptive_offset", "adaptive_integral")
MAIN_ADAPTIVE = "adaptive_integral"  # the standard Lyapunov adaptive law (docs/model.md §4.3)
EVENT_RUN = "nominal_sign_event"     # optional: ideal sign controller in event mode
ZOOM = (10.0, 11.0)                  # window of controls_zoom, s
RUN_ORDER = REQUIRED_RUNS + (EVENT_RUN,)  # plotting order; other runs follow by name


def text(value):
    """An HDF5 attribute as str (h5py may hand back bytes or numpy scalars)."""
    return value.decode() if isinstance(value, bytes) else str(value)


class Signal:
    """One dataset of a run: its data plus per-column names and units."""

    def __init__(self, ds):
        self.data = ds[()]
        self.names = text(ds.attrs.get("columns", "")).split(",")
        units = text(ds.attrs["units"]).split(",") if "units" in ds.attrs else []
        self.units = units + [""] * (len(self.names) - len(units))
        self.codes = {k: text(v) for k, v in ds.attrs.items() if k.endswith("_codes")}

    def col(self, name):
        return self.data[:, self.names.index(name)]

    def label(self, i, units=None):
        u = self.units[i] if units is None else units
        return f"{self.names[i]} [{u}]" if u else self.names[i]


def load(path):
    """Read every run of the file into {name: {dataset: Signal, 'attrs': dict}}."""
    f = open_or_fail("plot_paper.py", path)
    with f:
        if "runs" not in f:
            fail(f"{path}: no /runs group (a paper_reproduction results file is expected)")
        meta = {k: text(f.attrs.get(k, "?")) for k in ("engine_version", "git_commit", "created_utc")}
        names = sorted(f["runs"], key=lambda n: (RUN_ORDER + (n,)).index(n))
        runs = {}
        for i, name in enumerate(names):
            grp = f["runs"][name]
            run = {}
            for key, obj in grp.items():
                if isinstance(obj, h5py.Group):  # steps/: the signals on every accepted step
                    for sub, ds in obj.items():
                        run[f"{key}/{sub}"] = Signal(ds)
                else:
                    run[key] = Signal(obj)
            lacking = [k for k in ("t", "state", "reference", "control", "surface", "gain") if k not in run]
            if lacking:
                fail(f"{path}: run '{name}' has no dataset {', '.join(lacking)}")
            run["attrs"] = dict(grp.attrs)
            run["color"] = f"C{i}"  # one colour per run in every multi-run figure
            runs[name] = run
    missing = [r for r in REQUIRED_RUNS if r not in runs]
    if missing:
        fail(f"{path}: lacks the run(s) {', '.join(missing)} (runs: {', '.join(runs) or 'none'}); the paper's figures "
             f"need the runs of paper_reproduction, scripts/plot_run.py draws any one run")
    for name, run in runs.items():
        status = text(run["attrs"].get("status", "?"))
        if status != "ok":
            print(f"warning: run {name} has status '{status}'", file=sys.stderr)
    return meta, runs


def fail(message):
    plot_common.fail("plot_paper.py", message)


def legend_label(name, run):
    """Run name plus its switching function and treatment, e.g. 'nominal (tanh, smooth)'."""
    a = run["attrs"]
    return f"{name} ({text(a.get('controller.switching', '?'))}, " \
           f"{text(a.get('controller.switching_mode', '?'))})"


class Figures:
    """Saves figures into one folder, stamps the footer and collects the captions."""

    def __init__(self, out, fmt, dpi, meta, source):
        self.out, self.fmt, self.dpi = out, fmt, dpi
        self.footer = (f"quadsim {meta['engine_version']}, commit {meta['git_commit']}, "
                       f"created {meta['created_utc']}, file {os.path.basename(source)}")
        self.index = []
        try:
            os.makedirs(out, exist_ok=True)
        except OSError as exc:
            fail(f"{out}: cannot make the figures folder ({exc.strerror or exc})")

    def save(self, fig, stem, caption, bottom=0.025):
        """Write fig; `bottom` is the figure fraction kept free for the footer and legends."""
        fig.text(0.005, 0.005, self.footer, fontsize=7, color="0.4", ha="left", va="bottom")
        fig.tight_layout(rect=(0, bottom, 1, 1))
        name = f"{stem}.{self.fmt}"
        fig.savefig(os.path.join(self.out, name), dpi=self.dpi)
        plt.close(fig)
        self.index.append(f"{name}: {caption}")

    def write_index(self):
        with open(os.path.join(self.out, "index.txt"), "w") as f:
            f.write("\n".join(self.index) + "\n")


def position(run):
    """Actual and reference (x, y, z) as N x 3 arrays."""
    s, r = run["state"], run["reference"]
    actual = np.column_stack([s.col(c) for c in ("x", "y", "z")])
    ref = np.column_stack([r.col(c) for c in ("x_d", "y_d", "z_d")])
    return actual, ref


def law(run):
    return text(run["attrs"].get("controller.reaching_law", "?"))


def fig_gain(figs, runs):
    """Paper Fig. 1: the adaptive gain q1 (roll channel) over time."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for name in ADAPTIVE_RUNS:
        run = runs[name]
        gain = run["gain"]
        ax.plot(run["t"].data, gain.data[:, 0], color=run["color"], label=f"{name} law")
    nom = runs["nominal"]
    q0 = float(nom["attrs"].get("controller.q0", nom["gain"].data[0, 0]))
    ax.axhline(q0, color=nom["color"], ls="--", label=f"nominal constant q0 = {q0:g}")
    # q_j multiplies sw(S_j) in an acceleration: its unit is that of S_j per second.
    surf_unit = nom["surface"].units[0]
    q_unit = f"{surf_unit}^2" if surf_unit.endswith("/s") else f"{surf_unit}/s"
    ax.set(xlabel=nom["t"].label(0), ylabel=gain.label(0, q_unit if surf_unit else ""),
           title=f"Adaptive reaching-law gain q1 ({gain.names[0]}) - paper Fig. 1")
    ax.grid(True)
    ax.legend()
    figs.save(fig, "fig1_adaptive_gain", f"reaching-law gain {gain.names[0]} of the adaptive "
              "laws against time, with the nominal constant q0 (paper Fig. 1)")


def fig_trajectory(figs, run, name, stem, title, caption):
    """Paper Fig. 2/3: reference helix (red) vs actual trajectory (blue) in 3-D."""
    actual, ref = position(run)
    st = run["state"]
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*ref.T, "r-", lw=1.2, label="reference")
    ax.plot(*actual.T, "b-", lw=1.0, label=f"actual ({name})")
    ax.set_xlabel(st.label(st.names.index("x")))
    ax.set_ylabel(st.label(st.names.index("y")))
    ax.set_zlabel(st.label(st.names.index("z")))
    ax.set_title(title)
    ax.legend(loc="upper left")
    figs.save(fig, stem, caption)


def fig_output(figs, run, name, axis, stem, title):
    """Paper Fig. 4-7: one position output vs its reference, and the tracking error."""
    t, st, ref = run["t"], run["state"], run["reference"]
    i = st.names.index(axis)
    actual, desired = st.col(axis), ref.col(f"{axis}_d")
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6),
                                      gridspec_kw={"height_ratios": [2, 1]})
    top.plot(t.data, desired, "r--", label=f"reference {axis}_d")
    top.plot(t.data, actual, "b-", label=f"actual {axis} ({name})")
    top.set(ylabel=st.label(i), title=title)
    top.margins(y=0.2)  # head room for the legend above the peaks
    top.legend(loc="upper center", ncol=2)
    bottom.plot(t.data, desired - actual, "k-")
    bottom.set(xlabel=t.label(0), ylabel=f"e_{axis} = {axis}_d - {axis} [{st.units[i]}]")
    for ax in (top, bottom):
        ax.grid(True)
    figs.save(fig, stem, f"{axis} output of the {name} run against its reference {axis}_d, "
              f"and the tracking error e_{axis}")


def fig_per_run(figs, runs, key, stem, title, caption, window=None, steps=False):
    """Every column of one dataset (columns of panels) for every run (rows of panels),
    each panel on its own scale: the runs' amplitudes differ by an order of magnitude.
    steps: drawn from the accepted-step recording (steps/<key>), a marker on every
    accepted step, where the run has one; else from the output grid, and the panel says so."""
    first = next(iter(runs.values()))
    names = first[key].names
    fig, axes = plt.subplots(len(runs), len(names), sharex=True, squeeze=False,
                             figsize=(3.1 * len(names) + 1.2, 1.9 * len(runs) + 1.2))
    for r, (name, run) in enumerate(runs.items()):
        on_steps = steps and f"steps/{key}" in run
        t = run["steps/t"].data if on_steps else run["t"].data
        sig = run[f"steps/{key}"] if on_steps else run[key]
        mask = np.ones_like(t, bool) if window is None else (t >= window[0]) & (t <= window[1])
        for i, ax in enumerate(axes[r]):
            style = {"marker": ".", "ms": 3, "lw": 0.6} if on_steps else {"lw": 0.9}
            ax.plot(t[mask], sig.data[mask, i], color=run["color"], **style)
            if steps:
                where = f"{int(mask.sum())} accepted steps" if on_steps else "output grid: no steps/ recorded"
                ax.text(0.01, 0.97, where, transform=ax.transAxes, ha="left", va="top", fontsize=7, color="0.3",
                        bbox={"fc": "white", "alpha": 0.8, "lw": 0, "pad": 1})
            ax.grid(True, alpha=0.5)
            ax.tick_params(labelsize=8)
            if window is not None:
                ax.set_xlim(*window)
        axes[r][0].set_ylabel(legend_label(name, run).replace(" (", "\n("), fontsize=8)
    for i, ax in enumerate(axes[0]):
        ax.set_title(first[key].label(i), fontsize=10)
    for ax in axes[-1]:
        ax.set_xlabel(first["t"].label(0))
    fig.suptitle(title)
    figs.save(fig, stem, caption)


def fig_errors(figs, runs):
    """3-D position error norm of every run, log scale."""
    fig, ax = plt.subplots(figsize=(9, 5))
    for name, run in runs.items():
        actual, ref = position(run)
        err = np.linalg.norm(ref - actual, axis=1)
        rms, window = (run["attrs"].get(k) for k in ("metrics.rms_position_error",
                                                       "metrics.window"))
        extra = "" if rms is None or window is None else \
            f", RMS[{window[0]:g}, {window[1]:g} s] = {float(rms):.3g} m"
        ax.semilogy(run["t"].data, err, lw=0.9, color=run["color"],
                    label=f"{legend_label(name, run)}{extra}")
    first = next(iter(runs.values()))
    unit = first["state"].units[first["state"].names.index("x")]
    ax.set(xlabel=first["t"].label(0), ylabel=f"|p_d - p| [{unit}]",
           title="3-D position tracking error")
    ax.grid(True, which="both", alpha=0.5)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2)
    figs.save(fig, "tracking_errors", "norm of the 3-D position error of every run "
              "(log scale; RMS over the metrics window in the legend)")


def parse_codes(spec):
    """'0=phi,1=theta' -> {0: 'phi', 1: 'theta'}."""
    return {int(k): v for k, v in (item.split("=") for item in spec.split(","))}


def fig_events(figs, run):
    """Switching events of the event-mode run: a raster per channel with sliding shaded."""
    ev, t_final = run["events"], run["t"].data[-1]
    channels, kinds = parse_codes(ev.codes["channel_codes"]), parse_codes(ev.codes["kind_codes"])
    kind_of = {v: k for k, v in kinds.items()}
    # marker, colour and vertical offset within the channel's row, per kind
    style = {"cross": ("x", "tab:blue", 0.0), "enter_sliding": ("^", "tab:green", 0.18),
             "leave_sliding": ("v", "tab:red", -0.18)}
    time, chan, kind = ev.col("time"), ev.col("channel").astype(int), ev.col("kind").astype(int)
    fig, ax = plt.subplots(figsize=(11, 4.5))
    for c in channels:
        # Sliding intervals: from each enter to the next leave (or the end of the run).
        start = None
        for tk, kk in zip(time[chan == c], kind[chan == c]):
            if kk == kind_of["enter_sliding"]:
                start = tk
            elif kk == kind_of["leave_sliding"] and start is not None:
                ax.broken_barh([(start, tk - start)], (c - 0.35, 0.7), color="0.85")
                start = None
        if start is not None:
            ax.broken_barh([(start, t_final - start)], (c - 0.35, 0.7), color="0.85")
    for k, kname in kinds.items():
        marker, color, dy = style.get(kname, ("o", "k", 0.0))
        sel = kind == k
        ax.scatter(time[sel], chan[sel] + dy, marker=marker, color=color, s=25, lw=1,
                   label=f"{kname.replace('_', ' ')} ({sel.sum()})")
    ax.scatter([], [], marker="s", color="0.85", label="sliding")
    ax.set_yticks(list(channels), [f"S_{n}" for n in channels.values()])
    ax.set_ylim(-0.7, max(channels) + 0.7)
    ax.set_xlim(0, t_final)
    ax.set(xlabel=run["t"].label(0), title=f"Switching events of {EVENT_RUN} "
           f"({len(time)} events; shaded: sliding on S_j = 0)")
    ax.grid(True, axis="x")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=4, fontsize=9)
    figs.save(fig, "events", "event times per channel of the ideal-sign event-mode run "
              "(cross / enter sliding / leave sliding), sliding intervals shaded")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("results", help="HDF5 results file of paper_reproduction")
    p.add_argument("--out", required=True, help="folder for the figures (created)")
    p.add_argument("--format", default="png", help="image format (default png)")
    p.add_argument("--dpi", type=int, default=120, help="resolution (default 120)")
    args = p.parse_args()

    meta, runs = load(args.results)
    figs = Figures(args.out, args.format, args.dpi, meta, args.results)

    fig_gain(figs, runs)
    fig_trajectory(figs, runs["nominal"], "nominal", "fig2_trajectory_3d_nominal",
                   "3-D tracking, nominal sliding-mode backstepping - paper Fig. 2",
                   "reference helix vs actual trajectory, nominal controller (paper Fig. 2)")
    # Fig. 3 (the standard law) first, then fig3b for every other adaptive run; every file
    # name ends in the law it shows.
    for name in sorted(ADAPTIVE_RUNS, key=lambda n: n != MAIN_ADAPTIVE):
        main_law = name == MAIN_ADAPTIVE
        fig_trajectory(figs, runs[name], name,
                       f"fig3_trajectory_3d_{name}" if main_law else f"fig3b_trajectory_3d_{name}",
                       f"3-D tracking, adaptive law '{law(runs[name])}'"
                       + (" - paper Fig. 3" if main_law else ""),
                       f"reference helix vs actual trajectory, adaptive law {law(runs[name])}"
                       + (" (paper Fig. 3)" if main_law else ""))
    # Paper Fig. 4-7. The files are numbered x, y nominal = 4, 5 and x, y adaptive = 6, 7;
    # the paper's own captions number them x nominal 4, x adaptive 5, y nominal 6, y adaptive 7.
    for num, axis in ((4, "x"), (5, "y")):
        fig_output(figs, runs["nominal"], "nominal", axis, f"fig{num}_{axis}_nominal",
                   f"{axis} output without the adaptive law (nominal)")
    for num, axis in ((6, "x"), (7, "y")):
        fig_output(figs, runs[MAIN_ADAPTIVE], MAIN_ADAPTIVE, axis, f"fig{num}_{axis}_{MAIN_ADAPTIVE}",
                   f"{axis} output with the adaptive law ({law(runs[MAIN_ADAPTIVE])})")
    fig_per_run(figs, runs, "surface", "surfaces", "Sliding surfaces S_j, one row per run (each panel on its own scale)",
                "the six sliding surfaces S_j, one row of panels per run, each on its own scale")
    fig_per_run(figs, runs, "control", "controls", "Control inputs U1..U4, one row per run (each panel on its own scale)",
                "control inputs U1..U4, one row of panels per run, each on its own scale")
    every = all("steps/control" in run for run in runs.values())
    on = "a marker at every accepted step" if every else "accepted steps where recorded (else the output grid)"
    fig_per_run(figs, runs, "control", "controls_zoom",
                f"Control inputs U1..U4 on [{ZOOM[0]:g}, {ZOOM[1]:g}] s, {on} (chattering)",
                f"control inputs on [{ZOOM[0]:g}, {ZOOM[1]:g}] s, one row per run, {on} (the 0.01 s grid "
                "would hide the chattering)", window=ZOOM, steps=True)
    fig_errors(figs, runs)
    if EVENT_RUN in runs and "events" in runs[EVENT_RUN]:
        fig_events(figs, runs[EVENT_RUN])
    figs.write_index()
    print(f"wrote {len(figs.index)} figures and index.txt to {args.out}")


if __name__ == "__main__":
    main()
