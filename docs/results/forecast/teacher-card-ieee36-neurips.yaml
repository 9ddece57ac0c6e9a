format: 1
grid: ieee36-neurips
dataset: null
seed: 1000
episodes: 40
transitions: 2008
topology_changes: 1401
mean_survival: 414.9
danger_rho: 0.85
frame_stack: 1
max_episode_steps: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
wall_seconds: 141.2
magrid: 0.1.0
