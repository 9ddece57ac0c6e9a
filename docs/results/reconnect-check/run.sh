#!/usr/bin/env bash
# Safe mode's reconnection checked by its simulation (issue #12, 2026-12-25).  Until this change a line
# was reconnected out of danger whenever its cooldown allowed and the simulation did not end the game:
# on ieee118 the 1e-3 loading runs' seed 2 (../loading-lr/) ended 8 of 9 held-out episodes at step 61,
# one step after safe mode reconnected line 138 into a forecast max loading of 1.96 (keep's: 0.86).
# Now safe mode reconnects only where the forecast stays under the grid's danger threshold or no higher
# than keep's (magrid/agents/references.py, reconnection_is_safe: the rule safe mode's revert already
# followed, and a reconnection that relieves a grid heading for danger still runs).  No threshold is new.
# Written and committed before any of it ran.  Fixed before it ran:
# - the runs are not trained again: each source compare's run folders are copied and the same compare
#   command plays them on this code (references measured again in the same compare, the gate margin
#   chosen again on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1);
# - the loading critic's learning rate on each grid: the one whose chosen setting survives longer on
#   those training episodes (mean over its 3 runs; SafetyCost on a tie), as ../loading-lr/ chose it;
#   its held-out pure and shielded rows are the figures;
# - without the check: the source compares (the same runs, episodes and command on the code before).
# Grids in this order: ieee118 (1e-3 runs of ../loading-lr/run-ieee118.sh, 3e-4 of
# ../loading-ieee118/run.sh), ieee36-neurips (1e-3 of ../loading-lr/run-neurips.sh, 3e-4 of
# ../loading-neurips/run.sh); PARTS overrides.  From the repository root; resumes what is done.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/reconnect-check
mkdir -p $E
copy_runs() {  # source compare, destination compare: the trained runs only
  [ -d "$2/runs" ] || { mkdir -p "$2" && cp -r "$1/runs" "$2/runs"; }
}
for part in ${PARTS:-ieee118-1e-3 ieee118-3e-4 neurips-1e-3 neurips-3e-4}; do
  case $part in
    ieee118-1e-3|ieee118-3e-4)
      lr=${part#ieee118-}
      src=experiments/loading-lr-ieee118/compare
      [ "$lr" = 3e-4 ] && src=experiments/loading-ieee118/compare
      copy_runs $src $E/$part
      time $M compare --env ieee118 --teacher experiments/loading-ieee118/teach --seeds 3 --steps 10000 \
        --checkpoint last --set eval.every=0 --set sac.lr_loading=$lr --methods safety-sac+teacher+loading \
        --references do-nothing,reconnect,greedy \
        --workers 2 --shields 0,16 --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
        --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/$part ;;
    neurips-1e-3|neurips-3e-4)
      lr=${part#neurips-}
      src=experiments/loading-lr-neurips/compare
      [ "$lr" = 3e-4 ] && src=experiments/loading-neurips/compare
      copy_runs $src $E/$part
      time $M compare --env ieee36-neurips --teacher experiments/loading-neurips/teach --seeds 3 --steps 10000 \
        --danger-rho 0.85 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
        --set sac.lr_loading=$lr --methods safety-sac+teacher+loading \
        --references do-nothing,reconnect,greedy --workers 2 \
        --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
        --shield-choice loading --shield-cost paper \
        --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/$part ;;
  esac
done
