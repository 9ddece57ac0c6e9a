#!/usr/bin/env bash
# Where the shield's decision time goes on ieee36-neurips, the one grid where it exceeds the fast
# greedy's (issue #12's 1x bar; 1.12x for ../loading-lr/'s 1e-3 runs, 1.16x for ../loading-ours/'s).
# ../loading-lr/bench.sh's ieee36-neurips line on the same run (seed 0 of the table's safety-sac row),
# with bench_step.py's run also timed without its shield (K = 0: graph, encoder, heads and coordinator,
# no simulation) in the same interleaved rounds.  From the repository root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O=experiments/shield-time-neurips
$PY scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --repeats 3 --out $O \
  --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --run experiments/loading-lr-neurips/compare/runs/safety-sac+teacher+loading/seed-0 | tee $O.txt
