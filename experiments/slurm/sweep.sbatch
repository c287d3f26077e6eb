#!/bin/bash
# A sweep on a Slurm cluster (docs/sweeps.md §5): one MPI rank per task (by default one
# task per node), every core of its task a worker thread; rank 0 writes the results file.
# With --resume a requeued or time-limited job continues where the previous one stopped:
# ahead of its time limit Slurm sends SIGTERM (--signal below), the sweep flushes its rows
# and stops, and the script requeues the job, which then resumes; submitting the same
# command again does the same.
#
#   sbatch --nodes=4 experiments/slurm/sweep.sbatch experiments/configs/robustness.toml results/robustness.h5
#   sbatch --ntasks=2 --cpus-per-task=1 experiments/slurm/sweep.sbatch SWEEP.toml OUT.h5   # two ranks on one node
#
# Needs a build with MPI (scripts/install_deps.sh installs libopenmpi-dev and openmpi-bin;
# CMake then builds sweep with MPI) on a file system every node sees; QUADSIM_BIN names
# the folder of the binaries (default: build/bin of the submission folder).
# tests/slurm_test.py runs it on a one-host cluster (scripts/slurm_local.sh).
#SBATCH --job-name=quadsim-sweep
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --signal=B:TERM@120
#SBATCH --output=quadsim-sweep-%j.log

set -uo pipefail
spec=${1:?usage: sbatch experiments/slurm/sweep.sbatch SWEEP.toml OUT.h5}
out=${2:?usage: sbatch experiments/slurm/sweep.sbatch SWEEP.toml OUT.h5}
bin=${QUADSIM_BIN:-build/bin}

mpi=(--bind-to none)
if [ "$(id -u)" -eq 0 ]; then mpi+=(--allow-run-as-root); fi
echo "quadsim-sweep: job ${SLURM_JOB_ID:-?} (restart ${SLURM_RESTART_COUNT:-0}): ${SLURM_NTASKS:-1} rank(s) x ${SLURM_CPUS_PER_TASK:-1} thread(s)"

# SIGTERM to this script (Slurm's, ahead of the time limit) goes on to the ranks mpirun
# started on this host, rank 0 among them: rank 0 stops starting runs, stops the other
# ranks (wherever they are), keeps every finished row, closes its file and says so; every
# rank ends normally and mpirun exits with 143. (SIGTERM to mpirun itself makes Open MPI
# kill the ranks a second later, before rank 0 may have closed the file, and exit 1.)
mpirun "${mpi[@]}" "$bin/sweep" "$spec" --out "$out" --resume --threads "${SLURM_CPUS_PER_TASK:-1}" &
pid=$!
stopped=0
trap 'stopped=1; pkill -TERM -P "$pid" 2>/dev/null || kill -TERM "$pid" 2>/dev/null' TERM
wait "$pid"
status=$?
if [ "$stopped" -eq 1 ]; then
  wait "$pid"  # the sweep's own exit, after the signal interrupted the first wait
  status=$?
fi
if [ "$stopped" -eq 1 ] && [ -n "${SLURM_JOB_ID:-}" ]; then
  # Slurm caps the requeues of a batch job (5 in Slurm 22.05; MaxBatchRequeue in the
  # slurm.conf of later versions): beyond it, the same sbatch command resumes the sweep.
  # (Said first: the requeue ends this script.)
  echo "quadsim-sweep: stopped by SIGTERM ahead of the time limit (mpirun exit $status): requeued, it resumes"
  scontrol requeue "$SLURM_JOB_ID" ||
    echo "quadsim-sweep: Slurm refused the requeue (MaxBatchRequeue?): submit the same sbatch command again" \
         "to resume the sweep in $out"
fi
exit "$status"
