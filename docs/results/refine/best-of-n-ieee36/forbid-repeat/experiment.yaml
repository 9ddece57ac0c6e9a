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
  refine.every: 40
param: refine.forbid_repeat
values:
- 0.0
- 1.0
workers: 1
threads: null
shields:
- 0
teacher: null
checkpoint: last
act_rho: null
shield_act_rho: null
shield_screen: null
shield_unsafe: null
