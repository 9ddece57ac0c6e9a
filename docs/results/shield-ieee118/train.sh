#!/usr/bin/env bash
# ieee118 on the current code (issue #12): the teacher data and the two +teacher methods, 3 seeds x
# 10,000 grid steps, trained as docs/results/imit-ieee118/ trained them (the actors' gate, the shield of
# that folder); what acts, and how, is chosen after on training episodes (choose.sh).
# Run from the repository root; MAGRID overrides the command (a snapshot, for instance).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/shield-ieee118
$M teach --env ieee118 --episodes 200 --seed 3000 --out $E/teach
$M compare --env ieee118 --methods safety-sac+teacher,ours+teacher --teacher $E/teach --seeds 3 \
  --steps 10000 --shields 0,16 --gate actor --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
  --checkpoint last --set eval.every=0 --set refine.every=40 --workers 2 --out $E/compare
