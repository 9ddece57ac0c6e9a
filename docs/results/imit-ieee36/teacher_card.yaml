format: 1
grid: ieee36
dataset: null
seed: 3000
episodes: 300
transitions: 4698
topology_changes: 3853
mean_survival: 848.6166666666667
danger_rho: 0.85
frame_stack: 1
max_episode_steps: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
wall_seconds: 946.4
magrid: 0.1.0
