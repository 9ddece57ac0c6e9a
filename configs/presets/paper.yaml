# The paper's Table "hyperparams": 8 attention heads, d = 128, frame stack 6, dropout 0.1, batch 32,
# buffer 5,000, lr actor 5e-5, critic 1e-4, encoder 5e-5.  Safety-SAC in the paper's literal mode
# (eps_c = 1 with a sigmoid critic, multiplier that only grows; PAPER-NOTES items 1-2): use
# `--preset paper` to reproduce it, `--preset paper-fixed` for the same model with the fixes.
preset: paper
model: {hidden: 128, heads: 8, layers: 3, dropout: 0.1, frame_stack: 6, head_hidden: 128, action_dim: 32}
sac:
  gamma: 0.99
  tau: 0.005
  batch_size: 32
  buffer_size: 5000
  lr_actor: 5.0e-5
  lr_critic: 1.0e-4
  lr_encoder: 5.0e-5
  learning_starts: 200
  updates_per_step: 1
safety_sac: {mode: paper, eps_c: 1.0, beta: 1.0, lambda_init: 1.0, lambda_lr: 0.01, signed_dual: false}
# Torch CPU threads: part of the result (another count sums in another order), so fixed here rather
# than derived from the machine; every committed result was trained with 1.
threads: 1
# Evaluation during training (SB3's EvalCallback): every 2,500 grid steps, the 2 training windows
# (of 16 screened) on which doing nothing survives least, the best learner in checkpoints/best.pt:
# chosen on training data, so `magrid compare --checkpoint best` may report it.  Seeds from 1000.
# It changes nothing the run learns; `every: 0` turns it off, `split: eval` plays held-out windows.
eval: {every: 2500, episodes: 2, seed: 1000, max_steps: null, split: validation, candidates: 16}
