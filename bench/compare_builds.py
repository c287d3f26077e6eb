#!/usr/bin/python3
"""Runs the same configurations with two builds' `simulate` and compares the results files
dataset by dataset (every value of every dataset, the events, the status and the
statistics that count work), so that a change meant to keep the results can show it did.

    /usr/bin/python3 bench/compare_builds.py OLD_BIN_DIR NEW_BIN_DIR [--only NAME ...] [--keep DIR]

Prints one line per configuration: "identical", or the datasets that differ with their
largest absolute difference (a coordinate of docs/results_format.md §8 that only the new
build writes, such as the column names of a build that adds them, is not a difference:
every dataset both files hold is compared), and for event-mode runs whether the events (channel, kind)
are the same and how far their times moved. Exits 1 when a configuration differs.
The configurations: the paper scenario's defaults with each integrator, event mode with
each integrator, and ten more that cover every reaching law, actuator, the sampled
controller, super-twisting, the envelope and the analytic Jacobian (with --record-steps
where the accepted steps matter).
"""

import argparse
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

EVENT = ["controller.switching_mode=event", "controller.switching=sign"]
INTEGRATORS = ["cvode_bdf", "cvode_adams", "rk45", "rk4"]

CONFIGURATIONS = {}
for name in INTEGRATORS:
    CONFIGURATIONS[f"paper_{name}"] = ([f"integrator.name={name}"], True)
for name in INTEGRATORS:
    CONFIGURATIONS[f"event_{name}"] = ([f"integrator.name={name}"] + EVENT, True)
CONFIGURATIONS.update({
    "adaptive_integral_sat_bdf": (["controller.reaching_law=adaptive_integral", "controller.switching=sat"], False),
    "adaptive_saturated_rk45": (["controller.reaching_law=adaptive", "vehicle.actuator=saturated",
                                 "integrator.name=rk45"], False),
    "adaptive_offset_dc_motor_bdf": (["controller.reaching_law=adaptive_offset", "vehicle.actuator=dc_motor"], False),
    "super_twisting_rk45": (["controller.reaching_law=super_twisting", "integrator.name=rk45"], True),
    "sampled_1khz_bdf": (["controller.sample_rate=1000"], True),
    "sampled_100hz_super_twisting_rk4": (["controller.sample_rate=100", "controller.reaching_law=super_twisting",
                                         "controller.switching=sign", "integrator.name=rk4"], True),
    "event_envelope_rk45": (["integrator.name=rk45", "envelope.position_error_max=0.05"] + EVENT, False),
    "analytic_jacobian_odd_bdf": (["integrator.jacobian=analytic", "vehicle.friction=odd",
                                   "controller.reaching_law=adaptive_integral"], True),
})

# Statistics that count work; wall time is the clock's.
COUNTERS = ["steps", "rejected_steps", "rhs_evals", "jacobian_evals", "nonlinear_iterations",
            "nonlinear_convergence_failures", "root_evals", "events"]


def run(bin_dir, name, sets, record_steps, folder):
    out = os.path.join(folder, f"{name}.h5")
    cmd = [os.path.join(bin_dir, "simulate"), "-q", "--overwrite", "--out", out]
    for s in sets:
        cmd += ["--set", s]
    if record_steps:
        cmd.append("--record-steps")
    subprocess.run(cmd, check=False)
    return out


def datasets(group, prefix=""):
    found = {}
    for key, item in group.items():
        if isinstance(item, h5py.Dataset):
            found[prefix + key] = item[()]
        else:
            found.update(datasets(item, prefix + key + "/"))
    return found


def coordinates(group, prefix=""):
    """The coordinates below a run group (docs/results_format.md §8): its dimension scales
    and the datasets named by a `coordinates` attribute."""
    found = set()
    for key, item in group.items():
        if isinstance(item, h5py.Dataset):
            if item.attrs.get("CLASS") == b"DIMENSION_SCALE":
                found.add(prefix + key)
            found.update(prefix + name for name in str(item.attrs.get("coordinates", "")).split())
        else:
            found |= coordinates(item, prefix + key + "/")
    return found


def compare(old_path, new_path):
    differences = []
    with h5py.File(old_path, "r") as old, h5py.File(new_path, "r") as new:
        a, b = old["runs/run"], new["runs/run"]
        da, db = datasets(a), datasets(b)
        added = coordinates(b) - set(da)  # metadata the old build does not write
        for key in sorted((set(da) | set(db)) - added):
            if key not in da or key not in db:
                differences.append(f"{key} only in {'new' if key in db else 'old'}")
                continue
            x, y = da[key], db[key]
            if x.shape != y.shape:
                differences.append(f"{key} shape {x.shape} -> {y.shape}")
            elif x.dtype.kind == "f" and not np.array_equal(x, y, equal_nan=True):
                differences.append(f"{key} max |diff| {np.nanmax(np.abs(x - y)):.3g}")
            elif x.dtype.kind != "f" and not np.array_equal(x, y):
                differences.append(f"{key} differs")
        for attr in ["status"] + COUNTERS:
            va, vb = a.attrs.get(attr), b.attrs.get(attr)
            if va is None and vb is None:
                continue
            if isinstance(va, bytes):
                va = va.decode()
            if isinstance(vb, bytes):
                vb = vb.decode()
            if str(va) != str(vb):
                differences.append(f"{attr} {va} -> {vb}")
        events = ""
        if "events" in a and "events" in b:
            ea, eb = a["events"][()], b["events"][()]
            same = ea.shape == eb.shape and np.array_equal(ea[:, 1:], eb[:, 1:])
            moved = np.max(np.abs(ea[:, 0] - eb[:, 0])) if same and len(ea) else 0.0
            events = f"; {len(ea)} events, decisions {'the same' if same else 'DIFFERENT'}" + (
                f", times moved <= {moved:.2g} s" if same else "")
    return differences, events


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("old", help="folder of the old build's binaries (build/bin of it)")
    parser.add_argument("new", help="folder of the new build's binaries")
    parser.add_argument("--only", nargs="*", help="configurations to run (default: all)")
    parser.add_argument("--keep", help="keep the files in this folder")
    args = parser.parse_args()
    for folder in (args.old, args.new):
        if not os.access(os.path.join(folder, "simulate"), os.X_OK):
            print(f"compare_builds: {folder}/simulate is not an executable", file=sys.stderr)
            return 2
    names = args.only or list(CONFIGURATIONS)
    unknown = [n for n in names if n not in CONFIGURATIONS]
    if unknown:
        print(f"compare_builds: unknown configuration {unknown[0]}; valid: {', '.join(CONFIGURATIONS)}",
              file=sys.stderr)
        return 2
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        base = args.keep or tmp
        for label in ("old", "new"):
            os.makedirs(os.path.join(base, label), exist_ok=True)
        for name in names:
            sets, record_steps = CONFIGURATIONS[name]
            old = run(args.old, name, sets, record_steps, os.path.join(base, "old"))
            new = run(args.new, name, sets, record_steps, os.path.join(base, "new"))
            differences, events = compare(old, new)
            failed += bool(differences)
            print(f"{name:34s} {'identical' if not differences else 'DIFFERS: ' + '; '.join(differences)}{events}")
    print(f"{len(names) - failed} of {len(names)} configurations identical")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
