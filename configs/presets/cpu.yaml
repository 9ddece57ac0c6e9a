# The laptop preset: a 3-layer TransformerConv of width 64 over substations, no frame stack.
# Chosen by measurement on 2 CPU cores (scripts/bench_train.py).
preset: cpu
model: {hidden: 64, heads: 4, layers: 3, dropout: 0.0, frame_stack: 1, head_hidden: 128, action_dim: 32}
sac:
  gamma: 0.99
  tau: 0.005
  batch_size: 32
  buffer_size: 5000
  lr_actor: 3.0e-4
  lr_critic: 3.0e-4
  lr_encoder: 3.0e-4
  learning_starts: 100
  updates_per_step: 1
