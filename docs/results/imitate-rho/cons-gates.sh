#!/bin/bash
# the imitate_rho=1.0 runs of cons-ieee36, the pure policy picked by the reward critic / the Lagrangian
cd /work/main
for g in reward lagrangian; do
  .venv/bin/magrid compare --env ieee36 --methods safety-sac+teacher,ours+teacher --teacher experiments/teach-ieee36-300 \
    --seeds 3 --steps 10000 --danger-rho 0.85 --shields 0 --gate $g --checkpoint last --set eval.every=0 \
    --set teacher.imitate_rho=1.0 --workers 1 --out experiments/cons-ieee36-$g
done
