#!/usr/bin/env bash
# The shield's decision time of ieee118's 1e-3 runs (the learning rate the training episodes choose once
# safe mode's reconnection is checked): ../loading-ieee118/bench.sh's protocol on seed 0 of run.sh's
# ieee118-1e-3 runs.  From the repository root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O=experiments/reconnect-check-bench
mkdir -p $O
$PY scripts/bench_step.py --env ieee118 --steps 150 --states 12 --slow-states 2 --repeats 3 --out $O/ieee118 \
  --shield 16 --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
  --run experiments/reconnect-check/ieee118-1e-3/runs/safety-sac+teacher+loading/seed-0 | tee $O-ieee118.txt
