kind: compare
grid: ieee118
methods:
- sac
- pgrl
- ace
- ace-safety
- ours
references:
- do-nothing
- greedy
seeds: 3
steps: 10000
episodes: 9
eval_seed: 0
eval_max_steps: null
preset: cpu
danger_rho: null
overrides:
  refine.every: 100
param: null
values: []
workers: 2
threads: null
