format: 1
grid: ieee36
dataset: null
seed: 1000
episodes: 40
transitions: 615
topology_changes: 493
mean_survival: 830.725
danger_rho: 0.85
frame_stack: 1
max_episode_steps: null
expert:
  name: greedy
  top: 32
  top_unsafe: 128
  stop_rho: null
wall_seconds: 375.4
magrid: 0.1.0
