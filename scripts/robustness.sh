#!/usr/bin/env bash
# The robustness study (docs/results.md §5, docs/sweeps.md §7): set-up, build, the sweep of
# experiments/configs/robustness.toml into results/robustness.h5, then its figures and
# tables (scripts/plot_robustness.py) into results/figures/. Run again, it continues an
# interrupted sweep (--resume) or, once complete, only draws the figures. Extra arguments
# go to sweep (e.g. --threads 4, or --overwrite to start again).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/build.sh"
cd "$root"
mkdir -p results
args=("$@")
case " ${args[*]-} " in
  *" --overwrite "*) ;;
  *) args+=(--resume) ;;
esac
build/bin/sweep experiments/configs/robustness.toml --out results/robustness.h5 "${args[@]}"
/usr/bin/python3 scripts/plot_robustness.py results/robustness.h5 --out results/figures
