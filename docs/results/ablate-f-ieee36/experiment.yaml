kind: ablate
grid: ieee36
methods:
- ours
references:
- do-nothing
- greedy
seeds: 1
steps: 10000
episodes: 9
eval_seed: 0
eval_max_steps: null
preset: cpu
danger_rho: 0.85
overrides:
  threads: 1
param: f
values:
- 50.0
- 100.0
- 200.0
- 400.0
- 800.0
workers: 1
threads: null
