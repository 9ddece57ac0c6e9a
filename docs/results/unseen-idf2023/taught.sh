#!/usr/bin/env bash
# The taught rows run.sh did not finish (README.md): the same network, the fast expert's 40 training
# episodes, safety-sac+teacher at 5,000 grid steps with 3 seeds, evaluated pure (K = 0) and shielded
# (K = 16, every acting option at its default, the DC screen's share now 8) against do-nothing and
# greedy measured in the same run.  The untaught rows on the same code: untaught.sh.  (What ran:
# --seeds 2, then the third seed by resuming with --seeds 3.)
# Run from the repository root; MAGRID overrides the command (a snapshot, for instance).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
time $M envs --env "$IDF"                                               # first use: builds, then cached
time $M teach --env "$IDF" --episodes 40 --workers 2 --out $E/teach-idf
time $M compare --env "$IDF" --methods safety-sac+teacher --teacher $E/teach-idf --seeds 3 \
  --steps 5000 --shields 0,16 --references do-nothing,greedy --episodes 3 --checkpoint last \
  --set eval.every=0 --workers 2 --out $E/compare-idf-taught
