format: 1
grid: ieee36
dataset: null
seed: 3000
episodes: 300
transitions: 4580
topology_changes: 3734
mean_survival: 841.36
danger_rho: 0.85
frame_stack: 1
max_episode_steps: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
wall_seconds: 1594.2
magrid: 0.1.0
