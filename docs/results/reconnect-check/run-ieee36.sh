#!/usr/bin/env bash
# Safe mode's checked reconnection on ieee36: the +loading rows there were measured on the code before
# the check (run.sh replayed ieee118 and ieee36-neurips only).  The same protocol as run.sh, written and
# committed before it ran (2026-12-25, third session).  Fixed before it ran:
# - no run is trained again: each source compare's run folders are copied and its own command plays
#   them on this code (references again in the same compare, the gate margin chosen again on the same
#   24 training episodes per run among 0, 0.02, 0.05, 0.1);
# - safety-sac+teacher+loading: the loading critic's learning rate whose chosen setting survives
#   longer on those training episodes (mean over its 3 runs; SafetyCost on a tie), as ../loading-lr/
#   chose it (1e-3 runs of ../loading-lr/run.sh, 3e-4 runs of ../loading-ieee36/run.sh); its held-out
#   pure and shielded rows are the figures;
# - ours+teacher+loading: the runs of ../loading-ours/run.sh (1e-3, fixed there), played the same way.
# PARTS overrides the order (ieee36-1e-3 ieee36-3e-4 ours-ieee36).  From the repository root; resumes
# what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/reconnect-check
mkdir -p $E
copy_runs() {  # source compare, destination compare: the trained runs only
  [ -d "$2/runs" ] || { mkdir -p "$2" && cp -r "$1/runs" "$2/runs"; }
}
for part in ${PARTS:-ieee36-1e-3 ieee36-3e-4 ours-ieee36}; do
  case $part in
    ieee36-1e-3) src=experiments/loading-lr-ieee36/compare lr=1e-3 method=safety-sac+teacher+loading ;;
    ieee36-3e-4) src=experiments/loading-ieee36/compare lr=3e-4 method=safety-sac+teacher+loading ;;
    ours-ieee36) src=experiments/loading-ours/ieee36 lr=1e-3 method=ours+teacher+loading ;;
  esac
  copy_runs $src $E/$part
  time $M compare --env ieee36 --teacher experiments/loading-ieee36/teach --seeds 3 --steps 10000 \
    --danger-rho 0.85 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
    --set sac.lr_loading=$lr --methods $method --references do-nothing,reconnect,greedy --workers 2 \
    --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety \
    --shield-cost metric --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/$part
done
