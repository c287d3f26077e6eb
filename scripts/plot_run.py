#!/usr/bin/python3
"""Draw the figures of one run: position against reference, errors, controls, surfaces, events.

Usage:
    /usr/bin/python3 scripts/plot_run.py RESULTS.h5 [--run NAME] --out DIR [--zoom T0 T1]
                                         [--format png] [--dpi 120]

RESULTS.h5 is any quadsim results file with runs under /runs/<name> (docs/results_format.md
§2): simulate's, paper_reproduction's, a sweep's kept runs, Python's save. With --run, or
when the file holds one run, the figures go to DIR; a file of several runs without --run
gets each run drawn into DIR/<name>/. Per run:

    trajectory_3d    the position against the reference in 3-D
    position         x, y, z against x_d, y_d, z_d, one panel each
    errors           e_x, e_y, e_z = reference - position and the norm of e (log scale)
    controls         U1..U4 on the output grid and, when the run recorded them (steps/),
                     on the accepted steps (a marker each, up to 1500 steps)
    controls_zoom    (runs with steps/ only) U1..U4 on [T0, T1] (--zoom; default the first
                     second of the metrics window), a marker at every accepted step
    surfaces         S_phi..S_z on the output grid and the accepted steps, as controls
    events           (event-mode runs only) the switching events per channel, sliding shaded

DIR/index.txt lists the figures with a one-line caption. Bad input (a missing file, one
that is not HDF5, no /runs group, no such run, a run missing a dataset or a column, a
dataset of the wrong shape) is one line on stderr and exit code 2.

From Python: draw(source, out_dir, run_name=None) -> list of the PNG paths, where
source is a results file's path or an object with a quadsim.Run's attributes (t, state,
reference, control, surface, events, steps, ...). draw() makes figures of its own
(matplotlib.figure.Figure): pyplot's open figures, the backend and rcParams are left as
they are; only the command line selects the Agg backend.
"""
import argparse
import os
import pathlib
import sys

import h5py
import matplotlib
import numpy as np
from matplotlib.figure import Figure

SCRIPT = "plot_run.py"
# docs/results_format.md §2: the columns and units of a run's datasets, for sources that
# do not carry their own (an object with bare arrays).
COLUMNS = {
    "state": "phi,phi_dot,theta,theta_dot,psi,psi_dot,x,x_dot,y,y_dot,z,z_dot",
    "reference": "phi_d,theta_d,psi_d,x_d,y_d,z_d",
    "control": "U1,U2,U3,U4",
    "surface": "S_phi,S_theta,S_psi,S_x,S_y,S_z",
}
UNITS = {
    "state": "rad,rad/s,rad,rad/s,rad,rad/s,m,m/s,m,m/s,m,m/s",
    "reference": "rad,rad,rad,m,m,m",
    "control": "N,N,N,N m",
    "surface": "rad/s,rad/s,rad/s,m/s,m/s,m/s",
}
# The columns the figures pick by name (the others are drawn by position).
REQUIRED = {"state": ("x", "y", "z"), "reference": ("x_d", "y_d", "z_d")}
CHANNELS = ("phi", "theta", "psi", "x", "y", "z")  # docs/results_format.md §3
KINDS = ("cross", "enter_sliding", "leave_sliding", "enter_second_order", "leave_second_order")
ENTERS = (KINDS.index("enter_sliding"), KINDS.index("enter_second_order"))
LEAVES = (KINDS.index("leave_sliding"), KINDS.index("leave_second_order"))
ZOOM_LENGTH = 1.0  # s, the default zoom window's length
MAX_MARKERS = 1500  # accepted steps per panel up to which each gets a marker

# The figures' style, in effect while they are drawn only (a caller's rcParams are left as
# they are).
STYLE = {"font.size": 10, "axes.titlesize": 11, "legend.fontsize": 8.5}


# PlotInputError: input that cannot be drawn, the message naming the file or run and what
# is wrong. plot_common.py sits beside this file; quadsim.plot loads this file by its path.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # plot_common.py beside this file, also when loaded by path
from plot_common import PlotInputError, open_results  # noqa: E402


