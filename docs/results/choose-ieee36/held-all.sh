#!/usr/bin/env bash
# The ablation beside run.sh's choice: every candidate `magrid choose` played, held out the same way
# (the 9 evaluation episodes, the 3 runs), so what the choice on training episodes left on the table
# shows.  Not the claim: the claim is the chosen one (run.sh's held-chosen).  Run after run.sh.
# CHOICE=screened reads the candidates from screen.sh's folder (the same 8 in the same order);
# WORKERS sets the processes (2); C, GRID and RUNS (a folder of seed-* runs) another grid's choice
# (../choose-neurips/held-all.sh).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
C="${C:-experiments/choose-ieee36}"
runs=$(ls -d "${RUNS:-experiments/dagger-ieee36/aggregated/runs/safety-sac+teacher}"/seed-* | paste -sd,)
.venv/bin/python docs/results/choose-ieee36/candidate_flags.py "$C/${CHOICE:-choice}/choice.yaml" \
  > /tmp/held-all-candidates.txt
while IFS=$'\t' read -r i flags; do
  [ -f $C/held-all/$i/results.json ] || $M evaluate --env "${GRID:-ieee36}" --agent "$runs" --episodes 9 \
    --workers "${WORKERS:-2}" $flags --out $C/held-all/$i > /dev/null
done < /tmp/held-all-candidates.txt
