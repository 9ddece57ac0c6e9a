"""Evaluation: the episode runner and its metrics, L2RPN scores, saved episodes."""