def text(value):
    """An HDF5 attribute as str (h5py may hand back bytes or numpy scalars)."""
    return value.decode() if isinstance(value, bytes) else str(value)


class Run:
    """The signals of one run, from a file's /runs/<name> group or a quadsim.Run."""

    def __init__(self, name):
        self.name = name
        self.columns, self.units = {}, {}
        self.events = None  # (M, 4) for an event-mode run: time, channel, kind, projection
        self.steps = None   # {"t", "control", "surface"} when accepted steps were recorded
        self.info = {}      # reaching_law, switching, switching_mode, integrator, status
        self.window = None  # metrics window [t_a, t_b] (s)

    def names(self, key):
        return self.columns.get(key) or COLUMNS[key].split(",")

    def unit(self, key, column):
        names = self.names(key)
        units = self.units.get(key) or UNITS[key].split(",")
        i = names.index(column)
        return units[i] if i < len(units) else ""

    def col(self, key, column):
        return getattr(self, key)[:, self.names(key).index(column)]

    def label(self, key, column):
        u = self.unit(key, column)
        return f"{column} [{u}]" if u else column

    def title(self):
        i = self.info
        parts = [i.get(k) for k in ("reaching_law", "switching", "switching_mode", "integrator") if i.get(k)]
        status = i.get("status", "ok")
        return f"run {self.name}" + (f" ({', '.join(parts)})" if parts else "") + \
            ("" if status == "ok" else f" - status: {status}")


def _split(value):
    return text(value).split(",") if value is not None else None


def run_from_group(group, name, where):
    """A Run from an h5py group /runs/<name>."""
    run = Run(name)
    for key in ("t", "state", "reference", "control", "surface"):
        if key not in group or not isinstance(group[key], h5py.Dataset):
            raise PlotInputError(f"{where} has no dataset '{key}'")
        ds = group[key]
        setattr(run, key, np.asarray(ds[()], dtype=float))
        if key != "t":
            columns, units = _split(ds.attrs.get("columns")), _split(ds.attrs.get("units"))
            if columns:
                run.columns[key] = columns
            if units:
                run.units[key] = units
    if "events" in group:
        events = np.asarray(group["events"][()], dtype=float)  # M x 4 (M x 3 before the projection)
        run.events = events.reshape(-1, events.shape[-1] if events.ndim == 2 else 4)
    if "steps" in group and isinstance(group["steps"], h5py.Group):
        s = group["steps"]
        if all(k in s for k in ("t", "control", "surface")):
            run.steps = {k: np.asarray(s[k][()], dtype=float) for k in ("t", "control", "surface")}
    a = group.attrs
    for key in ("reaching_law", "switching", "switching_mode", "integrator", "status"):
        if key in a:
            run.info[key] = text(a[key])
    if "metrics.window" in a and np.size(a["metrics.window"]) == 2:
        run.window = [float(v) for v in a["metrics.window"]]
    return run


def check(run, where):
    """Raises PlotInputError, naming `where` and what is missing or of the wrong shape, for
    a run whose signals cannot be drawn."""
    if run.t.ndim != 1:
        raise PlotInputError(f"{where}: t has shape {run.t.shape}, expected (N,) (one time per sample)")
    n = len(run.t)
    for key in ("state", "reference", "control", "surface"):
        names, a = run.names(key), getattr(run, key)
        missing = [c for c in REQUIRED.get(key, ()) if c not in names]
        if missing:
            raise PlotInputError(f"{where}: {key} has no column {', '.join(missing)} (its columns: "
                                 f"{', '.join(names)}; expected {COLUMNS[key].replace(',', ', ')})")
        if a.ndim != 2 or a.shape[0] != n or a.shape[1] < len(names):
            raise PlotInputError(f"{where}: {key} has shape {a.shape}, expected ({n}, {len(names)}): a row per "
                                 f"sample of t, a column each of {', '.join(names)}")
    if run.steps is not None:
        ts = run.steps["t"]
        for key in ("control", "surface"):
            a, k = run.steps[key], len(run.names(key))
            if ts.ndim != 1 or a.ndim != 2 or a.shape[0] != len(ts) or a.shape[1] < k:
                raise PlotInputError(f"{where}: steps/{key} has shape {a.shape}, expected ({len(ts)}, {k}): a row "
                                     "per accepted step of steps/t")


