#!/usr/bin/env bash
# issue #12: a second DAgger round after run.sh: the aggregated runs' seed 0 decides half the decisions
# of the same 300 training episodes, the expert labels every one, and the method is trained on all three
# datasets pooled (D0 u D1 u D2), 3 seeds; the buffer holds them all (18,000).
set -euo pipefail
M=.venv/bin/magrid
X=experiments/dagger-ieee36
time $M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 --workers 2 \
  --policy $X/aggregated/runs/safety-sac+teacher/seed-0 --expert-share 0.5 --out $X/teach-dagger2
time $M compare --env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --methods safety-sac+teacher --shields 0 --gate reward --workers 2 \
  --teacher $X/teach-expert $X/teach-dagger1 $X/teach-dagger2 --set sac.buffer_size=18000 --out $X/aggregated2
