#!/usr/bin/env bash
# Installs the Debian 12 packages quadsim needs, only those that are missing (clang,
# libclang-rt-14-dev and libomp-dev build the libFuzzer targets of scripts/fuzz.sh: Debian's
# SUNDIALS package configuration asks for OpenMP, which for clang is libomp-dev; munge,
# slurmctld, slurmd and slurm-client run the Slurm test's one-host cluster,
# scripts/slurm_local.sh, with a configuration, socket and ports of its own; procps gives
# experiments/slurm/sweep.sbatch its pkill, which the packages above pull in already;
# python3-xarray and python3-h5netcdf open the results files as labelled datasets,
# python3-tqdm draws Python's progress bars, hdf5-tools gives h5dump (docs/results_format.md
# shows it), and python3-nbclient, python3-nbformat and
# python3-ipykernel execute the getting-started notebook in the tests).
# Safe to run repeatedly; needs root (or sudo) the first time.
set -euo pipefail

packages=(
  g++ cmake make pkg-config git
  libsundials-dev libeigen3-dev libboost-dev libhdf5-dev
  libgtest-dev libbenchmark-dev libcli11-dev libtomlplusplus-dev
  libfmt-dev libspdlog-dev
  libopenmpi-dev openmpi-bin
  python3 python3-matplotlib python3-h5py python3-scipy python3-numpy
  python3-dev pybind11-dev python3-pytest python3-pandas
  python3-xarray python3-h5netcdf python3-tqdm hdf5-tools
  python3-nbclient python3-nbformat python3-ipykernel
  clang libclang-rt-14-dev libomp-dev
  munge slurmctld slurmd slurm-client procps
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} Debian packages present"
  exit 0
fi

echo "install_deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || { echo "install_deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
