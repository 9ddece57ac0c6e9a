#!/usr/bin/env bash
# issue #12, after ours.sh and choose.sh: the decision time on ieee36-neurips's danger states, in one
# process on an otherwise idle machine, for ours+teacher and safety-sac+teacher (seed 0 of each) shielded
# from 0.95 with 8 of K from the DC screen and the expert's reserve, beside the fast and the exhaustive
# greedy (scripts/bench_step.py: every agent decides the same 24 states, so the ratios do not depend
# on the load).  Run from the repository root.
set -euo pipefail
.venv/bin/python scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --shield 16 \
  --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --run experiments/ours-neurips/pure/runs/ours+teacher/seed-0 \
  --run experiments/shield-choice/neurips/runs/safety-sac+teacher/seed-0 \
  --out experiments/ours-neurips/bench-0.95
