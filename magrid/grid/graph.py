"""Observation -> graph of the grid: substations as nodes, lines as edges, with a frame stack.

The graph's shape never changes within a grid: every substation is a node and every line two directed
edges (a disconnected line keeps its edges with status 0), so a batch is built by index offsets into
one fixed ``edge_index`` rather than by ``Batch.from_data_list`` at every step.  Features are plain
numpy (float32) so that the environment needs no torch; :func:`to_pyg` and :func:`batch_graphs` turn
them into torch-geometric objects for the encoder.

Node features (per substation): load P and Q and generation P (over the grid's largest generator
Pmax), storage P (over the largest storage power), busbar-2 share of its elements, cooldown (over
the grid's maximum), number of energised buses minus one, lowest and highest per-unit bus voltage
minus 1, max loading of its lines.
Edge features (per directed edge): rho, signed loading at this end (+ when power leaves it), status,
cooldown, overflow time, and the busbar of each end (0/1).
"""

from __future__ import annotations

import copy
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from magrid.grid.safety import SafetyModel

NODE_FEATURES = (
    "load_p",
    "load_q",
    "gen_p",
    "storage_p",
    "busbar2_share",
    "cooldown",
    "split",
    "v_min_pu",
    "v_max_pu",
    "max_rho",
)
EDGE_FEATURES = ("rho", "p_end", "status", "cooldown", "overflow", "bus_here", "bus_there")


@dataclass(frozen=True)
class GridGraph:
    """One (frame-stacked) graph: node features (n_sub, F*k), edge features (2*n_line, E*k)."""

    x: np.ndarray
    edge_attr: np.ndarray
    edge_index: np.ndarray  # (2, 2 * n_line), fixed for the grid

    @property
    def num_nodes(self) -> int:
        return self.x.shape[0]


