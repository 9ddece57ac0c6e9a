#!/usr/bin/env bash
# issue #12: on ieee36-neurips the shield's decision time is 1/5.8-1/7.7 of the exhaustive greedy's
# (../ours-neurips/bench.sh), most of it the expert's reserve (while the best of the K still overloads
# a line, the DC screen's next candidates up to shield_unsafe = 128 in all).  A smaller reserve, chosen
# on the first 63 training episodes: shield_unsafe 0 (none), 32, 64 beside ../shield-choice/'s 128, on
# the safety-sac+teacher runs of ../shield-choice/neurips.sh, shield16 from 0.95, 8 of K from the DC
# screen, the loading choice.  Then every reserve held out, and the decision time of each on the
# same 24 danger states in one process.  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
C=experiments/shield-choice
X=experiments/reserve-neurips
runs=$(ls -d $C/neurips/runs/safety-sac+teacher/seed-* | paste -sd,)
for reserve in 0 32 64; do
  out=$X/train63/shield16-unsafe$reserve
  [ -f $out/results.json ] || time $M evaluate --env ieee36-neurips --agent $runs --episodes 63 \
    --checkpoint last --shield 16 --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=8 \
    --set shield_unsafe=$reserve --set shield_choice=loading --workers 2 --set split=train --out $out
done
for reserve in 0 32 64; do
  held=$X/held-unsafe$reserve
  mkdir -p $held/eval && ln -sfn ../../../$C/neurips/runs $held/runs
  cp -rn $C/neurips/eval/do-nothing $C/neurips/eval/greedy $held/eval/
  time $M compare --env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
    --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --methods safety-sac+teacher \
    --references do-nothing,greedy --workers 2 --shields 16 --shield-screen 8 --shield-unsafe $reserve \
    --act-rho 0.95 --shield-act-rho 0.95 --out $held
done
for reserve in 0 32 64; do  # 128: ../ours-neurips/bench.sh (the same run and settings)
  .venv/bin/python scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --shield 16 \
    --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe $reserve \
    --run $C/neurips/runs/safety-sac+teacher/seed-0 --out $X/bench-unsafe$reserve
done