def run_from_object(obj, name=None):
    """A Run from an object with a quadsim.Run's attributes (t, state, reference, control,
    surface; optional: events, steps, columns, units, status, config, name)."""
    missing = [k for k in ("t", "state", "reference", "control", "surface") if getattr(obj, k, None) is None]
    if missing:
        raise PlotInputError(f"{type(obj).__name__} object has no {', '.join(missing)}: expected a quadsim.Run "
                             "or an object with its attributes t, state, reference, control, surface")
    run = Run(name or getattr(obj, "name", None) or "run")
    run.t = np.asarray(obj.t, dtype=float)
    for key in ("state", "reference", "control", "surface"):
        setattr(run, key, np.asarray(getattr(obj, key), dtype=float))
    for attr, target in (("columns", run.columns), ("units", run.units)):
        given = getattr(obj, attr, None)
        if isinstance(given, dict):
            target.update({k: list(v) for k, v in given.items() if k in COLUMNS})
    config = getattr(obj, "config", None)

    def setting(key):
        try:
            return config[key] if config is not None else None
        except (KeyError, TypeError, ValueError):
            return None

    for key in ("reaching_law", "switching", "switching_mode"):
        value = setting(f"controller.{key}")
        if value is not None:
            run.info[key] = str(value)
    if setting("integrator.name") is not None:
        run.info["integrator"] = str(setting("integrator.name"))
    window = setting("metrics.window")
    if window is not None and len(window) == 2:
        run.window = [float(v) for v in window]
    status = getattr(obj, "status", None)
    if status is not None and hasattr(status, "ok"):
        run.info["status"] = "ok" if status.ok else f"{status.name}: {status.message}"
    events = getattr(obj, "events", None)
    if events is not None:
        events = np.asarray(events, dtype=float)
        events = events.reshape(-1, events.shape[-1] if events.ndim == 2 else 4)
        # A quadsim.Run has an (empty) events array in every mode: drawn for event mode.
        if len(events) or run.info.get("switching_mode") == "event":
            run.events = events
    steps = getattr(obj, "steps", None)
    if isinstance(steps, dict) and all(k in steps for k in ("t", "control", "surface")):
        run.steps = {k: np.asarray(steps[k], dtype=float) for k in ("t", "control", "surface")}
    check(run, f"{type(obj).__name__} object '{run.name}'")
    return run


def read_runs(path, run_name=None):
    """The runs to draw of a results file: [run_name], or every run. Raises
    FileNotFoundError or PlotInputError with a one-line message."""
    path = os.fspath(path)
    f = open_results(path)
    with f:
        if "runs" not in f or not isinstance(f["runs"], h5py.Group):
            raise PlotInputError(f"{path}: no /runs group (a results file with runs is expected: simulate, "
                                 "paper_reproduction, a sweep's kept runs)")
        names = list(f["runs"])
        if not names:
            raise PlotInputError(f"{path}: /runs holds no run")
        if run_name is not None:
            if run_name not in names:
                raise PlotInputError(f"{path}: no run '{run_name}' (runs: {', '.join(names)})")
            names = [run_name]
        runs = []
        for n in names:
            where = f"{path}: run '{n}'"
            try:
                run = run_from_group(f["runs"][n], n, where)
            except PlotInputError:
                raise
            except (KeyError, ValueError, IndexError, TypeError, OSError) as exc:  # a dataset of another kind
                message = " ".join(str(exc).split())
                raise PlotInputError(f"{where} cannot be read as a run ({type(exc).__name__}: {message})") from None
            check(run, where)
            runs.append(run)
        return runs


def position(run):
    """Actual and reference position (x, y, z), N x 3 each (m)."""
    actual = np.column_stack([run.col("state", c) for c in ("x", "y", "z")])
    ref = np.column_stack([run.col("reference", c) for c in ("x_d", "y_d", "z_d")])
    return actual, ref


