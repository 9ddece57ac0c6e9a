#!/usr/bin/env bash
# The direct look-ahead (magrid/grid/screening.py: ForecastGrid): what it saves the fast greedy expert
# and the shield, each timed with and without it on the same danger states in one process
# (scripts/bench_step.py), on the three grids, with each grid's shield as its parts-* ablation runs it
# (../parts-ieee36/run.sh, ../parts-ieee118/run.sh, ../parts-ieee36-neurips/run.sh) on that
# ablation's taught runs, seed 0.  The decisions do not change (tests/test_screening.py,
# tests/test_shield.py; README: whole held-out evaluations replayed step for step).
# Run from the repository root after those run.sh; each bench takes a few minutes here.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O="${OUT:-experiments/direct-lookahead}"  # ./run-2.sh: the second round's folder
$PY scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --out $O/ieee36-neurips \
  --shield 16 --gate reward --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --run experiments/parts-ieee36-neurips/pure/runs/safety-sac+teacher/seed-0 \
  --run experiments/parts-ieee36-neurips/pure/runs/ours+teacher/seed-0 | tee $O-ieee36-neurips.txt
$PY scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --out $O/ieee36 \
  --shield 16 --gate reward --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 \
  --shield-choice safety --shield-cost metric \
  --run experiments/parts-ieee36/pure/runs/safety-sac+teacher/seed-0 | tee $O-ieee36.txt
$PY scripts/bench_step.py --env ieee118 --steps 150 --states 12 --slow-states 2 --out $O/ieee118 \
  --shield 16 --gate actor --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
  --run experiments/parts-ieee118/pure/runs/safety-sac+teacher/seed-0 | tee $O-ieee118.txt