class GraphBuilder:
    """Turns observations into :class:`GridGraph` s, keeping the last ``frame_stack`` frames."""

    def __init__(self, env: Any, safety: SafetyModel, frame_stack: int = 1) -> None:
        cls = type(env)
        self.n_sub = int(cls.n_sub)
        self.n_line = int(cls.n_line)
        self.frame_stack = frame_stack
        self.safety = safety
        or_sub = np.asarray(cls.line_or_to_subid)
        ex_sub = np.asarray(cls.line_ex_to_subid)
        self.edge_index = np.stack(
            [np.concatenate([or_sub, ex_sub]), np.concatenate([ex_sub, or_sub])]
        ).astype(np.int64)
        self._load_sub = np.asarray(cls.load_to_subid)
        self._gen_sub = np.asarray(cls.gen_to_subid)
        self._storage_sub = np.asarray(cls.storage_to_subid)
        self._pos_sub = np.repeat(np.arange(self.n_sub), np.asarray(cls.sub_info))
        self._sub_size = np.asarray(cls.sub_info, dtype=np.float32)
        self._or_pos = np.asarray(cls.line_or_pos_topo_vect)
        self._ex_pos = np.asarray(cls.line_ex_pos_topo_vect)
        # fixed scales from the grid's description, never from a state: features must mean the same in
        # every environment built for the grid (training, evaluation, another process)
        self._gen_scale = max(float(np.max(cls.gen_pmax)) if cls.n_gen else 1.0, 1.0)
        self._load_scale = self._gen_scale
        self._storage_scale = max(float(np.max(cls.storage_max_p_prod)) if cls.n_storage else 1.0, 1.0)
        params = env.parameters
        self._cooldown_sub = max(float(params.NB_TIMESTEP_COOLDOWN_SUB), 1.0)
        self._cooldown_line = max(float(params.NB_TIMESTEP_COOLDOWN_LINE), 1.0)
        self._overflow = max(float(params.NB_TIMESTEP_OVERFLOW_ALLOWED), 1.0)
        # lines at each substation, padded with index n_line (a zero) so a max over rows is one call
        lines_at = [np.flatnonzero((or_sub == s) | (ex_sub == s)) for s in range(self.n_sub)]
        width = max(1, max(len(x) for x in lines_at))
        self._node_lines = np.full((self.n_sub, width), self.n_line)
        for s, lines in enumerate(lines_at):
            self._node_lines[s, : len(lines)] = lines
        self._frames: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=frame_stack)

    @property
    def node_dim(self) -> int:
        return len(NODE_FEATURES) * self.frame_stack

    @property
    def edge_dim(self) -> int:
        return len(EDGE_FEATURES) * self.frame_stack

    def frame(self, obs: Any) -> tuple[np.ndarray, np.ndarray]:
        """Node and edge features of one observation (no stacking)."""
        n = self.n_sub
        x = np.zeros((n, len(NODE_FEATURES)), dtype=np.float32)
        x[:, 0] = np.bincount(self._load_sub, obs.load_p, n) / self._load_scale
        x[:, 1] = np.bincount(self._load_sub, obs.load_q, n) / self._load_scale
        x[:, 2] = np.bincount(self._gen_sub, obs.gen_p, n) / self._gen_scale
        if self._storage_sub.size:
            x[:, 3] = np.bincount(self._storage_sub, obs.storage_power, n) / self._storage_scale
        topo = np.asarray(obs.topo_vect)
        x[:, 4] = np.bincount(self._pos_sub, topo == 2, n) / self._sub_size
        x[:, 5] = np.asarray(obs.time_before_cooldown_sub) / self._cooldown_sub
        v_min, v_max, buses = self.safety.substation_voltage_range(obs)
        x[:, 6] = buses - 1
        energised = buses > 0
        x[energised, 7] = v_min[energised] - 1.0
        x[energised, 8] = v_max[energised] - 1.0
        rho = np.asarray(obs.rho, dtype=np.float32)
        x[:, 9] = np.append(rho, np.float32(0))[self._node_lines].max(axis=1)

        m = self.n_line
        e = np.zeros((2 * m, len(EDGE_FEATURES)), dtype=np.float32)
        e[:, 0] = np.concatenate([rho, rho])
        e[:m, 1] = np.sign(obs.p_or) * rho
        e[m:, 1] = np.sign(obs.p_ex) * rho
        status = np.asarray(obs.line_status, dtype=np.float32)
        e[:, 2] = np.concatenate([status, status])
        cooldown = np.asarray(obs.time_before_cooldown_line) / self._cooldown_line
        e[:, 3] = np.concatenate([cooldown, cooldown])
        overflow = np.asarray(obs.timestep_overflow) / self._overflow
        e[:, 4] = np.concatenate([overflow, overflow])
        bus_or = (topo[self._or_pos] == 2).astype(np.float32)
        bus_ex = (topo[self._ex_pos] == 2).astype(np.float32)
        e[:m, 5], e[m:, 5] = bus_or, bus_ex
        e[:m, 6], e[m:, 6] = bus_ex, bus_or
        return x, e

    def fork(self) -> GraphBuilder:
        """A copy whose frame stack goes its own way (a forked environment's); the rest is shared."""
        twin = copy.copy(self)
        twin._frames = deque(self._frames, maxlen=self._frames.maxlen)
        return twin

    def reset(self, obs: Any) -> GridGraph:
        self._frames.clear()
        frame = self.frame(obs)
        for _ in range(self.frame_stack):
            self._frames.append(frame)
        return self._stacked()

    def push(self, obs: Any) -> GridGraph:
        self._frames.append(self.frame(obs))
        return self._stacked()

    def _stacked(self) -> GridGraph:
        x = np.concatenate([f[0] for f in self._frames], axis=1)
        e = np.concatenate([f[1] for f in self._frames], axis=1)
        return GridGraph(x, e, self.edge_index)


def to_pyg(graph: GridGraph) -> Any:
    """A ``torch_geometric.data.Data`` of one graph."""
    import torch
    from torch_geometric.data import Data

    return Data(
        x=torch.from_numpy(graph.x),
        edge_index=torch.from_numpy(graph.edge_index),
        edge_attr=torch.from_numpy(graph.edge_attr),
    )


def batch_graphs(xs: np.ndarray, edge_attrs: np.ndarray, edge_index: np.ndarray) -> Any:
    """A torch-geometric ``Batch`` of ``B`` graphs of one grid, by index offsets.

    ``xs``: (B, n_sub, F); ``edge_attrs``: (B, n_edges, E); ``edge_index``: the grid's (2, n_edges).
    """
    import torch
    from torch_geometric.data import Batch

    batch_size, n_nodes, _ = xs.shape
    offsets = (np.arange(batch_size) * n_nodes)[:, None, None]
    index = (edge_index[None] + offsets).transpose(1, 0, 2).reshape(2, -1)
    return Batch(
        x=torch.from_numpy(xs.reshape(batch_size * n_nodes, -1)),
        edge_index=torch.from_numpy(np.ascontiguousarray(index)),
        edge_attr=torch.from_numpy(edge_attrs.reshape(-1, edge_attrs.shape[-1])),
        batch=torch.arange(batch_size).repeat_interleave(n_nodes),
        ptr=torch.arange(batch_size + 1) * n_nodes,
    )
