kind: compare
grid: ieee36-neurips
methods:
- safety-sac+teacher
- safety-sac+teacher+forecast
references:
- do-nothing
- greedy
seeds: 3
steps: 10000
episodes: 9
eval_seed: 0
eval_max_steps: null
preset: cpu
danger_rho: 0.85
overrides:
  eval.every: 0
  refine.every: 40
  teacher.imitate_rho: 1.0
param: null
values: []
workers: 2
threads: null
shields:
- 0
teacher: experiments/teach-ieee36-neurips
checkpoint: last
act_rho: null
act_forecast: 1.0
gate: reward
shield_act_rho: null
shield_screen: null
shield_unsafe: null
