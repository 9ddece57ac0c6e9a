#!/usr/bin/env bash
# The shield's decision time with the loading critic ranking its candidates (issue #12's time bars):
# ../direct-lookahead/run-3.sh's warm, interleaved protocol (3 rounds) on seed 0 of this folder's and
# ../loading-neurips/'s runs, each grid's shield as its compare ran it, the gate the runs' own
# (loading).  Ratios in one process, so a shared machine loads every agent alike.  From the root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O=experiments/loading-bench
$PY scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --repeats 3 --out $O/ieee36 \
  --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety \
  --shield-cost metric --run experiments/loading-ieee36/compare/runs/safety-sac+teacher+loading/seed-0 \
  | tee $O-ieee36.txt
$PY scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --repeats 3 --out $O/ieee36-neurips \
  --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --run experiments/loading-neurips/compare/runs/safety-sac+teacher+loading/seed-0 | tee $O-ieee36-neurips.txt
