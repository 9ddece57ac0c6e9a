kind: compare
grid: ieee36
methods:
- safety-sac
- ours
references:
- do-nothing
seeds: 1
steps: 10000
episodes: 9
eval_seed: 0
eval_max_steps: null
preset: cpu
danger_rho: 0.85
overrides:
  refine.every: 40
  refine.shadow:
  - random
  - pgrl
param: null
values: []
workers: 1
threads: null
shields:
- 0
teacher: null
