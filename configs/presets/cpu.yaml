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
# Torch CPU threads: part of the result (another count sums in another order), so fixed here rather
# than derived from the machine; every committed result was trained with 1.
threads: 1
# Evaluation during training (SB3's EvalCallback): 2 held-out episodes every 2,500 grid steps, the
# best learner in checkpoints/best.pt.  Seeds from 1000, apart from `magrid evaluate`'s default 0, as
# best.pt is chosen on these episodes.  It changes nothing the run learns; `every: 0` turns it off.
eval: {every: 2500, episodes: 2, seed: 1000, max_steps: null}
