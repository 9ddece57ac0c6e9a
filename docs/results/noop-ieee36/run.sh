#!/usr/bin/env bash
# Does the no-op masking explain why the untaught paper methods survive less on today's code than on
# the code of ../compare-ieee36/ (2026-12-13)?  An ablation of the masking alone: sac and safety-sac,
# each as magrid trains them now (a configuration equal to the current topology masked) and +unmasked
# (noop_configs: allow, the action space before the masking: such a configuration may be proposed and
# runs, changing nothing but spending the substation's cooldown), 5 seeds x 10,000 grid steps, the
# 9 held-out episodes of ../compare-today-ieee36/ with its danger threshold, pure policies, beside
# doing nothing and greedy.  Seeds 0-2 of sac repeat ../compare-today-ieee36/'s sac runs (a check that
# today's code trains them as it did).  Fixed before it ran (2026-12-24, d3406e2); nothing is chosen
# here.  Resumable: a rerun finishes what is missing.  Run from the repository root; MAGRID overrides
# the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
time $M compare --env ieee36 --methods sac,sac+unmasked,safety-sac,safety-sac+unmasked --seeds 5 \
  --steps 10000 --episodes 9 --danger-rho 0.85 --references do-nothing,greedy --workers 2 \
  --out experiments/noop-ieee36
