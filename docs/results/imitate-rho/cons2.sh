#!/bin/bash
# issue #12, after cons.sh: ieee118 with teacher.imitate_rho=1.0, then the reward gate on the same runs (both grids)
set -x
cd /work/main
M=.venv/bin/magrid
time $M compare --env ieee118 --methods safety-sac+teacher --teacher experiments/teach-ieee118-200 \
  --seeds 3 --steps 10000 --shields 0,16 --gate actor --shield-act-rho 0.99 --shield-screen 8 \
  --shield-unsafe 128 --checkpoint last --set eval.every=0 --set refine.every=40 \
  --set teacher.imitate_rho=1.0 --workers 2 --out experiments/cons-ieee118
for g in ieee36-neurips ieee118; do
  mkdir -p experiments/cons-$g-reward && ln -sfn ../cons-$g/runs experiments/cons-$g-reward/runs
done
time $M compare --env ieee36-neurips --methods safety-sac+teacher --teacher experiments/teach-ieee36-neurips \
  --seeds 3 --steps 10000 --danger-rho 0.85 --shields 0 --gate reward --checkpoint last --set eval.every=0 \
  --set refine.every=40 --set teacher.imitate_rho=1.0 --workers 2 --out experiments/cons-ieee36-neurips-reward
time $M compare --env ieee118 --methods safety-sac+teacher --teacher experiments/teach-ieee118-200 \
  --seeds 3 --steps 10000 --shields 0 --gate reward --checkpoint last --set eval.every=0 --set refine.every=40 \
  --set teacher.imitate_rho=1.0 --workers 2 --out experiments/cons-ieee118-reward
