#!/usr/bin/env bash
# The third round (2026-12-24, evening): run.sh's ieee36-neurips and ieee36 benches again on today's
# code (ActionSets.legal_masks, 6552c6e) with bench_step.py's warm, interleaved protocol (80fcaba:
# one untimed pass, 3 rounds, the agents in a rotating order state by state), and each once more with
# --repeats 0 (the cold, one-agent-after-the-other protocol of rounds 1 and 2) in the same session.
# The runs: seed 0 of the recipes, made again this session (parts-ieee36-neurips's safety-sac+teacher,
# and dagger-ieee36/aggregated's, which parts-ieee36 links).  Run alone on the machine, from the root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
O=experiments/direct-lookahead-3
for repeats in 3 0; do
  $PY scripts/bench_step.py --env ieee36-neurips --states 24 --slow-states 4 --repeats $repeats \
    --out $O/repeats-$repeats/ieee36-neurips --shield 16 --gate reward --act-rho 0.95 --shield-act-rho 0.95 \
    --shield-screen 8 --shield-unsafe 128 --shield-choice loading --shield-cost paper \
    --run experiments/parts-ieee36-neurips/pure/runs/safety-sac+teacher/seed-0 | tee $O-ieee36-neurips-$repeats.txt
  $PY scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --repeats $repeats \
    --out $O/repeats-$repeats/ieee36 --shield 16 --gate reward --act-rho 0.95 --shield-act-rho 0.95 \
    --shield-screen 8 --shield-choice safety --shield-cost metric \
    --run experiments/dagger-ieee36/aggregated/runs/safety-sac+teacher/seed-0 | tee $O-ieee36-$repeats.txt
done
