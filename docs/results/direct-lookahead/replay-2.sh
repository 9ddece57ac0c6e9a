#!/usr/bin/env bash
# The second round's check that no decision changed (4aa69e5): held-out evaluations committed by the
# parts-* experiments, replayed step for step on today's code (replay.py): the greedy expert on the
# three grids and each grid's shielded safety-sac+teacher, seed 0.  Run from the repository root.
set -euo pipefail
PY="${PYTHON:-.venv/bin/python}"
for folder in \
  experiments/parts-ieee36-neurips/pure/eval/greedy \
  experiments/parts-ieee36-neurips/shielded/eval/safety-sac+teacher+shield16/seed-0 \
  experiments/parts-ieee36/pure/eval/greedy \
  experiments/parts-ieee36/shielded/eval/safety-sac+teacher+shield16/seed-0 \
  experiments/parts-ieee118/pure/eval/greedy \
  experiments/parts-ieee118/shielded/eval/safety-sac+teacher+shield16/seed-0; do
  $PY docs/results/direct-lookahead/replay.py "$folder" | tail -1
done
