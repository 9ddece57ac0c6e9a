#!/usr/bin/env bash
# issue #12: run.sh's runs (expert data, aggregated DAgger) evaluated with the shield as
# ../maskfix-ieee36/run.sh does (shield16, 8 from the DC screen, from 0.85, no reserve): the critics
# DAgger's data trains rank the shield's candidates.  Reuses run.sh's runs and references;
# `shield.sh aggregated2` after round2.sh.
set -euo pipefail
M=.venv/bin/magrid
X=experiments/dagger-ieee36
datasets=("$@")
[ ${#datasets[@]} -gt 0 ] || datasets=(expert aggregated)
for data in "${datasets[@]}"; do
  out=$X/$data-shield
  mkdir -p $out/eval && ln -sfn ../$data/runs $out/runs
  cp -r $X/$data/eval/do-nothing $X/$data/eval/greedy $out/eval/
  case $data in  # the teacher data and buffer each compare trained with (its experiment.yaml)
    expert) teacher="$X/teach-expert"; extra="" ;;
    aggregated) teacher="$X/teach-expert $X/teach-dagger1"; extra="--set sac.buffer_size=12000" ;;
    aggregated2) teacher="$X/teach-expert $X/teach-dagger1 $X/teach-dagger2"; extra="--set sac.buffer_size=18000" ;;
  esac
  time $M compare --env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
    --set teacher.imitate_rho=1.0 $extra --methods safety-sac+teacher --teacher $teacher \
    --references do-nothing,greedy --shields 16 --shield-act-rho 0.85 --shield-screen 8 --workers 2 --out $out
done
