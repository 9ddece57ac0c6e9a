#!/usr/bin/env bash
# A Grid2Op dataset magrid has never seen, given as a path (issue #12; "judged on datasets it has never
# seen"): l2rpn_idf_2023, the 118-substation grid of L2RPN 2023 shipped inside grid2op, whose network
# no named grid has.  Its first use builds its action sets and voltage band (cached by fingerprint);
# then the fast expert teaches, safety-sac trains with and without the teacher, and each run is
# evaluated pure and shielded against do-nothing and greedy, every acting option at its default then:
# shield_screen was 0 (the critics rank all K), so it is given here; the default is 8 since 6199cda.
# Run from the repository root; MAGRID overrides the command (a snapshot, for instance).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
time $M envs --env "$IDF"                                               # first use: builds, then cached
time $M teach --env "$IDF" --episodes 40 --workers 2 --out $E/teach-idf
time $M compare --env "$IDF" --methods safety-sac,safety-sac+teacher --teacher $E/teach-idf --seeds 2 \
  --steps 5000 --shields 0,16 --references do-nothing,greedy --episodes 3 --checkpoint last \
  --set eval.every=0 --set shield_screen=0 --workers 2 --out $E/compare-idf
