#!/usr/bin/env bash
# The paper's five methods on ieee36 on today's code: the compare of ../compare-ieee36/ (its
# experiment.yaml: sac, pgrl, ace, ace-safety, ours; 3 seeds x 10,000 grid steps, 9 held-out episodes,
# danger 0.85, refine.every 100, do-nothing and greedy beside), which ran on code older than the no-op
# masking, the guided exploration and the fast look-ahead, so that the README's headline and
# ../paper_tables.md can quote the paper's methods as magrid trains them now.  Each run is also
# evaluated shielded (K = 16, the shield as each run acts by default).  Fixed before it ran
# (2026-12-24); nothing here is chosen on held-out episodes.  Long (several hours of both cores):
# started in the background, a rerun resumes what is done (Ctrl-C, or a session's end, loses at most
# the runs in progress since their last checkpoint).  Run from the repository root; MAGRID overrides
# the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
time $M compare --env ieee36 --methods sac,pgrl,ace,ace-safety,ours --seeds 3 --steps 10000 --episodes 9 \
  --danger-rho 0.85 --set refine.every=100 --shields 0,16 --references do-nothing,greedy --workers 2 \
  --out experiments/compare-today-ieee36
