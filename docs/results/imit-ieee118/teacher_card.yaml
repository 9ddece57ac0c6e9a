format: 1
grid: ieee118
dataset: null
seed: 3000
episodes: 200
transitions: 1191
topology_changes: 1145
mean_survival: 260.41
danger_rho: null
frame_stack: 1
max_episode_steps: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
wall_seconds: 373.2
magrid: 0.1.0
