#!/usr/bin/env python3
"""quadsim from Python in a few lines: configure the paper scenario, simulate it with two
reaching laws, compare them, and plot the tracking error and the controls.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/quickstart.py [--out DIR]

(or without PYTHONPATH after cmake --install, when the install prefix's
lib/python3.X/dist-packages is on Python's path). Writes DIR/quickstart.png and
DIR/quickstart.h5 (default DIR: results/quickstart).
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402

import quadsim  # noqa: E402

LAWS = ("nominal", "adaptive_integral")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/quickstart", help="output folder (created)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    base = quadsim.Config()  # the paper scenario: helix, 2 sin t disturbance, 20 s
    runs = {}
    for law in LAWS:
        config = base.copy()
        config.set("controller.reaching_law", law)
        runs[law] = quadsim.simulate(config)

    print(f"{'reaching law':<18} {'status':<6} {'RMS |e| (m)':>12} {'max |e| (m)':>12} "
          f"{'TV U2 (N/s)':>12} {'steps':>7}")
    for law, run in runs.items():
        m = run.metrics  # on [10, 20] s, as the results files' metrics.* attributes
        print(f"{law:<18} {run.status.name:<6} {m['rms_position_error']:>12.3e} {m['max_position_error']:>12.3e} "
              f"{m['tv_U2']:>12.3g} {run.stats['steps']:>7}")

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 8))
    for law, run in runs.items():
        # |e|, e = (x_d, y_d, z_d) - (x, y, z) (run.position_error()); the controls by name.
        axes[0].plot(run.t, run.error_norm(), label=law, lw=0.8)
        axes[1].plot(run.t, run["U1"], label=law, lw=0.6)
        axes[2].plot(run.t, run["U2"], label=law, lw=0.6)
    axes[0].set_ylabel("|e| (m)")
    axes[0].set_yscale("log")
    axes[1].set_ylabel("U1 (N)")
    axes[2].set_ylabel("U2 (N)")
    axes[2].set_xlabel("t (s)")
    axes[0].set_title("Paper scenario, tanh boundary layer: tracking error and controls")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    figure = os.path.join(args.out, "quickstart.png")
    fig.savefig(figure, dpi=110)

    results = os.path.join(args.out, "quickstart.h5")
    quadsim.save(results, runs, overwrite=True)  # the layout of docs/results_format.md
    print(f"wrote {figure} and {results}")


if __name__ == "__main__":
    main()
