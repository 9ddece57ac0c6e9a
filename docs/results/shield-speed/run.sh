#!/usr/bin/env bash
# issue #12: the expert-like shield on the runs of ../forecast/ (fc.sh: experiments/fc-ieee36), with and
# without the learned loading forecast, and its decision time beside the experts' in one process.
# Evaluations only: runs/ linked, do-nothing and greedy copied.  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
out=experiments/shield-fc-ieee36
mkdir -p $out/eval && ln -sfn ../fc-ieee36/runs $out/runs
cp -r experiments/fc-ieee36/eval/do-nothing experiments/fc-ieee36/eval/greedy $out/eval/
$M compare --env ieee36 --teacher experiments/teach-ieee36-300 --seeds 3 --steps 10000 --danger-rho 0.85 \
  --set eval.every=0 --set teacher.imitate_rho=1.0 --checkpoint last \
  --methods safety-sac+teacher,safety-sac+teacher+forecast --references do-nothing,greedy \
  --shields 16 --shield-act-rho 0.85 --shield-screen 8 --workers 2 --out $out
# decision time on the same 24 danger states of the evaluation episodes, in one process: the shield
# (without and with the expert's reserve), the fast greedy, the exhaustive greedy
for unsafe in 0 128; do
  .venv/bin/python scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --shield 16 \
    --shield-act-rho 0.85 --shield-screen 8 --shield-unsafe $unsafe \
    --run experiments/fc-ieee36/runs/safety-sac+teacher/seed-0 \
    --run experiments/fc-ieee36/runs/safety-sac+teacher+forecast/seed-0 --out $out/bench-unsafe$unsafe
done
# the same bench on the code before this session's mends (0adcf34), for the before/after ratio.
# decision-times.md's ieee36 "no reserve" and "before" rows: these two benches (unsafe 0, then
# before) run again one after the other on the idle machine; the first runs shared it with a CI run.
git worktree add --detach /tmp/before 0adcf34 2>/dev/null || true
PYTHONPATH=/tmp/before .venv/bin/python /tmp/before/scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 \
  --shield 16 --shield-act-rho 0.85 --shield-screen 8 --shield-unsafe 0 \
  --run experiments/fc-ieee36/runs/safety-sac+teacher/seed-0 \
  --run experiments/fc-ieee36/runs/safety-sac+teacher+forecast/seed-0 --out $out/bench-before-unsafe0
