#!/usr/bin/env bash
# issue #12: the learned loading forecast (sac.forecast, the +forecast variant) and acting on it
# (act_forecast), beside the same method without it, on ieee36 and ieee36-neurips.  Run from the
# repository root; each compare after the first reuses the first one's runs (runs/ linked) and only
# evaluates.  Wall times on this machine (2 cores, shared by one to three jobs) in README.md.
set -euo pipefail
M=.venv/bin/magrid
$M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 --workers 2 --out experiments/teach-ieee36-300
$M teach --env ieee36 --episodes 20 --seed 2000 --danger-rho 0.85 --out experiments/teach-ieee36-s2000
$M teach --env ieee36-neurips --episodes 40 --danger-rho 0.85 --workers 2 --out experiments/teach-ieee36-neurips

# G, its teacher data, and its extra settings (as in ../imitate-rho/)
run_grid() {
  local grid=$1 teacher=$2 extra=$3 out=experiments/fc-$1
  common="--env $grid --teacher $teacher --seeds 3 --steps 10000 --danger-rho 0.85 --shields 0 \
    --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 $extra"
  # trains both methods; the pure policy by the reward critic, the forecasting runs acting on the forecast
  $M compare $common --methods safety-sac+teacher,safety-sac+teacher+forecast --gate reward \
    --act-forecast 1.0 --workers 2 --out $out
  for variant in actor:--act-forecast=1.0 actor-notrigger: actor-act1:--act-rho=1.0; do
    name=${variant%%:*} flag=${variant#*:}
    mkdir -p $out-$name/eval && ln -sfn ../fc-$grid/runs $out-$name/runs
    cp -r $out/eval/do-nothing $out/eval/greedy $out-$name/eval/
    gate=${name%%-*}
    methods=safety-sac+teacher,safety-sac+teacher+forecast
    [ "$name" = actor-notrigger ] && methods=safety-sac+teacher+forecast
    $M compare $common --methods $methods --gate $gate $flag --workers 1 --out $out-$name
  done
  docs/results/forecast/fc-choice.sh $grid fc-$grid   # the gate on training windows (below)
}
run_grid ieee36 experiments/teach-ieee36-300 ""
run_grid ieee36-neurips experiments/teach-ieee36-neurips "--set refine.every=40"
for s in 0 1 2; do
  python scripts/forecast_quality.py --run experiments/fc-ieee36/runs/safety-sac+teacher+forecast/seed-$s \
    --teacher experiments/teach-ieee36-s2000 --out experiments/fq-ieee36-seed$s
done
