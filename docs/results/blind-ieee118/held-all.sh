#!/usr/bin/env bash
# The ablation beside run.sh's choice: every candidate `magrid choose` played, held out the same way
# (the 9 evaluation episodes, the 3 runs), so what the choice left on the table shows.  Not the claim:
# the claim is each rule's choice (run.sh's held-screened, held-screened-confident).  Run after run.sh;
# summarise.py then prints the table of the README.
set -euo pipefail
CHOICE=screened C=experiments/blind-ieee118 GRID=ieee118 RUNS=experiments/blind-ieee118/compare/runs/safety-sac+teacher \
  exec bash docs/results/choose-ieee36/held-all.sh
