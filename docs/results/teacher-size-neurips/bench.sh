#!/usr/bin/env bash
# The shield's decision time of the recipe run-buffer.sh's training episodes chose (seed 0, K = 16, the
# settings its compare played), ../shield-time-neurips/bench.sh's protocol: the same 24 danger states,
# the experts beside it in one process, interleaved, and the run without its shield.  From the
# repository root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O=experiments/teacher-size-neurips/bench
$PY scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --repeats 3 --out $O \
  --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --run experiments/teacher-size-neurips/buffer/runs/safety-sac+teacher+loading/seed-0 | tee $O.txt
