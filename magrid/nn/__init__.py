"""Neural parts: the reusable GNN encoder, actor heads and central critics.

A trained run's encoder: :func:`magrid.runs.rundir.load_encoder` (``magrid.load_encoder``).
"""

from magrid.nn.encoder import EncoderConfig, GridEncoder

__all__ = ["EncoderConfig", "GridEncoder"]
