kind: compare
grid: ieee118
methods:
- safety-sac+teacher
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
  eval.every: 0
  refine.every: 40
  teacher.imitate_rho: 1.0
param: null
values: []
workers: 2
threads: null
shields:
- 0
- 16
teacher: experiments/teach-ieee118-200
checkpoint: last
act_rho: null
gate: actor
shield_act_rho: 0.99
shield_screen: 8
shield_unsafe: 128
