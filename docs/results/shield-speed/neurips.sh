#!/usr/bin/env bash
# issue #12: ieee36-neurips, the shield acting where keep overloads (shield_act_rho 1.0) on the runs of
# ../forecast/ (experiments/fc-ieee36-neurips), without and with the expert's reserve (shield_unsafe 128).
# Evaluations only: runs/ linked, do-nothing and greedy copied.  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
for unsafe in 0 128; do
  out=experiments/shield-fc-ieee36-neurips-unsafe$unsafe
  mkdir -p $out/eval && ln -sfn ../fc-ieee36-neurips/runs $out/runs
  cp -r experiments/fc-ieee36-neurips/eval/do-nothing experiments/fc-ieee36-neurips/eval/greedy $out/eval/
  $M compare --env ieee36-neurips --teacher experiments/teach-ieee36-neurips --seeds 3 --steps 10000 \
    --danger-rho 0.85 --set eval.every=0 --set refine.every=40 --set teacher.imitate_rho=1.0 --checkpoint last \
    --methods safety-sac+teacher,safety-sac+teacher+forecast --references do-nothing,greedy \
    --shields 16 --shield-act-rho 1.0 --shield-screen 8 --shield-unsafe $unsafe --workers 2 --out $out
done
# decision time on the same 24 danger states of the evaluation episodes, in one process
for unsafe in 0 128; do
  .venv/bin/python scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --shield 16 \
    --shield-act-rho 1.0 --shield-screen 8 --shield-unsafe $unsafe \
    --run experiments/fc-ieee36-neurips/runs/safety-sac+teacher/seed-0 \
    --run experiments/fc-ieee36-neurips/runs/safety-sac+teacher+forecast/seed-0 \
    --out experiments/shield-fc-ieee36-neurips-unsafe$unsafe/bench
done
