"""The shared GNN encoder: graph attention over the substation graph of any grid.

In the spirit of SMAAC (the paper's backbone): multi-head attention layers with gated residuals, over
the graph built by :mod:`magrid.grid.graph` (substations as nodes, lines as edges carrying their
loading).  We attend over substations rather than SMAAC's topology elements because it is what fits a
laptop: measured on 2 cores at batch 32, a dense transformer over the 532 elements of the 118-bus
grid costs about 11 s per training step, a 3-layer ``TransformerConv`` over its 118 substations about
70 ms (issue 4; ``scripts/bench_train.py`` re-measures).

The encoder is graph-size agnostic (its weights do not depend on the number of nodes or edges), so a
trained one applies to any grid with the same feature layout; :meth:`GridEncoder.save` /
:meth:`GridEncoder.load` make it a standalone artefact.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn
from torch_geometric.nn import TransformerConv
from torch_geometric.utils import scatter

from magrid.io import atomic_path


@dataclass(frozen=True)
class EncoderConfig:
    node_dim: int
    edge_dim: int
    hidden: int = 64
    heads: int = 4
    layers: int = 3
    dropout: float = 0.0


class GridEncoder(nn.Module):
    """Node embeddings ``h`` (N, hidden) and graph embeddings ``g`` (B, 2 * hidden)."""

    def __init__(self, config: EncoderConfig) -> None:
        super().__init__()
        self.config = config
        d = config.hidden
        if d % config.heads:
            raise ValueError(f"hidden {d} must be divisible by heads {config.heads}")
        self.node_in = nn.Sequential(nn.Linear(config.node_dim, d), nn.LayerNorm(d), nn.ReLU())
        self.edge_in = nn.Sequential(nn.Linear(config.edge_dim, d), nn.ReLU())
        self.convs = nn.ModuleList(
            TransformerConv(
                d, d // config.heads, heads=config.heads, edge_dim=d, dropout=config.dropout, beta=True
            )
            for _ in range(config.layers)
        )
        self.norms = nn.ModuleList(nn.LayerNorm(d) for _ in range(config.layers))
        self.ffs = nn.ModuleList(
            nn.Sequential(nn.Linear(d, 2 * d), nn.ReLU(), nn.Linear(2 * d, d)) for _ in range(config.layers)
        )
        self.dropout = nn.Dropout(config.dropout)

    @property
    def out_dim(self) -> int:
        return self.config.hidden

    def forward(
        self,
        x: torch.Tensor,
        edge_index: torch.Tensor,
        edge_attr: torch.Tensor,
        batch: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.node_in(x)
        e = self.edge_in(edge_attr)
        for conv, norm, ff in zip(self.convs, self.norms, self.ffs, strict=True):
            h = norm(h + self.dropout(conv(h, edge_index, e)))
            h = h + self.dropout(ff(h))
        if batch is None:
            batch = torch.zeros(h.shape[0], dtype=torch.long, device=h.device)
        g = torch.cat(
            [scatter(h, batch, dim=0, reduce="mean"), scatter(h, batch, dim=0, reduce="max")], dim=-1
        )
        return h, g

    # -- standalone artefact -----------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        with atomic_path(path) as tmp:
            torch.save({"config": asdict(self.config), "state_dict": self.state_dict()}, tmp)
        return path

    @classmethod
    def load(cls, path: str | Path, map_location: Any = "cpu") -> GridEncoder:
        blob = torch.load(path, map_location=map_location, weights_only=True)
        encoder = cls(EncoderConfig(**blob["config"]))
        encoder.load_state_dict(blob["state_dict"])
        return encoder
