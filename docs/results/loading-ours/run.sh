#!/usr/bin/env bash
# The paper's method with the teacher and the loading critic (issue #12 asks for `ours` as well as
# `safety-sac`): ours+teacher+loading, Safety-SAC and the LLM refiner (the embedded SmolLM2) beside the
# loading critic, on each grid with exactly the recipe its safety-sac+teacher+loading row used.  Written
# and committed before any of it ran (2026-12-25).  Fixed before it ran:
# - each grid's teacher data, seeds, steps, acting and shield settings as its safety-sac row
#   (../loading-lr/run.sh on ieee36, ../loading-lr/run-neurips.sh on ieee36-neurips,
#   ../loading-ieee118/run.sh on ieee118);
# - the loading critic's learning rate: the one that grid's training episodes chose for safety-sac
#   (../loading-lr/: 1e-3 on ieee36 and ieee36-neurips, 3e-4 on ieee118), not chosen again;
# - the gate margin chosen on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1
#   (magrid compare --choose); its held-out pure row is the figure, the shielded row K = 16;
# - references (doing nothing, reconnect, greedy) measured again in the same compare.
# Grids in this order (ieee36, ieee36-neurips, ieee118); GRIDS overrides.  Run from the repository root
# after those folders' teacher data exist; resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/loading-ours
mkdir -p $E
common="--seeds 3 --steps 10000 --checkpoint last --set eval.every=0 --methods ours+teacher+loading
  --references do-nothing,reconnect,greedy --workers 2 --shields 0,16 --shield-screen 8
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24"
for grid in ${GRIDS:-ieee36 ieee36-neurips ieee118}; do
  case $grid in
    ieee36)
      time $M compare --env ieee36 --teacher experiments/loading-ieee36/teach $common --danger-rho 0.85 \
        --set teacher.imitate_rho=1.0 --set sac.lr_loading=1e-3 --act-rho 0.95 --shield-act-rho 0.95 \
        --shield-choice safety --shield-cost metric --out $E/ieee36 ;;
    ieee36-neurips)
      time $M compare --env ieee36-neurips --teacher experiments/loading-neurips/teach $common \
        --danger-rho 0.85 --set teacher.imitate_rho=1.0 --set sac.lr_loading=1e-3 --act-rho 0.95 \
        --shield-act-rho 0.95 --shield-unsafe 128 --shield-choice loading --shield-cost paper \
        --out $E/ieee36-neurips ;;
    ieee118)
      time $M compare --env ieee118 --teacher experiments/loading-ieee118/teach $common \
        --set sac.lr_loading=3e-4 --shield-act-rho 0.99 --shield-unsafe 128 --out $E/ieee118 ;;
  esac
done