def position_error(run):
    """e = reference - position (docs/model.md §10), N x 3 (m)."""
    actual, ref = position(run)
    return ref - actual


def zoom_window(run, zoom=None):
    """[T0, T1] of controls_zoom: zoom, or ZOOM_LENGTH from the metrics window's start
    (default: the middle of the run), within the run."""
    t0, t1 = float(run.t[0]), float(run.t[-1])
    if zoom is not None:
        return float(zoom[0]), float(zoom[1])
    start = run.window[0] if run.window is not None else 0.5 * (t0 + t1)
    start = min(max(start, t0), t1)
    return start, min(start + ZOOM_LENGTH, t1)


def figure_trajectory(run):
    actual, ref = position(run)
    fig = Figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*ref.T, "r-", lw=1.2, label="reference (x_d, y_d, z_d)")
    ax.plot(*actual.T, "b-", lw=1.0, label="position (x, y, z)")
    ax.set_xlabel(run.label("state", "x"))
    ax.set_ylabel(run.label("state", "y"))
    ax.set_zlabel(run.label("state", "z"))
    ax.set_title(f"3-D position against the reference\n{run.title()}")
    ax.legend(loc="upper left")
    return fig, "the position against the reference in 3-D"


def figure_position(run):
    fig = Figure(figsize=(10, 8))
    axes = fig.subplots(3, 1, sharex=True)
    for ax, c in zip(axes, ("x", "y", "z")):
        ax.plot(run.t, run.col("reference", f"{c}_d"), "r--", lw=1.2, label=f"reference {c}_d")
        ax.plot(run.t, run.col("state", c), "b-", lw=1.0, label=f"position {c}")
        ax.set_ylabel(run.label("state", c))
        ax.grid(True, alpha=0.4)
        ax.legend(loc="best")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Position against the reference\n{run.title()}")
    return fig, "x, y, z against their references x_d, y_d, z_d"


def figure_errors(run):
    e = position_error(run)
    fig = Figure(figsize=(10, 9.5))
    axes = fig.subplots(4, 1, sharex=True)
    for i, (ax, c) in enumerate(zip(axes, ("x", "y", "z"))):
        rms = np.sqrt(np.mean(e[:, i] ** 2)) if len(e) else float("nan")
        ax.plot(run.t, e[:, i], "k-", lw=0.9, label=f"e_{c} = {c}_d - {c} (RMS over the run {rms:.3g})")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel(f"e_{c} [{run.unit('state', c)}]")
        ax.grid(True, alpha=0.4)
        ax.legend(loc="best")
    norm = np.linalg.norm(e, axis=1)
    ax = axes[3]
    ax.semilogy(run.t, np.where(norm > 0, norm, np.nan), "k-", lw=0.9, label="|e| (3-D)")
    if run.window is not None:
        ax.axvspan(*run.window, color="tab:blue", alpha=0.08, label="metrics window")
    ax.set_ylabel(f"|e| [{run.unit('state', 'x')}]")
    ax.grid(True, which="both", alpha=0.4)
    ax.legend(loc="best")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Position error e = reference - position\n{run.title()}")
    return fig, "the position errors e_x, e_y, e_z = reference - position and the norm of e (log scale)"


