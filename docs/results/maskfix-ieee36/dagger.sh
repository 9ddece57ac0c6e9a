#!/usr/bin/env bash
# issue #12: one DAgger round on ieee36 after the mask fix.  The policy of safety-sac+teacher seed 0
# (run.sh) decides half the decisions of the same 300 training episodes the expert data holds (--seed
# 3000), the expert labels every one; the method is trained again on that data alone, 3 seeds.
set -euo pipefail
M=.venv/bin/magrid
time $M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 --workers ${WORKERS:-2} \
  --policy experiments/fix-ieee36/runs/safety-sac+teacher/seed-0 --expert-share 0.5 \
  --out experiments/teach-ieee36-300-dagger
common="--env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --methods safety-sac+teacher"
time $M compare $common --teacher experiments/teach-ieee36-300-dagger --shields 0 --gate reward --workers 2 \
  --out experiments/dagger-ieee36
