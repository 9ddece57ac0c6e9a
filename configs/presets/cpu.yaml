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
# Evaluation during training (SB3's EvalCallback): every 1,000 grid steps, the 4 training windows
# (of 16 screened) on which doing nothing survives least, the best learner in checkpoints/best.pt:
# chosen on training data, so `magrid compare --checkpoint best` may report it.  Seeds from 1000.
# It changes nothing the run learns; `every: 0` turns it off, `split: eval` plays held-out windows.
eval: {every: 1000, episodes: 4, seed: 1000, max_steps: null, split: validation, candidates: 16}
