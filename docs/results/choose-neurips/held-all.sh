#!/usr/bin/env bash
# The ablation beside screen.sh's choice: every candidate `magrid choose` played, held out the same way
# (the 9 evaluation episodes, the 3 runs), so what the choice on training episodes left on the table
# shows.  Not the claim: the claim is the chosen one (screen.sh's held-screened).  Run after screen.sh.
set -euo pipefail
CHOICE=screened C=experiments/choose-neurips GRID=ieee36-neurips RUNS=experiments/choose-neurips/ours/runs/ours+teacher \
  exec bash docs/results/choose-ieee36/held-all.sh
