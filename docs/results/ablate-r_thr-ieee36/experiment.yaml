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
  refine.every: 100
  threads: 1
param: r_thr
values:
- 0.1
- 0.3
- 0.5
- 0.7
workers: 1
threads: null