def _signal_grid(run, key, shape, window=None, markers=False):
    """One panel per column of `key` (control or surface): the output grid as a line and,
    where the run recorded them, the accepted steps as a line with a marker on each step
    (markers=True: always; else up to MAX_MARKERS steps per panel)."""
    rows, cols = shape
    names = run.names(key)
    fig = Figure(figsize=(12, 2.9 * rows + 0.8))
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
    t = run.t
    grid = np.ones_like(t, bool) if window is None else (t >= window[0]) & (t <= window[1])
    steps = run.steps
    if steps is not None:
        ts = steps["t"]
        on = np.ones_like(ts, bool) if window is None else (ts >= window[0]) & (ts <= window[1])
    for i, ax in enumerate(axes.flat[:len(names)]):
        if steps is not None:
            k = int(on.sum())
            if markers or k <= MAX_MARKERS:
                ax.plot(ts[on], steps[key][on, i], "-", color="tab:orange", lw=0.6, marker=".", ms=3.5,
                        label=f"accepted steps ({k}, one marker each)")
            else:  # too dense to tell apart: a line (controls_zoom has the markers)
                ax.plot(ts[on], steps[key][on, i], "-", color="tab:orange", lw=0.7,
                        label=f"accepted steps ({k}; too dense for markers)")
        ax.plot(t[grid], getattr(run, key)[grid, i], "-", color="tab:blue", lw=0.9,
                label=f"output grid ({int(grid.sum())} samples)")
        ax.set_title(names[i])
        ax.set_ylabel(run.label(key, names[i]))
        ax.grid(True, alpha=0.4)
        ax.legend(loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    return fig, axes


def figure_controls(run):
    fig, _ = _signal_grid(run, "control", (2, 2))
    how = "output grid and every accepted step" if run.steps is not None else "output grid (no accepted steps recorded)"
    fig.suptitle(f"Control inputs U1..U4, {how}\n{run.title()}")
    return fig, f"control inputs U1..U4 on the {how}"


def figure_controls_zoom(run, zoom=None):
    a, b = zoom_window(run, zoom)
    fig, axes = _signal_grid(run, "control", (2, 2), window=(a, b), markers=True)
    for ax in axes.flat:
        ax.set_xlim(a, b)
    fig.suptitle(f"Control inputs U1..U4 on [{a:g}, {b:g}] s, a marker at every accepted step\n{run.title()}")
    return fig, f"control inputs U1..U4 on [{a:g}, {b:g}] s, a marker at every accepted step (steps/)"


def figure_surfaces(run):
    fig, _ = _signal_grid(run, "surface", (3, 2))
    how = "output grid and every accepted step" if run.steps is not None else "output grid (no accepted steps recorded)"
    fig.suptitle(f"Sliding surfaces S_j, {how}\n{run.title()}")
    return fig, f"the six sliding surfaces S_j on the {how}"


def sliding_intervals(times, kinds, t_end):
    """[(start, length)] from each entry into sliding (first or second order) to the next
    exit (or t_end)."""
    spans, start = [], None
    for tk, kk in zip(times, kinds):
        if kk in ENTERS:
            start = tk if start is None else start
        elif kk in LEAVES and start is not None:
            spans.append((start, tk - start))
            start = None
    if start is not None:
        spans.append((start, t_end - start))
    return spans


def figure_events(run):
    ev = run.events
    t_end = float(run.t[-1])
    time, chan, kind = ev[:, 0], ev[:, 1].astype(int), ev[:, 2].astype(int)
    style = {"cross": ("x", "tab:blue", 0.0), "enter_sliding": ("^", "tab:green", 0.2),
             "leave_sliding": ("v", "tab:red", -0.2), "enter_second_order": ("^", "tab:purple", 0.3),
             "leave_second_order": ("v", "tab:orange", -0.3)}
    fig = Figure(figsize=(12, 5))
    ax = fig.subplots()
    for c in range(len(CHANNELS)):
        sel = chan == c
        spans = sliding_intervals(time[sel], kind[sel], t_end)
        if spans:
            ax.broken_barh(spans, (c - 0.38, 0.76), color="0.85")
    for k, kname in enumerate(KINDS):
        marker, color, dy = style[kname]
        sel = kind == k
        if k > 2 and not sel.any():
            continue  # second-order sliding: super-twisting only
        ax.scatter(time[sel], chan[sel] + dy, marker=marker, color=color, s=22, lw=1,
                   label=f"{kname.replace('_', ' ')} ({int(sel.sum())})")
    ax.scatter([], [], marker="s", color="0.85", label="sliding on S_j = 0")
    ax.set_yticks(range(len(CHANNELS)), [f"S_{n}" for n in CHANNELS])
    ax.set_ylim(-0.7, len(CHANNELS) - 0.3)
    ax.set_xlim(float(run.t[0]), t_end)
    ax.set_xlabel("t [s]")
    ax.set_title(f"Switching events ({len(time)}), sliding shaded\n{run.title()}")
    ax.grid(True, axis="x", alpha=0.4)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=4)
    return fig, ("switching events per channel (cross / enter and leave sliding, first or second order), "
                 "sliding intervals shaded")


