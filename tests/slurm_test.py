#!/usr/bin/python3
"""The cluster path under a real Slurm (docs/sweeps.md §5): a one-host cluster
(scripts/slurm_local.sh) runs experiments/slurm/sweep.sbatch

1. with two tasks (two MPI ranks): its table is the threaded run's, row for row;
2. with two tasks and a time limit shorter than the sweep: Slurm's SIGTERM ahead of the
   limit stops the sweep (rank 0 stops the other rank, keeps its rows, closes its file,
   and the job exits 143); the script requeues the job, which resumes until the sweep is
   complete: the same table again.

Where Slurm cannot start (not root, packages missing) the test says why in one line and
exits 77, which CTest reports as skipped (SKIP_RETURN_CODE), never as passed.

Usage: slurm_test.py BIN_DIR SOURCE_DIR WORK_DIR
"""
import os
import pathlib
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np

SKIP = 77

# The time-limited job's sweep: about 40 s of one core, longer than the latest its SIGTERM
# can come (asked for 59 s before a 1 min limit, at 1 s; slurmctld checks time limits
# every 30 s). The two-task job's: a few seconds.
SPECIFICATION_TEMPLATE = """[integrator]
name = "rk45"
[scenario]
t_final = 20.0
[sweep]
seed = 5
samples = {samples}
[sweep.random]
"uncertainty.mass_scale" = {{ distribution = "uniform", low = 0.8, high = 1.2 }}
"""


def run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)


def table(path):
    with h5py.File(path, "r") as f:
        s = f["sweep"]
        return {n: s[n][()] for n in s.attrs["columns"].split(",") if "wall" not in n}


def same_table(a, b):
    ta, tb = table(a), table(b)
    if list(ta) != list(tb):
        return f"columns differ: {list(ta)} / {list(tb)}"
    for name in ta:
        x, y = ta[name], tb[name]
        same = np.array_equal(x, y, equal_nan=True) if x.dtype.kind == "f" else np.array_equal(x, y)
        if not same:
            return f"column {name} differs"
    return None


def wait_for_job(job, env, timeout):
    """Waits until the job has left the queue for good; returns its last state and its
    restarts. Slurm holds a requeued batch job for its credential's lifetime before it may
    start again (scripts/slurm_local.sh sets 10 s; starting it earlier by hand makes it
    fail with "Job credential revoked")."""
    start = time.time()
    state = ""
    while time.time() - start < timeout:
        p = run(["scontrol", "-o", "show", "job", job], env=env)
        fields = dict(kv.split("=", 1) for kv in p.stdout.split() if "=" in kv)
        state = fields.get("JobState", "")
        if state in ("COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY"):
            return state, int(fields.get("Restarts", "0"))
        time.sleep(1)
    return f"still {state} after {timeout} s", 0


