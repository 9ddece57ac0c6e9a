#!/usr/bin/env bash
# The third arm of run.sh's ablation, added while run.sh ran (2026-12-24, before any of its results
# were read): noop_configs: keep (+noop-keep), the configuration equal to a substation's current
# topology legal as in +unmasked but mapped to keep, so it neither reaches Grid2Op nor spends the
# substation's cooldown (issue 12 item 4's "or mapped to keep").  It separates the two things
# +unmasked changes: the actors' extra probability of changing nothing, and the cooldown that a no-op
# spends.  The same protocol as run.sh (5 seeds x 10,000 grid steps, the 9 held-out episodes, danger
# 0.85, pure policies) with its references measured again in this run.  Resumable; MAGRID overrides
# the command.  First run on 177dfcd, where only the coordinator knew of the mapping: the learner
# counted a kept proposal as a change that runs (its critic value never trained).  Run again, unchanged,
# on 7e5361f, which stores the kept slots and counts them as keep; the README gives both.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
time $M compare --env ieee36 --methods sac+noop-keep,safety-sac+noop-keep --seeds 5 \
  --steps 10000 --episodes 9 --danger-rho 0.85 --references do-nothing,greedy --workers 2 \
  --out experiments/noop-ieee36-keep
