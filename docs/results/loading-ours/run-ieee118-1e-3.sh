#!/usr/bin/env bash
# ours+teacher+loading on ieee118 at the loading critic's rate the training episodes choose since safe
# mode's reconnection is checked (../reconnect-check/: 1e-3, 268.68 against 3e-4's 258.81 for
# safety-sac+teacher+loading).  run.sh had fixed 3e-4 on ieee118, the choice made before the check, and
# ran it (208.7 +- 17.3): that row stays, disclosed as the rate the protocol then fixed.  Written and
# committed before it ran (2026-12-25, third session).  Fixed before it ran: everything as run.sh's
# ieee118 line but sac.lr_loading=1e-3 (teacher data, seeds, steps, acting, shield, references again in
# the same compare, the gate margin chosen on the same 24 training episodes per run among 0, 0.02,
# 0.05, 0.1; its held-out pure row and the shielded row K = 16 are the figures).  From the repository
# root after ../loading-ieee118/run.sh (its teacher data); resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/loading-ours
mkdir -p $E
time $M compare --env ieee118 --teacher experiments/loading-ieee118/teach --seeds 3 --steps 10000 \
  --checkpoint last --set eval.every=0 --methods ours+teacher+loading \
  --references do-nothing,reconnect,greedy --workers 2 --shields 0,16 --shield-screen 8 \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 \
  --set sac.lr_loading=1e-3 --shield-act-rho 0.99 --shield-unsafe 128 --out $E/ieee118-1e-3
