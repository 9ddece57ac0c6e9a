#!/usr/bin/env bash
# The rows without the teacher, on this session's code, after taught.sh (same references, seeds and
# acting options at their defaults: shield_screen 8), so that the teacher's effect is measured on one
# code version: safety-sac at 5,000 grid steps with 3 seeds, evaluated pure (K = 0) and shielded (K = 16).
# Run from the repository root; MAGRID overrides the command (a snapshot, for instance).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
time $M compare --env "$IDF" --methods safety-sac --seeds 3 \
  --steps 5000 --shields 0,16 --references do-nothing,greedy --episodes 3 --checkpoint last \
  --set eval.every=0 --workers 2 --out $E/compare-idf-untaught
