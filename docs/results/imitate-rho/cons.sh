#!/bin/bash
# issue #12: the actor imitates the expert's changes only where keep's own forecast overloads (teacher.imitate_rho=1.0)
set -x
M=.venv/bin/magrid
time $M compare --env ieee36 --methods safety-sac+teacher,ours+teacher --teacher experiments/teach-ieee36-300 \
  --seeds 3 --steps 10000 --danger-rho 0.85 --shields 0,16 --gate actor --shield-act-rho 0.85 \
  --shield-screen 8 --shield-unsafe 128 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
  --workers 2 --out experiments/cons-ieee36
time $M compare --env ieee36-neurips --methods safety-sac+teacher --teacher experiments/teach-ieee36-neurips \
  --seeds 3 --steps 10000 --danger-rho 0.85 --shields 0,16 --gate actor --shield-act-rho 0.85 \
  --shield-screen 8 --shield-unsafe 128 --checkpoint last --set eval.every=0 --set refine.every=40 \
  --set teacher.imitate_rho=1.0 --workers 2 --out experiments/cons-ieee36-neurips
