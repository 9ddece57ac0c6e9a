#!/usr/bin/env bash
# Safe mode's revert checked against keep (issue #12, 2026-12-25, third session).  Until this change safe
# mode brought a split substation back to its reference topology wherever the revert's forecast stayed
# under the danger threshold, even where it raised the max loading over keep's: on held-out episode 6 of
# ieee36-neurips, safety-sac+teacher+loading seed 0 (../reconnect-check/neurips-1e-3) reverted substation
# 16 at step 320, forecast 0.921 against keep's 0.817, and the grid, climbing from there, was lost at
# step 330 (doing nothing survives 687 there).  Now a revert runs only where its forecast is also no
# higher than keep's (magrid/agents/references.py, revert_action; CurriculumAgent's revert asks for the
# current peak).  That one episode, played on both codes before this protocol was written: 330 and 864.
# No threshold is new.  Written and committed before any of the rest ran.  Fixed before it ran:
# - no run is trained again: each source compare's run folders are copied and its own command plays
#   them on this code (references, greedy's safe mode included, measured again in the same compare; the
#   gate margin chosen again on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1);
# - safety-sac+teacher+loading: on each grid the loading critic's learning rate whose chosen setting
#   survives longer on those training episodes (mean over its 3 runs; SafetyCost on a tie), as
#   ../loading-lr/ and ../reconnect-check/ chose it; its held-out pure and shielded (K = 16) rows are the
#   figures, the other rate's an ablation;
# - ours+teacher+loading: ../loading-ours/'s runs (ieee36 and ieee36-neurips 1e-3; ieee118 3e-4, fixed by
#   its run.sh, and 1e-3, run-ieee118-1e-3.sh), played the same way; on ieee118 the rate chosen for
#   safety-sac on this code is its figure, the other an ablation;
# - before the change: the same runs on the code with safe mode's checked reconnection
#   (../reconnect-check/ for safety-sac and for ours on ieee36; ../loading-ours/ for ours elsewhere).
# Parts in this order; PARTS overrides.  From the repository root; resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/revert-check
mkdir -p $E
copy_runs() {  # source compare, destination compare: the trained runs only
  [ -d "$2/runs" ] || { mkdir -p "$2" && cp -r "$1/runs" "$2/runs"; }
}
choose="--choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24"
refs="--references do-nothing,reconnect,greedy --workers 2 --seeds 3 --steps 10000 --checkpoint last --set eval.every=0"
for part in ${PARTS:-neurips-1e-3 neurips-3e-4 ours-neurips ieee118-1e-3 ieee118-3e-4 ours-ieee118-3e-4 \
    ours-ieee118-1e-3 ieee36-1e-3 ieee36-3e-4 ours-ieee36}; do
  case $part in
    neurips-1e-3|neurips-3e-4|ours-neurips)
      lr=${part#neurips-} method=safety-sac+teacher+loading src=experiments/loading-lr-neurips/compare
      [ "$part" = neurips-3e-4 ] && src=experiments/loading-neurips/compare
      [ "$part" = ours-neurips ] && lr=1e-3 method=ours+teacher+loading src=experiments/loading-ours/ieee36-neurips
      copy_runs $src $E/$part
      time $M compare --env ieee36-neurips --teacher experiments/loading-neurips/teach $refs \
        --danger-rho 0.85 --set teacher.imitate_rho=1.0 --set sac.lr_loading=$lr --methods $method \
        --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
        --shield-choice loading --shield-cost paper $choose --out $E/$part ;;
    ieee118-1e-3|ieee118-3e-4|ours-ieee118-3e-4|ours-ieee118-1e-3)
      method=safety-sac+teacher+loading
      lr=${part#*ieee118-}
      src=experiments/loading-lr-ieee118/compare
      [ "$part" = ieee118-3e-4 ] && src=experiments/loading-ieee118/compare
      [ "$part" = ours-ieee118-3e-4 ] && method=ours+teacher+loading src=experiments/loading-ours/ieee118
      [ "$part" = ours-ieee118-1e-3 ] && method=ours+teacher+loading src=experiments/loading-ours/ieee118-1e-3
      copy_runs $src $E/$part
      time $M compare --env ieee118 --teacher experiments/loading-ieee118/teach $refs \
        --set sac.lr_loading=$lr --methods $method --shields 0,16 --shield-act-rho 0.99 --shield-screen 8 \
        --shield-unsafe 128 $choose --out $E/$part ;;
    ieee36-1e-3|ieee36-3e-4|ours-ieee36)
      lr=${part#ieee36-} method=safety-sac+teacher+loading src=experiments/loading-lr-ieee36/compare
      [ "$part" = ieee36-3e-4 ] && src=experiments/loading-ieee36/compare
      [ "$part" = ours-ieee36 ] && lr=1e-3 method=ours+teacher+loading src=experiments/loading-ours/ieee36
      copy_runs $src $E/$part
      time $M compare --env ieee36 --teacher experiments/loading-ieee36/teach $refs \
        --danger-rho 0.85 --set teacher.imitate_rho=1.0 --set sac.lr_loading=$lr --methods $method \
        --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety \
        --shield-cost metric $choose --out $E/$part ;;
  esac
done
