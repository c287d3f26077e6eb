#!/usr/bin/python3
"""Draw the figures of a chattering_study results file.

Usage:
    /usr/bin/python3 scripts/plot_chattering_study.py RESULTS.h5 --out FIGDIR [--format png] [--dpi 120]

A grid file (docs/results_format.md §5: /summary, /references, /zoom) gives
    chattering_heatmap      total variation of U2 per second on the accepted steps, per cell
    chattering_grid_share   the share of that variation the 0.01 s output grid shows
    error_heatmap           max abs(x - x_ref) in angles and positions against the reference
    chattering_zoom         U1 and U2 on the accepted steps of the zoom window (/zoom), a
                            marker on every step, one row of panels per cell on its own
                            scale, for cells that show integrator-made (sign in the RHS,
                            fixed step) against controller-made (sampled) chattering and
                            the exact solution, with each cell's TV of U2 on steps and grid
    deployment_tv_vs_rate   total variation of U1 per second on the accepted steps against
                            the sampling rate, explicit and implicit sampled sign (rk45
                            cells), with the event-mode and boundary-layer values
    implicit_zoom_100Hz     U1 on the accepted steps of the zoom window at 100 Hz, explicit
                            against implicit
An --accuracy-orders file (/accuracy_orders) gives
    accuracy_orders         max abs S and S_dot against the sampling period, log-log, with
                            the fitted slopes and Levant's, explicit and implicit schemes
Every number drawn is in the file. FIGDIR/index.txt lists the figures with a caption.
Bad input (a missing file, one that is not HDF5 or not chattering_study's) is one line on
stderr and exit code 2.
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # non-interactive: files only
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # plot_common.py beside this file, also when loaded by path
import plot_common  # noqa: E402
from plot_common import open_or_fail  # noqa: E402


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def strings(ds):
    return [text(v) for v in ds[()]]


def fail(message):
    plot_common.fail("plot_chattering_study.py", message)


class Figures:
    def __init__(self, out, fmt, dpi, meta):
        self.out, self.fmt, self.dpi, self.meta = out, fmt, dpi, meta
        self.index = []
        try:
            os.makedirs(out, exist_ok=True)
        except OSError as exc:
            fail(f"{out}: cannot make the figures folder ({exc.strerror or exc})")

    def save(self, fig, name, caption):
        fig.text(0.99, 0.005, f"quadsim {self.meta['engine_version']} {self.meta['git_commit']}",
                 ha="right", va="bottom", fontsize=6, color="0.5")
        path = os.path.join(self.out, f"{name}.{self.fmt}")
        fig.savefig(path, dpi=self.dpi, bbox_inches="tight")
        plt.close(fig)
        self.index.append((f"{name}.{self.fmt}", caption))

    def write_index(self):
        with open(os.path.join(self.out, "index.txt"), "a") as f:
            for name, caption in self.index:
                f.write(f"{name}: {caption}\n")


def grid_of(summary, values):
    """Rows: law x treatment in file order; columns: integrators in file order."""
    laws = list(dict.fromkeys(strings(summary["reaching_law"])))
    treatments = list(dict.fromkeys(strings(summary["treatment"])))
    integrators = list(dict.fromkeys(strings(summary["integrator"])))
    rows = [(l, t) for l in laws for t in treatments]
    cell_law, cell_tr, cell_int = (strings(summary[k]) for k in ("reaching_law", "treatment", "integrator"))
    codes = summary["status_code"][()]
    m = np.full((len(rows), len(integrators)), np.nan)
    notes = [["" for _ in integrators] for _ in rows]
    for i, v in enumerate(values):
        r, c = rows.index((cell_law[i], cell_tr[i])), integrators.index(cell_int[i])
        m[r, c] = v
        if codes[i] != 0:
            notes[r][c] = STATUS_SHORT.get(int(codes[i]), f"status {codes[i]}")
    return rows, integrators, m, notes


# docs/results_format.md §4 status codes, as short cell labels.
STATUS_SHORT = {1: "steps", 2: "underflow", 3: "NaN", 4: "solver", 5: "rate", 6: "Zeno", 8: "time"}


def heatmap(figs, summary, values, name, title, label, caption, log=True):
    rows, integrators, m, notes = grid_of(summary, values)
    fig, ax = plt.subplots(figsize=(2.0 + 1.1 * len(integrators), 1.2 + 0.28 * len(rows)))
    finite = m[np.isfinite(m) & (m > 0)] if log else m[np.isfinite(m)]
    norm = None
    if log and finite.size:
        norm = mcolors.LogNorm(vmin=finite.min(), vmax=finite.max())
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("0.85")
    shown = np.where(m > 0, m, np.nan) if log else m
    im = ax.imshow(np.ma.masked_invalid(shown), aspect="auto", cmap=cmap, norm=norm)
    for r in range(len(rows)):
        for c in range(len(integrators)):
            v = m[r, c]
            note = notes[r][c]
            label_text = note if note else (f"{v:.2g}" if np.isfinite(v) else "-")
            ax.text(c, r, label_text, ha="center", va="center", fontsize=6,
                    color="k" if not np.isfinite(v) or note else "w")
    ax.set_xticks(range(len(integrators)))
    ax.set_xticklabels(integrators, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([f"{l} / {t}" for l, t in rows], fontsize=7)
    ax.set_title(title, fontsize=10)
    fig.colorbar(im, ax=ax, label=label)
    figs.save(fig, name, caption)


ZOOM_CELLS = (  # (law, treatment, integrator, label)
    ("nominal", "sign", "rk4_h1e-3", "sign in the RHS, rk4 h = 1e-3 (integrator-made)"),
    ("nominal", "sign", "rk4_h1e-4", "sign in the RHS, rk4 h = 1e-4 (integrator-made)"),
    ("nominal", "sampled_1kHz", "rk45", "sign sampled at 1 kHz (controller-made)"),
    ("nominal", "sign_event", "cvode_bdf", "sign, event mode (exact Filippov solution)"),
    ("nominal", "tanh_1e-2", "cvode_bdf", "tanh, eps = 1e-2"),
    ("super_twisting", "sampled_1kHz", "rk45", "super-twisting sampled at 1 kHz"),
)


def zoom_cells(f):
    """[(path, label)] of the zoom cells to draw: those of ZOOM_CELLS the file has with
    rows, else the first four cells with rows."""
    available = []
    for law, tr, integ, label in ZOOM_CELLS:
        path = f"zoom/{law}/{tr}/{integ}"
        if path in f and f[path]["t"].shape[0] > 1:
            available.append((path, label))
    if not available:
        # Whatever the file holds: the first cells with rows.
        for law in f["zoom"]:
            for tr in f["zoom"][law]:
                for integ in f["zoom"][law][tr]:
                    path = f"zoom/{law}/{tr}/{integ}"
                    if f[path]["t"].shape[0] > 1 and len(available) < 4:
                        available.append((path, f"{law} / {tr} / {integ}"))
    return available


def zoom_figure(figs, f):
    """U1 and U2 of each zoom cell on its accepted steps (/zoom: the steps' rows, not the
    output grid), one row of panels per cell on its own scale, a marker on every step:
    the integrator-made chattering of a sign in the RHS is a few hundredths of a newton,
    the controller-made one of a sampled sign tenths, so a shared axis would flatten the
    former into a smooth line."""
    available = zoom_cells(f)
    if not available:
        return None
    window = f.attrs.get("study.zoom_window", None)
    tv = {}
    if "summary" in f:
        s = f["summary"]
        for cell, steps, grid, w in zip(strings(s["cell"]), s["tv_U_steps"][()][:, 1], s["tv_U_grid"][()][:, 1],
                                        s["window"][()]):
            tv[cell] = (steps, grid, w)
    fig, axes = plt.subplots(len(available), 2, figsize=(12, 1.9 * len(available) + 1.3), sharex=True, squeeze=False)
    for k, (path, label) in enumerate(available):
        g = f[path]
        t, u = g["t"][()], g["control"][()]
        for ax, col in zip(axes[k], (0, 1)):
            ax.plot(t, u[:, col], "-", lw=0.6, marker=".", ms=3.5, color=f"C{k}")
            ax.grid(True, alpha=0.4)
            ax.tick_params(labelsize=8)
            ax.set_ylabel(("U1 [N]", "U2 [N]")[col], fontsize=8)
        axes[k][0].set_title(f"{label}: {len(t)} accepted steps", fontsize=9, loc="left")
        cell = path[len("zoom/"):]
        if cell in tv and np.isfinite(tv[cell][0]):
            steps, grid, w = tv[cell]
            axes[k][1].set_title(f"TV of U2 per second on [{w[0]:g}, {w[1]:g}] s: {steps:.3g} N/s on the steps, "
                                 f"{grid:.3g} N/s on the 0.01 s grid", fontsize=9, loc="left")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
        if window is not None:
            ax.set_xlim(float(window[0]), float(window[1]))
    span = f", {window[0]:g}-{window[1]:g} s" if window is not None else ""
    fig.suptitle(f"U1 and U2 on the accepted steps{span}: a marker on every step, each panel on its own scale",
                 fontsize=11)
    fig.tight_layout()
    figs.save(fig, "chattering_zoom",
              "U1 and U2 on every accepted step of the zoom window (a marker each, one row per cell on its own "
              "scale): integrator-made against controller-made chattering")
    return fig


RATES = (("100Hz", 100.0), ("1kHz", 1e3), ("10kHz", 1e4))


def deployment_figure(figs, f):
    """What to deploy (docs/model.md §15.5): TV of U1 on the accepted steps against the
    sampling rate, explicit against implicit sign, per law, with the event-mode value (the
    exact continuous-time solution) as a line; rk45 cells, cvode_bdf for event mode."""
    s = f["summary"]
    cells = dict(zip(strings(s["cell"]), s["tv_U_steps"][()][:, 0]))
    laws = [law for law in dict.fromkeys(strings(s["reaching_law"]))
            if any(f"{law}/sampled_implicit_{r}/rk45" in cells for r, _ in RATES)]
    if not laws:
        return
    fig, axes = plt.subplots(1, len(laws), figsize=(4.6 * len(laws), 4.0), squeeze=False)
    for ax, law in zip(axes[0], laws):
        for prefix, label, marker in (("sampled", "explicit: sw = sign(S_k)", "o"),
                                      ("sampled_implicit", "implicit: sw in Sgn(S_(k+1))", "s")):
            pts = [(rate, cells[f"{law}/{prefix}_{r}/rk45"]) for r, rate in RATES if f"{law}/{prefix}_{r}/rk45" in cells]
            if pts:
                ax.loglog(*zip(*pts), marker=marker, label=label)
        event = cells.get(f"{law}/sign_event/cvode_bdf", np.nan)
        if np.isfinite(event) and event > 0:
            ax.axhline(event, color="k", ls="--", lw=1, label=f"event mode (exact): {event:.3g} N/s")
        for treatment, ls in (("tanh_1e-2", ":"), ("sat_1e-2", "-.")):
            v = cells.get(f"{law}/{treatment}/cvode_bdf", np.nan)
            if np.isfinite(v) and v > 0:
                ax.axhline(v, color="0.5", ls=ls, lw=1, label=f"{treatment.replace('_', ' eps ')}: {v:.3g} N/s")
        ax.set_title(law, fontsize=10)
        ax.set_xlabel("sampling rate [Hz]")
        ax.set_ylabel("TV of U1 per second, accepted steps [N/s]")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("What to deploy: the sampled sign, explicit against implicit, and the continuous-time values",
                 fontsize=10)
    fig.tight_layout()
    figs.save(fig, "deployment_tv_vs_rate",
              "total variation of U1 per second on the accepted steps against the sampling rate, explicit and "
              "implicit sampled sign (rk45), with event mode's and the boundary layers' values (cvode_bdf)")


def implicit_zoom_figure(figs, f):
    """U1 on the accepted steps of the zoom window at 100 Hz: explicit against implicit,
    each law a row, one axis per row (the implicit U1 moves by far less)."""
    rows = []
    for law in ("nominal", "adaptive_integral", "super_twisting"):
        pair = [f"zoom/{law}/{tr}_100Hz/rk45" for tr in ("sampled", "sampled_implicit")]
        if all(p in f and f[p]["t"].shape[0] > 1 for p in pair):
            rows.append((law, pair))
    if not rows:
        return
    fig, axes = plt.subplots(len(rows), 1, figsize=(10, 2.3 * len(rows) + 1.0), sharex=True, squeeze=False)
    for ax, (law, pair) in zip(axes[:, 0], rows):
        for path, label, color in zip(pair, ("explicit", "implicit"), ("tab:blue", "tab:orange")):
            g = f[path]
            ax.plot(g["t"][()], g["control"][()][:, 0], "-", lw=0.7, marker=".", ms=3.5, color=color,
                    label=f"{label} ({g['t'].shape[0]} accepted steps)")
        ax.set_ylabel("U1 [N]", fontsize=8)
        ax.set_title(f"{law}, sign sampled at 100 Hz", fontsize=9, loc="left")
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    figs.save(fig, "implicit_zoom_100Hz",
              "U1 on every accepted step of the zoom window at 100 Hz, explicit against implicit sampled sign (rk45)")


def accuracy_figure(figs, f):
    group = f["accuracy_orders"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    # explicit schemes solid, implicit ones dashed (docs/model.md §15.5); S_psi dotted
    series = (("nominal", "o", "tab:blue", "-"), ("super_twisting", "s", "tab:red", "-"),
              ("nominal_implicit", "o", "tab:cyan", "--"), ("super_twisting_implicit", "s", "tab:orange", "--"))
    for label, marker, color, ls in series:
        if label not in group:
            continue
        g = group[label]
        tau = g["tau"][()]
        for ax, (key, attr) in zip(axes, (("S_z", "order_S_z"), ("S_z_dot", "order_S_z_dot"))):
            y = g[key][()]
            theory = g.attrs["theory_S"] if key == "S_z" else g.attrs["theory_S_dot"]
            ax.loglog(tau, y, marker=marker, color=color, ls=ls,
                      label=f"{label}: slope {g.attrs[attr]:.2f} (Levant {theory:g})")
        ys = g["S_psi"][()]
        axes[0].loglog(tau, ys, marker=marker, color=color, ls=":", alpha=0.7,
                       label=f"{label} S_psi: slope {g.attrs['order_S_psi']:.2f}")
    for ax, what in zip(axes, ("max abs S_z [m/s]", "max abs S_z_dot [m/s^2]")):
        ax.set_xlabel("sampling period tau [s]")
        ax.set_ylabel(what)
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    window = group[list(group)[0]].attrs.get("window", [float("nan")] * 2)
    fig.suptitle(f"Sliding accuracy under sampling (steady state {window[0]:g}-{window[1]:g} s)", fontsize=10)
    figs.save(fig, "accuracy_orders", "max abs S and S_dot against the sampling period, with fitted and Levant's slopes")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", help="HDF5 file of chattering_study")
    p.add_argument("--out", required=True, help="folder for the figures (created)")
    p.add_argument("--format", default="png")
    p.add_argument("--dpi", type=int, default=120)
    args = p.parse_args()
    f = open_or_fail("plot_chattering_study.py", args.results)
    with f:
        if text(f.attrs.get("program", "")) != "chattering_study":
            fail(f"{args.results}: not written by chattering_study (program: {text(f.attrs.get('program', 'none'))})")
        if "summary" not in f and "accuracy_orders" not in f:
            fail(f"{args.results}: no /summary or /accuracy_orders group")
        meta = {k: text(f.attrs.get(k, "?")) for k in ("engine_version", "git_commit")}
        figs = Figures(args.out, args.format, args.dpi, meta)
        if "summary" in f:
            s = f["summary"]
            tv_steps, tv_grid = s["tv_U_steps"][()][:, 1], s["tv_U_grid"][()][:, 1]
            heatmap(figs, s, tv_steps, "chattering_heatmap", "Chattering: total variation of U2 per second, accepted steps",
                    "TV U2 [N/s]", "total variation of U2 per second on every accepted step, per cell")
            with np.errstate(invalid="ignore", divide="ignore"):
                share = tv_grid / tv_steps
            heatmap(figs, s, share, "chattering_grid_share", "Share of the chattering the 0.01 s grid shows (TV U2 grid / steps)",
                    "grid / steps", "what the output grid shows of the accepted steps' total variation of U2", log=False)
            heatmap(figs, s, s["error_angles_positions"][()], "error_heatmap",
                    "Error against the reference: max abs(x - x_ref), angles and positions",
                    "max error [rad, m]", "max over the run of abs(x - x_ref) in angles and positions, per cell")
            deployment_figure(figs, f)
            if "zoom" in f:
                zoom_figure(figs, f)
                implicit_zoom_figure(figs, f)
        if "accuracy_orders" in f:
            accuracy_figure(figs, f)
        figs.write_index()
    print(f"wrote {len(figs.index)} figures to {args.out}")


if __name__ == "__main__":
    main()
