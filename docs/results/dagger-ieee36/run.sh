#!/usr/bin/env bash
# issue #12: the aggregated DAgger dataset on ieee36.  The expert's 300 training episodes (as
# ../maskfix-ieee36/run.sh), safety-sac+teacher trained on them (3 seeds: the baseline, and seed 0 the
# roll-in policy), one DAgger round (seed 0's policy decides half the decisions of the same episodes, the
# expert labels every one), then the method trained on both datasets pooled (Ross et al. 2011's D = D0 u D1),
# 3 seeds.  The buffer holds every transition in both (4,518 + ~5,450 + ~350 of training: 12,000).
# Run from the repository root; each step resumes what is done.
set -euo pipefail
M=.venv/bin/magrid
X=experiments/dagger-ieee36
time $M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 --workers 2 --out $X/teach-expert
common="--env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --methods safety-sac+teacher --shields 0 --gate reward --workers 2"
time $M compare $common --teacher $X/teach-expert --out $X/expert
time $M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 --workers 2 \
  --policy $X/expert/runs/safety-sac+teacher/seed-0 --expert-share 0.5 --out $X/teach-dagger1
time $M compare $common --teacher $X/teach-expert $X/teach-dagger1 --set sac.buffer_size=12000 \
  --out $X/aggregated
