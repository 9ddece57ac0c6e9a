#!/usr/bin/env bash
# How much teacher data the loading critic needs on ieee36-neurips (issue #12), written and committed
# before it ran (2026-12-25, fourth session).  Why: on ieee36 the loading critic's prototype harmed
# with 40 teacher episodes (798.6) and passed the mean bar with 300 (851.1, ../loading-critic/); on
# ieee36-neurips every row so far learned from 40 (../loading-neurips/teach: 2,196 decisions), and the
# pure policy's held-out losses start with moves the critic ranks as drops that raise the max loading
# (episode 6: a split of substation 16 at max loading 0.953 forecast better than keep, 1.158 after it;
# ../loading-ours/, seeds 1 and 2).  Fixed before it ran:
# - teacher data: 160 training episodes (four times the 40; what one session's time allows beside the
#   compare), the same seed 1000, danger threshold 0.85 and --all-candidates as ../loading-neurips/teach,
#   played on today's code (safe mode's checked reconnection, which that data predates);
# - runs: ../loading-lr/run-neurips.sh's recipe unchanged but for the data (safety-sac+teacher+loading,
#   sac.lr_loading 1e-3, 3 seeds x 10,000 grid steps, the last checkpoint, acting from 0.95, shielded
#   K = 16 with the same shield settings), the gate margin chosen on the same 24 training episodes per
#   run among 0, 0.02, 0.05, 0.1;
# - the 40-episode runs of ../loading-lr/ chosen again on those 24 training episodes on today's code
#   (magrid choose, the same settings; their figure there, 454.65 at margin 0.05, predates the check);
# - the data size: the one whose chosen setting survives longer on those training episodes (mean over
#   its 3 runs; SafetyCost on a tie).  Its held-out rows are the figures; the other an ablation.
# Run from the repository root; resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/teacher-size-neurips
mkdir -p $E
time $M teach --env ieee36-neurips --episodes 160 --seed 1000 --danger-rho 0.85 --workers 2 \
  --all-candidates --out $E/teach
R=experiments/loading-lr-neurips/compare/runs/safety-sac+teacher+loading
time $M choose --env ieee36-neurips --agent $R/seed-0,$R/seed-1,$R/seed-2 --episodes 24 --seed 0 \
  --workers 2 --set checkpoint=last --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=8 \
  --set shield_unsafe=128 --set shield_choice=loading --set shield_cost=paper --set shield=0 \
  --try gate_margin=0,0.02,0.05,0.1 --out $E/choose-40
time $M compare --env ieee36-neurips --teacher $E/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=1e-3 \
  --methods safety-sac+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/compare
