#!/usr/bin/env bash
# A loading critic as the pure policy on ieee36-neurips (issue #12; README.md).  Fixed before the
# choice and the held-out runs below ran (committed first):
# - data: magrid teach's 40 episodes of ../choose-neurips/ (seed 1000, danger 0.85), played again with
#   every legal configuration simulated at each decision (collect.py);
# - three critics (fit.py --seed 0, 1, 2): 32 episodes fitted, the last 8 held apart, 30 epochs;
# - the margin chosen in closed loop on training episodes only: 24 of the training split (seed 2000),
#   candidates 0, 0.02, 0.05, 0.1, the rule the highest mean survival over the three critics;
# - then the 9 held-out episodes (seed 0, as magrid compare plays them), every margin, beside doing
#   nothing and greedy; the chosen margin's row is the figure, the others an ablation.
# Disclosed: a first fit (a /tmp script of the same model and loss, other shuffling) was played on the
# held-out episodes with margins 0.02 and 0.05 before this protocol was written (561.8 and 709.8).
# Run from the repository root; PY overrides the interpreter.
set -euo pipefail
PY="${PY:-.venv/bin/python}"
D=docs/results/loading-critic
E=experiments/loading-critic
mkdir -p $E
time $PY $D/collect.py --env ieee36-neurips --episodes 40 --seed 1000 --workers 2 --out $E/data-neurips
for s in 0 1 2; do
  [ -f $E/neurips-seed$s.pt ] || $PY $D/fit.py --data $E/data-neurips --seed $s --out $E/neurips-seed$s.pt \
    | tee $E/fit-neurips-seed$s.log
done
models="--model $E/neurips-seed0.pt --model $E/neurips-seed1.pt --model $E/neurips-seed2.pt"
time $PY $D/closed.py --env ieee36-neurips $models --margins 0,0.02,0.05,0.1 --split train --episodes 24 \
  --seed 2000 --references do-nothing --out $E/choice-train.json | tee $E/choice-train.txt
# (reconnect beside was added after the first held-out run, which this one repeats to the step)
time $PY $D/closed.py --env ieee36-neurips $models --margins 0,0.02,0.05,0.1 --split eval --episodes 9 \
  --seed 0 --references do-nothing,greedy,reconnect --out $E/held-out.json | tee $E/held-out.txt
# Added after the held-out runs above (an ablation, not part of the protocol): the critic that never
# acts (margin 100: out of danger the same safe mode) and the reconnect agent, held out and on the
# training episodes, to tell the critic's moves from the safe mode's reconnections.
for split in "eval 9 0" "train 24 2000"; do
  set -- $split
  $PY $D/closed.py --env ieee36-neurips --model $E/neurips-seed0.pt --margins 100 --split $1 --episodes $2 \
    --seed $3 --references reconnect --out $E/never-$1.json | tee $E/never-$1.txt
done
