#!/usr/bin/env bash
# The shield's decision time on ieee118 with the loading critic ranking its candidates (issue #12's
# time bars): ../loading-ieee36/bench.sh's warm, interleaved protocol (3 rounds) with
# ../direct-lookahead/run.sh's ieee118 states (150 steps, 12 danger states), on seed 0 of this folder's
# runs, the shield as the compare ran it, the gate the runs' own (loading).  From the root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O=experiments/loading-bench
mkdir -p $O
$PY scripts/bench_step.py --env ieee118 --steps 150 --states 12 --slow-states 2 --repeats 3 --out $O/ieee118 \
  --shield 16 --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
  --run experiments/loading-ieee118/compare/runs/safety-sac+teacher+loading/seed-0 | tee $O-ieee118.txt
