#!/usr/bin/env bash
# run-ieee36.sh with more data, written after its result (the critic harmed on ieee36 with 15 danger
# states in 40 episodes) to test that reading, and committed before it ran: the 300 episodes of the
# ieee36 recipe's teacher (../dagger-ieee36/'s teach-expert: seed 3000, danger 0.85) with every legal
# configuration simulated; everything else as run-ieee36.sh (three critics, the last 8 episodes held
# apart, 30 epochs; the margin chosen on the same 24 training episodes by the highest mean survival;
# then the 9 held-out episodes).
set -euo pipefail
PY="${PY:-.venv/bin/python}"
D=docs/results/loading-critic
E=experiments/loading-critic
mkdir -p $E
time $PY $D/collect.py --env ieee36 --episodes 300 --seed 3000 --workers 2 --out $E/data-ieee36-300
for s in 0 1 2; do
  [ -f $E/ieee36-300-seed$s.pt ] || $PY $D/fit.py --env ieee36 --data $E/data-ieee36-300 --seed $s \
    --out $E/ieee36-300-seed$s.pt | tee $E/fit-ieee36-300-seed$s.log
done
models="--model $E/ieee36-300-seed0.pt --model $E/ieee36-300-seed1.pt --model $E/ieee36-300-seed2.pt"
time $PY $D/closed.py --env ieee36 $models --margins 0,0.02,0.05,0.1 --split train --episodes 24 \
  --seed 2000 --references do-nothing,reconnect --out $E/ieee36-300-choice-train.json | tee $E/ieee36-300-choice-train.txt
time $PY $D/closed.py --env ieee36 $models --margins 0,0.02,0.05,0.1 --split eval --episodes 9 \
  --seed 0 --references do-nothing,greedy,reconnect --out $E/ieee36-300-held-out.json | tee $E/ieee36-300-held-out.txt
