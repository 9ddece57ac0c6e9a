#!/usr/bin/env bash
# The shield's decision time of ours+teacher+loading (issue #12's time bars): ../loading-ieee36/bench.sh's
# warm, interleaved protocol (3 rounds, ratios in one process) on seed 0 of run.sh's ieee36 runs (the
# run whose refiner accepted an answer), the shield as its compare ran it.  From the repository root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O=experiments/loading-ours-bench
$PY scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --repeats 3 --out $O/ieee36 \
  --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety \
  --shield-cost metric --run experiments/loading-ours/ieee36/runs/ours+teacher+loading/seed-0 \
  | tee $O-ieee36.txt
# ieee36-neurips (added after the ieee36 bench ran, before this one did): seed 0 of run.sh's runs there
$PY scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --repeats 3 --out $O/ieee36-neurips \
  --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --run experiments/loading-ours/ieee36-neurips/runs/ours+teacher+loading/seed-0 | tee $O-ieee36-neurips.txt
# ieee118 (added after the ieee36-neurips bench ran, before this one did): ../loading-ieee118/bench.sh's settings
$PY scripts/bench_step.py --env ieee118 --steps 150 --states 12 --slow-states 2 --repeats 3 --out $O/ieee118 \
  --shield 16 --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
  --run experiments/loading-ours/ieee118/runs/ours+teacher+loading/seed-0 | tee $O-ieee118.txt
