#!/usr/bin/env bash
# The shield's decision time for the 1e-3 runs (issue #12's time bars): ../loading-ieee36/bench.sh's
# warm, interleaved protocol (3 rounds, ratios in one process) on seed 0 of run.sh's and
# run-neurips.sh's runs, each grid's shield as its compare ran it.  From the repository root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O=experiments/loading-lr-bench
$PY scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --repeats 3 --out $O/ieee36 \
  --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety \
  --shield-cost metric --run experiments/loading-lr-ieee36/compare/runs/safety-sac+teacher+loading/seed-0 \
  | tee $O-ieee36.txt
$PY scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --repeats 3 --out $O/ieee36-neurips \
  --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --run experiments/loading-lr-neurips/compare/runs/safety-sac+teacher+loading/seed-0 | tee $O-ieee36-neurips.txt
