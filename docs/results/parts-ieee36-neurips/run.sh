#!/usr/bin/env bash
# ../parts-ieee36/'s ablation on ieee36-neurips: safety-sac and ours, each with and without the teacher,
# pure and shielded, beside doing nothing and greedy measured on the same held-out episodes (the table
# issue #12 asks for on its third grid).  Everything below was fixed before it ran, from choices made
# earlier on training episodes:
# - the recipe of ../choose-neurips/ (its 40-episode teacher data, 3 seeds x 10,000 grid steps, danger
#   0.85, the last checkpoint, teacher.imitate_rho 1.0) for all four methods; ours+teacher's runs are
#   that folder's (trained 2026-12-23 on this recipe), linked, and its references copied (the same
#   episodes); the other three methods are trained here, untaught ours last and in its own folders
#   (ours-*), so that the rest is whole first (its runs take about 50 min of this machine);
# - pure as trained (the reward critic's gate from max rho 0.85);
# - pure as ../choose-neurips/'s screened choice set it for ours+teacher (the actors' gate from 0.85),
#   the same setting for the other runs, where nothing chose it;
# - pure with the actors' gate from 0.95 (../parts-ieee36/'s middle column: ieee36's choice), an
#   ablation here;
# - shielded (K = 16) as the training episodes chose for safety-sac+teacher on this grid
#   (../shield-choice/neurips.sh: from 0.95, the loading choice, 8 of the 16 from the DC screen, the
#   expert's reserve of 128 while the best still overloads; the paper's safety cost,
#   ../shield-cost/'s choice here), every method alike.
# Run from the repository root; each step resumes what is done; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
C=experiments/choose-neurips
E=experiments/parts-ieee36-neurips
mkdir -p $E/pure/runs
[ -e $E/pure/runs/ours+teacher ] || ln -s "$(realpath $C/ours/runs/ours+teacher)" $E/pure/runs/ours+teacher
common="--env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --references do-nothing,greedy --workers 2"
X=$E
source "$(dirname "$0")/../shield-cost/held.sh"  # held SOURCE NAME [flags]: pure's runs and references
# every held-out evaluation of one compare's runs: pure as trained (training the runs), then the rest
parts() {  # parts PREFIX METHODS
  prefix=$1 methods="--methods $2"
  mkdir -p $E/${prefix}pure/eval && cp -rn $C/ours/eval/do-nothing $C/ours/eval/greedy $E/${prefix}pure/eval/
  time $M compare $common $methods --gate reward --shields 0 --out $E/${prefix}pure   # trains
  held $E/${prefix}pure ${prefix}pure-chosen $common $methods --gate actor --shields 0
  held $E/${prefix}pure ${prefix}pure-actors-0.95 $common $methods --gate actor --act-rho 0.95 --shields 0
  held $E/${prefix}pure ${prefix}shielded $common $methods --gate reward --shields 16 --act-rho 0.95 \
    --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 --shield-choice loading --shield-cost paper
}
parts "" safety-sac,safety-sac+teacher,ours+teacher
parts ours- ours
