#!/usr/bin/env bash
# issue #12 item 6: the current method (safety-sac+teacher, +/- the loading forecast) at 50,000 grid
# steps, against the 10,000-step runs of ../maskfix-ieee36/ (same teacher data, seeds and settings;
# the first 10,000 steps of a 50k run are those runs' steps).  Run from the repository root, after
# ../maskfix-ieee36/run.sh (its teacher data and its 10k compare, experiments/fix-ieee36).
set -euo pipefail
M=.venv/bin/magrid
time $M compare --env ieee36 --methods safety-sac+teacher,safety-sac+teacher+forecast \
  --teacher experiments/teach-ieee36-300-fixed --seeds 3 --steps 50000 --danger-rho 0.85 --shields 0 \
  --gate reward --act-forecast 1.0 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
  --workers 2 --out experiments/fc50k-fixed-ieee36
.venv/bin/python docs/results/budget-ieee36/plot.py experiments/fix-ieee36 experiments/fc50k-fixed-ieee36
# the shield on the 50k runs, as ../maskfix-ieee36/run.sh on the 10k ones (shield16, 8 from the DC
# screen, from 0.85, no reserve); the references copied, they were measured in the compare above
out=experiments/fc50k-fixed-shield-ieee36
mkdir -p $out/eval && ln -sfn ../fc50k-fixed-ieee36/runs $out/runs
cp -r experiments/fc50k-fixed-ieee36/eval/do-nothing experiments/fc50k-fixed-ieee36/eval/greedy $out/eval/
time $M compare --env ieee36 --methods safety-sac+teacher,safety-sac+teacher+forecast \
  --teacher experiments/teach-ieee36-300-fixed --seeds 3 --steps 50000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --references do-nothing,greedy \
  --shields 16 --shield-act-rho 0.85 --shield-screen 8 --workers 2 --out $out
