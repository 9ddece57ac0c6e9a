#!/usr/bin/env bash
# ../parts-ieee36/'s ablation on ieee118, for safety-sac: with and without the teacher, pure and
# shielded, beside doing nothing and greedy measured in the same folder.  Fixed before it ran:
# - the recipe of ../blind-ieee118/ (3 seeds x 10,000 grid steps at the grid's danger threshold 0.99,
#   the last checkpoint, the expert's 200 training episodes, refine.every 40, --gate actor) for both;
#   the taught runs are that folder's (trained 2026-12-23 on this recipe), linked; safety-sac is
#   trained here.  ours is left out: on this grid its taught learners equalled safety-sac's tensor for
#   tensor (the refiner accepted none of 78 answers, ../shield-ieee118/), and untaught it is in
#   ../compare-ieee118/ (171.1 of 288, doing nothing's 170.1);
# - pure as trained (the actors' gate, --gate actor, from 0.99);
# - pure as ../blind-ieee118/'s screened choice set it (the survival rule: the reward gate with a margin
#   of 1), the same setting for the untaught runs, where nothing chose it;
# - shielded (K = 16) as ../blind-ieee118/'s compare: from 0.99, 8 of the 16 from the DC screen, the
#   expert's reserve of 128 while the best still overloads.
# Run from the repository root; each step resumes what is done; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
B=experiments/blind-ieee118
E=experiments/parts-ieee118
mkdir -p $E/pure/runs
[ -e $E/pure/runs/safety-sac+teacher ] || ln -s "$(realpath $B/compare/runs/safety-sac+teacher)" \
  $E/pure/runs/safety-sac+teacher
common="--env ieee118 --methods safety-sac,safety-sac+teacher --teacher $B/teach --seeds 3 --steps 10000 \
  --checkpoint last --set eval.every=0 --set refine.every=40 --workers 2"
time $M compare $common --gate actor --shields 0 --out $E/pure   # trains the untaught runs
X=$E
source "$(dirname "$0")/../shield-cost/held.sh"  # held SOURCE NAME [flags]: pure's runs and references
held $E/pure pure-chosen $common --gate reward --gate-margin 1 --shields 0
held $E/pure shielded $common --gate actor --shields 16 --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128
