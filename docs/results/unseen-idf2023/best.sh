#!/usr/bin/env bash
# The taught runs' training curve (calibrated.sh) peaks about 1,000 grid steps in, just after the
# teacher's start, and falls after.  So the same runs, evaluated during training every 1,000 grid
# steps on training windows (eval.split validation: 4 episodes of the training time series, the pure
# policy as it acts held out), each evaluated held out with the checkpoint those training windows
# chose (best.pt), pure and shielded, against do-nothing and greedy.  The teacher data of calibrated.sh.
# Run from the repository root after calibrated.sh; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
time $M compare --env "$IDF" --methods safety-sac+teacher --teacher $E/teach-idf-calibrated --seeds 3 \
  --steps 5000 --shields 0,16 --references do-nothing,greedy --episodes 3 --checkpoint best \
  --set eval.every=1000 --workers 2 --out $E/compare-idf-taught-best
