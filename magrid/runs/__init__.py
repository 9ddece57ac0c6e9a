"""A training run and what is made from it: its folder (RunDir), the trainer, teacher data, the
trained policy as a Grid2Op agent, and export as an L2RPN submission."""
