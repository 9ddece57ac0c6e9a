#!/usr/bin/env bash
# run.sh's 160-episode runs with a replay buffer that holds every teacher decision: with the recipe's
# sac.buffer_size 5,000 the first 4,255 of the 9,255 were not in the buffer (behaviour cloning and the
# critics' warm start saw the last 5,000; the loading critic all of them).  Written and committed after
# run.sh's held-out figures, before this ran (2026-12-25, fourth session).  Fixed before it ran:
# - run.sh's compare unchanged but for --set sac.buffer_size=9255;
# - the gate margin chosen on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1;
# - the recipe's teacher data decided again among 40 episodes (443.90 there), 160 (409.88) and 160
#   with this buffer, by the chosen setting's mean survival on those training episodes (SafetyCost on
#   a tie).  Its held-out rows are the figures; the others ablations.
# Run from the repository root after run.sh's teacher data; resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/teacher-size-neurips
time $M compare --env ieee36-neurips --teacher $E/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=1e-3 \
  --set sac.buffer_size=9255 \
  --methods safety-sac+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/buffer
