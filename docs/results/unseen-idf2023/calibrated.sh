#!/usr/bin/env bash
# The whole pipeline again with safe mode decided at the network's first use (magrid.grid.datasets.
# decide_reconnect: the reconnect agent against doing nothing on the training split; on this network
# reconnecting shortens survival, so safe mode leaves cut lines out): the teacher's episodes, training
# and the trained runs' evaluations all play without reconnections out of danger.  Otherwise as
# taught.sh and untaught.sh: the fast expert's 40 training episodes, safety-sac with and without the
# teacher at 5,000 grid steps with 3 seeds, evaluated pure (K = 0) and shielded (K = 16, every acting
# option at its default) against do-nothing and greedy measured in the same runs.
# Run from the repository root; MAGRID overrides the command (a snapshot, for instance).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
time $M envs --env "$IDF"                        # first use of this code: decides the safe mode, then cached
time $M teach --env "$IDF" --episodes 40 --workers 2 --out $E/teach-idf-calibrated
time $M compare --env "$IDF" --methods safety-sac+teacher --teacher $E/teach-idf-calibrated --seeds 3 \
  --steps 5000 --shields 0,16 --references do-nothing,greedy --episodes 3 --checkpoint last \
  --set eval.every=0 --workers 2 --out $E/compare-idf-taught-calibrated
time $M compare --env "$IDF" --methods safety-sac --seeds 3 \
  --steps 5000 --shields 0,16 --references do-nothing,greedy --episodes 3 --checkpoint last \
  --set eval.every=0 --workers 2 --out $E/compare-idf-untaught-calibrated
