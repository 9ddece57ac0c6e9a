#!/usr/bin/env bash
# issue #12, ieee36's 80 % bar: how much of the expert the taught actors imitate.  With
# teacher.imitate_rho 1.0 (the recipe of ../choose-ieee36/ and ../parts-ieee36/) the actors imitate
# the expert's change only where keep's simulated max loading reaches 1.0: 100 of the 3,861 changes of
# the expert's data and 166 of the 5,088 of its DAgger round; keep is the target everywhere else.  At
# 0.95: 161 and 292; at 0.9: 410 and 1,003 (the expert changes at keep's loading 0.82-0.91, its 10-90 %
# quantiles).  Imitating every change (no imitate_rho) harmed on ieee36 (../imit-ieee36/: 777.7).
# Fixed before it runs:
# - the same recipe and data, 3 seeds x 10,000 grid steps, with imitate_rho 0.95 and 0.9;
# - each acting as ../choose-ieee36/'s screened choice set the 1.0 runs (the actors' gate from 0.95),
#   on that choice's 45 screened training episodes (its episode_indices of 360 augmented ones, the same
#   seeds and perturbation), where the 1.0 runs survive 500.27 (choice.yaml);
# - the rule: the longest mean survival over the runs there, then the lowest SafetyCost, ties to 1.0;
# - held out (9 episodes) for every value, the chosen one the figure, the others an ablation.
# Run from the repository root; each step resumes what is done; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
D=experiments/dagger-ieee36
C=experiments/choose-ieee36
E=experiments/imitate-share-ieee36
common="--env ieee36 --methods safety-sac+teacher --teacher $D/teach-expert $D/teach-dagger1 --seeds 3 \
  --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 --set sac.buffer_size=12000 \
  --gate reward --shields 0 --workers 2"
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
indices=$(.venv/bin/python -c "import yaml; print(yaml.safe_load(open('$C/screened/choice.yaml'))['episode_indices'])" | tr -d ' ')
acting="--set act_rho=0.95 --set gate=actor"
for r in 0.95 0.9; do
  time $M compare $common --set teacher.imitate_rho=$r --out $E/rho-$r   # trains; held out as trained
  runs=$(ls -d $E/rho-$r/runs/safety-sac+teacher/seed-* | paste -sd,)
  [ -f $E/screened-$r/results.json ] || time $M evaluate --env ieee36 --agent "$runs" --episodes 360 \
    --set split=train $AUG --set "episode_indices=$indices" $acting --workers 2 --out $E/screened-$r
  [ -f $E/held-$r/results.json ] || time $M evaluate --env ieee36 --agent "$runs" --episodes 9 $acting \
    --workers 2 --out $E/held-$r
done
