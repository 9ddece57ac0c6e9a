#!/usr/bin/env bash
# issue #12: the runs of ../forecast/ made again after the mask-cache fix (the environment's masks keyed
# by every element's busbar): the teacher data, the 3-seed training, the pure policy and the shield
# held out.  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
time $M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 --workers 2 \
  --out experiments/teach-ieee36-300-fixed
common="--env ieee36 --teacher experiments/teach-ieee36-300-fixed --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
  --methods safety-sac+teacher,safety-sac+teacher+forecast"
# the pure policy, as ../forecast/'s fc.sh: the reward gate, the forecasting runs acting on the forecast
time $M compare $common --shields 0 --gate reward --act-forecast 1.0 --workers 2 --out experiments/fix-ieee36
# the shield as ../shield-speed/run.sh (shield16, 8 from the DC screen, from 0.85, no reserve)
out=experiments/fix-shield-ieee36
mkdir -p $out/eval && ln -sfn ../fix-ieee36/runs $out/runs
cp -r experiments/fix-ieee36/eval/do-nothing experiments/fix-ieee36/eval/greedy $out/eval/
time $M compare $common --references do-nothing,greedy --shields 16 --shield-act-rho 0.85 --shield-screen 8 \
  --workers 2 --out $out
