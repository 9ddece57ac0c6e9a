#!/usr/bin/env bash
# run.sh's protocol on ieee36, unchanged, written after ieee36-neurips's held-out results (README.md)
# and committed before anything below ran: 40 teacher episodes (seed 1000, danger 0.85) with every
# legal configuration simulated, three critics, the margin chosen on 24 training episodes (seed 2000)
# by the highest mean survival over the three, then the 9 held-out episodes beside doing nothing,
# greedy and reconnect (the agent that never acts in danger, which the critic's play is measured
# against: out of danger both do what a trained run does).
set -euo pipefail
PY="${PY:-.venv/bin/python}"
D=docs/results/loading-critic
E=experiments/loading-critic
mkdir -p $E
time $PY $D/collect.py --env ieee36 --episodes 40 --seed 1000 --workers 2 --out $E/data-ieee36
for s in 0 1 2; do
  [ -f $E/ieee36-seed$s.pt ] || $PY $D/fit.py --env ieee36 --data $E/data-ieee36 --seed $s \
    --out $E/ieee36-seed$s.pt | tee $E/fit-ieee36-seed$s.log
done
models="--model $E/ieee36-seed0.pt --model $E/ieee36-seed1.pt --model $E/ieee36-seed2.pt"
time $PY $D/closed.py --env ieee36 $models --margins 0,0.02,0.05,0.1 --split train --episodes 24 \
  --seed 2000 --references do-nothing,reconnect --out $E/ieee36-choice-train.json | tee $E/ieee36-choice-train.txt
time $PY $D/closed.py --env ieee36 $models --margins 0,0.02,0.05,0.1 --split eval --episodes 9 \
  --seed 0 --references do-nothing,greedy,reconnect --out $E/ieee36-held-out.json | tee $E/ieee36-held-out.txt