def figures(run, zoom=None):
    """[(stem, figure, caption)] of one run: matplotlib.figure.Figure objects of their own,
    not pyplot's (drawing never touches pyplot, its open figures or the backend)."""
    if len(run.t) == 0:
        raise PlotInputError(f"run '{run.name}' has no samples")
    makers = [("trajectory_3d", figure_trajectory), ("position", figure_position), ("errors", figure_errors),
              ("controls", figure_controls)]
    if run.steps is not None and len(run.steps["t"]):
        makers.append(("controls_zoom", lambda r: figure_controls_zoom(r, zoom)))
    makers.append(("surfaces", figure_surfaces))
    if run.events is not None:
        makers.append(("events", figure_events))
    out = []
    with matplotlib.rc_context(STYLE):
        for stem, make in makers:
            fig, caption = make(run)
            out.append((stem, fig, caption))
    return out


def save(run, out_dir, fmt="png", dpi=120, zoom=None):
    """Draws one run's figures into out_dir (created) with index.txt; the figure paths."""
    out_dir = pathlib.Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PlotInputError(f"{out_dir}: cannot make the figures folder ({exc.strerror or exc})") from None
    written, index = [], []
    for stem, fig, caption in figures(run, zoom):
        path = out_dir / f"{stem}.{fmt}"
        with matplotlib.rc_context(STYLE):
            fig.tight_layout()
            fig.savefig(path, dpi=dpi)
        written.append(path)
        index.append(f"{path.name}: {caption}")
    (out_dir / "index.txt").write_text("\n".join(index) + "\n")
    return written


def draw(source, out_dir, run_name=None, fmt="png", dpi=120, zoom=None):
    """Draws the figures of a run into out_dir; returns the figure paths.

    source: a results file's path (str or os.PathLike): its run run_name, or, without
    run_name, its one run into out_dir or each of its runs into out_dir/<name>/; or an
    object with a quadsim.Run's attributes, drawn into out_dir (run_name: the name in the
    titles, default its .name). Raises FileNotFoundError or PlotInputError (a ValueError)
    with a one-line message for input it cannot draw."""
    if isinstance(source, (str, os.PathLike)):
        runs = read_runs(source, run_name)
        if len(runs) == 1:
            return save(runs[0], out_dir, fmt, dpi, zoom)
        written = []
        for run in runs:
            written += save(run, pathlib.Path(out_dir) / run.name, fmt, dpi, zoom)
        return written
    return save(run_from_object(source, run_name), out_dir, fmt, dpi, zoom)


def main(argv=None):
    p = argparse.ArgumentParser(prog=SCRIPT, description=__doc__.split("\n")[0])
    p.add_argument("results", help="HDF5 results file with runs under /runs")
    p.add_argument("--run", help="the run to draw (default: the file's one run, or each run into DIR/<name>/)")
    p.add_argument("--out", required=True, help="folder for the figures (created)")
    p.add_argument("--zoom", nargs=2, type=float, metavar=("T0", "T1"),
                   help="window of controls_zoom in s (default: 1 s from the start of the metrics window)")
    p.add_argument("--format", default="png", help="image format (default png)")
    p.add_argument("--dpi", type=int, default=120, help="resolution (default 120)")
    args = p.parse_args(argv)
    matplotlib.use("Agg")  # the command line writes files only (draw() never needs a backend)
    if args.zoom is not None and not args.zoom[0] < args.zoom[1]:
        p.error(f"--zoom T0 T1 needs T0 < T1, got {args.zoom[0]:g} {args.zoom[1]:g}")
    try:
        runs = read_runs(args.results, args.run)
        for run in runs:
            out = pathlib.Path(args.out) if len(runs) == 1 else pathlib.Path(args.out) / run.name
            written = save(run, out, args.format, args.dpi, args.zoom)
            print(f"{SCRIPT}: wrote {len(written)} figures of /runs/{run.name} and index.txt to {out}")
    except (FileNotFoundError, PlotInputError) as exc:
        print(f"{SCRIPT}: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
