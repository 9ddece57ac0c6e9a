#!/usr/bin/env bash
# Does the loading critic itself gain from the data without RL?  run.sh's runs learned from 160
# teacher episodes and played worse than the 40-episode runs, on the training episodes (409.88
# against 443.90) and held out (635.3 against 717.4), while an offline fit on 152 of the 160
# episodes ranked the held-apart training states better than a fit on 32 (the critic's first move's
# max loading 1.213 against 1.248, keep's 1.256; a reading aid, not committed).  So the
# prototype of ../loading-critic/ (the critic fitted without RL, played as the pure policy by
# closed.py) on both data sizes, on today's code.  Written and committed after run.sh's held-out
# figures, before anything below ran (2026-12-25, fourth session).  Fixed before it ran:
# - three critics on run.sh's 160-episode data (fit.py --seed 0, 1, 2: the last 8 episodes held apart,
#   30 epochs), and ../loading-critic/'s three 40-episode critics as they are;
# - each size's margin chosen in closed loop on 24 training episodes (seed 2000) among 0, 0.02, 0.05,
#   0.1 by the highest mean survival over its three critics, as ../loading-critic/run.sh;
# - then the 9 held-out episodes (seed 0) for both, every margin; each size's chosen margin is its
#   figure; the size whose chosen margin survives longer on the training episodes is the answer.
# Run from the repository root after run.sh's teacher data; PY overrides the interpreter.
set -euo pipefail
PY="${PY:-.venv/bin/python}"
D=docs/results/loading-critic
E=experiments/teacher-size-neurips/prototype
P=experiments/loading-critic
mkdir -p $E
for s in 0 1 2; do  # two at a time (one thread each)
  [ -f $E/seed$s.pt ] || $PY $D/fit.py --data experiments/teacher-size-neurips/teach --seed $s \
    --out $E/seed$s.pt > $E/fit-seed$s.log 2>&1 &
  [ $s = 1 ] && wait
done
wait
m160="--model $E/seed0.pt --model $E/seed1.pt --model $E/seed2.pt"
m40="--model $P/neurips-seed0.pt --model $P/neurips-seed1.pt --model $P/neurips-seed2.pt"
for size in 160 40; do
  models=m$size
  time $PY $D/closed.py --env ieee36-neurips ${!models} --margins 0,0.02,0.05,0.1 --split train \
    --episodes 24 --seed 2000 --references do-nothing,reconnect --out $E/choice-train-$size.json \
    | tee $E/choice-train-$size.txt
  time $PY $D/closed.py --env ieee36-neurips ${!models} --margins 0,0.02,0.05,0.1 --split eval \
    --episodes 9 --seed 0 --references do-nothing,greedy,reconnect --out $E/held-out-$size.json \
    | tee $E/held-out-$size.txt
done
