"""Neural parts: the reusable GNN encoder, actor heads and central critics."""

from magrid.nn.encoder import EncoderConfig, GridEncoder, load_encoder

__all__ = ["EncoderConfig", "GridEncoder", "load_encoder"]
