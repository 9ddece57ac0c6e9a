checkpoint: last
act_rho: null
act_forecast: null
gate: null
gate_margin: 0.0
safe_reconnect: null
shield_act_rho: null
shield_screen: null
shield_unsafe: null
shield_choice: null
shield_cost: null
kind: compare
grid: ieee36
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
danger_rho: 0.85
overrides:
  refine.every: 100
param: null
values: []
workers: 2
threads: null
shields:
- 0
- 16
teacher: null
choose: {}
choose_episodes: 20
choose_screen: null
choose_rule: survival
choose_augment: null
