"""Inspection of a trained run: per-substation policy maps; a walk through its refinements."""
