kind: compare
grid: ieee36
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
danger_rho: 0.85
overrides: {}
param: null
values: []
workers: 1
threads: null
shields:
- 16
teacher: experiments/teach-ieee36
checkpoint: best
act_rho: null
gate: reward
shield_act_rho: 0.85
shield_screen: 8
shield_unsafe: 128
