# sourced by cost.sh and relaxed.sh: a held-out compare of runs already trained, into $X/NAME
# (M: the magrid command, X: this experiment's folder).
held() {  # held SOURCE NAME [compare flags]: the runs linked, the references copied
  source=$1 name=$2; shift 2
  [ -f $X/$name/results.json ] && return
  mkdir -p $X/$name/eval && ln -sfn "$(realpath --relative-to=$X/$name $source/runs)" $X/$name/runs
  cp -r $source/eval/do-nothing $source/eval/greedy $X/$name/eval/
  time $M compare "$@" --references do-nothing,greedy --workers 2 --out $X/$name
}