def main():
    bin_dir, source, work = (pathlib.Path(a).resolve() for a in sys.argv[1:4])
    work.mkdir(parents=True, exist_ok=True)
    # What an earlier run of this test left (complete outputs would make the jobs find
    # nothing to do); the cluster folder is the script's to reuse.
    for old in work.iterdir():
        if old.is_file() or (old.is_dir() and old.name.endswith(".kept")):
            shutil.rmtree(old) if old.is_dir() else old.unlink()
    cluster = work / "cluster"
    started = run(["bash", source / "scripts/slurm_local.sh", "start", cluster])
    if started.returncode == 3:
        print("SKIPPED: " + started.stderr.strip().splitlines()[-1])
        return SKIP
    if started.returncode != 0:
        print(f"slurm_local.sh failed ({started.returncode}): {started.stderr}")
        return 1
    env = {**os.environ, "SLURM_CONF": str(cluster / "slurm.conf"), "QUADSIM_BIN": str(bin_dir)}
    try:
        specs, threaded = {}, {}
        # The long sweep: about 45 s of this machine's work at the rate the small one
        # shows. Slurm stops a job with a one-minute limit at its first 30-second check
        # (0 to 30 s in) and then every 30 s, and Slurm 22.05 requeues a batch job at most
        # 5 times: 45 s is stopped at least once and needs at most 3 stops even at half
        # the rate, where a fixed size would be too short on a fast machine or need more
        # than 5 requeues on a loaded one.
        for name in ("small", "long"):
            if name == "small":
                samples = 1500
            else:
                samples = int(max(3000, 45.0 * 1500 / small_seconds))
            specs[name] = work / f"{name}.toml"
            specs[name].write_text(SPECIFICATION_TEMPLATE.format(samples=samples))
            threaded[name] = work / f"threaded_{name}.h5"
            started_at = time.monotonic()
            p = run([bin_dir / "sweep", specs[name], "--out", threaded[name], "--overwrite", "--threads", "2", "-q"])
            if name == "small":
                small_seconds = max(1e-3, time.monotonic() - started_at)
            if p.returncode != 0:
                print("the threaded sweep failed: " + p.stdout + p.stderr)
                return 1
        print(f"the long sweep: {samples} runs (the small one took {small_seconds:.1f} s for 1500)")
        script = source / "experiments/slurm/sweep.sbatch"
        failures = []

        # 1. Two tasks: two MPI ranks of one thread.
        two = work / "two_tasks.h5"
        p = run(["sbatch", "--parsable", "--ntasks=2", "--cpus-per-task=1", "--ntasks-per-node=2",
                 f"--output={work}/two_tasks-%j.log", f"--chdir={work}", script, specs["small"], two], env=env)
        if p.returncode != 0:
            print("sbatch failed: " + p.stderr)
            return 1
        job = p.stdout.strip().split(";")[0]
        state, _ = wait_for_job(job, env, 600)
        log = (work / f"two_tasks-{job}.log").read_text() if (work / f"two_tasks-{job}.log").exists() else ""
        if state != "COMPLETED":
            failures.append(f"two tasks: job {job} ended {state}:\n{log}")
        elif "+ 1 on other ranks" not in log:
            failures.append(f"two tasks: the log shows no second rank:\n{log}")
        elif (why := same_table(threaded["small"], two)) is not None:
            failures.append(f"two tasks: {why}")
        else:
            print(f"two tasks: job {job} COMPLETED, the table is the threaded run's")

        # 2. A time limit shorter than the sweep: SIGTERM ahead of it, requeue, resume.
        limited = work / "time_limited.h5"
        p = run(["sbatch", "--parsable", "--ntasks=2", "--cpus-per-task=1", "--ntasks-per-node=2", "--time=1", "--signal=B:TERM@59",
                 f"--output={work}/time_limited-%j.log", "--open-mode=append", f"--chdir={work}", script,
                 specs["long"], limited], env=env)
        if p.returncode != 0:
            print("sbatch failed: " + p.stderr)
            return 1
        job = p.stdout.strip().split(";")[0]
        state, restarts = wait_for_job(job, env, 900)
        log_path = work / f"time_limited-{job}.log"
        log = log_path.read_text() if log_path.exists() else ""
        if state != "COMPLETED":
            failures.append(f"time limit: job {job} ended {state}:\n{log}")
        elif "stopped by SIGTERM" not in log or restarts < 1:
            failures.append(f"time limit: the job was not stopped and requeued (restarts {restarts}):\n{log}")
        elif "sweep: stopped by SIGTERM after" not in log or "(mpirun exit 143)" not in log:
            # The sweep's own line (rank 0 kept its rows and closed its file, the other
            # rank stopped with it) and the job's exit code.
            failures.append(f"time limit: the sweep did not stop itself and exit 143:\n{log}")
        elif (why := same_table(threaded["long"], limited)) is not None:
            failures.append(f"time limit: {why}")
        else:
            print(f"time limit: job {job} stopped by SIGTERM and requeued {restarts} time(s), resumed to the "
                  "threaded run's table")
        for f in failures:
            print("FAILED: " + f)
        return 1 if failures else 0
    finally:
        run(["bash", source / "scripts/slurm_local.sh", "stop", cluster])


if __name__ == "__main__":
    sys.exit(main())
