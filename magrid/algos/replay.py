"""Replay buffer of joint transitions ``(s, {a_i}, executed, r, C_v, C_l, C, s', done, source)``.

A ring buffer of numpy arrays (capacity 5,000 by default, the paper's).  ``sample`` returns a typed
:class:`Batch` of torch tensors, as Stable-Baselines3 does.  Graph features are stored as float16 to
halve memory (frame-stacked 118-bus states are large); everything else is exact.  ``source`` says who
chose the executed action: the policy, the LLM refiner, the PGRL heuristic, the fast greedy expert
(guided exploration and teacher data; the actor also learns to imitate those, see ``sac.bc_weight``),
or the simulation shield (``shield = K > 0`` in training).  A refined transition is
*appended* beside its original, never written over it.  ``state_dict`` / ``load_state_dict`` carry the
whole buffer in checkpoints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import torch

SOURCES = ("policy", "llm", "pgrl", "expert", "shield", "random")  # stored as the index: append only


def discounted_sum(step_rewards: list[float], gamma: float) -> float:
    """A decision step's reward: ``sum_t gamma^t r_t`` over the grid steps it spans."""
    return float(sum(gamma**t * r for t, r in enumerate(step_rewards)))


class Batch(NamedTuple):
    x: torch.Tensor  # (B, n_sub, F)
    edge_attr: torch.Tensor  # (B, n_edges, E)
    slot_mask: torch.Tensor  # (B, S) bool
    joint: torch.Tensor  # (B,) executed joint action
    reward: torch.Tensor  # (B,) summed over the decision step's grid steps
    cost: torch.Tensor  # (B,) mean cost C over those grid steps
    cost_sum: torch.Tensor  # (B,) summed cost (the paper's literal target)
    grid_steps: torch.Tensor  # (B,) grid steps the decision step spans
    next_x: torch.Tensor
    next_edge_attr: torch.Tensor
    next_slot_mask: torch.Tensor
    terminated: torch.Tensor  # (B,) 1.0 on game over (not on truncation)
    index: torch.Tensor  # (B,) buffer rows
    expert: torch.Tensor  # (B,) 1.0 on the expert's rows: it chose what ran, or labelled it (teach --policy)
    imitation: torch.Tensor  # (B,) the joint action an expert row teaches the actor (see Transition)
    keep_rho: torch.Tensor  # (B, n_line) every line's simulated loading under keep; NaN: not recorded
    kept_mask: torch.Tensor  # (B, S) bool: legal slots the coordinator maps to keep (noop_configs: keep)
    next_kept_mask: torch.Tensor


@dataclass
class Transition:
    x: np.ndarray
    edge_attr: np.ndarray
    slot_mask: np.ndarray
    proposals: np.ndarray  # per-agent proposed action index
    joint: int
    reward: float
    cost: float
    cost_sum: float
    cost_voltage: float
    cost_overload: float
    grid_steps: int
    next_x: np.ndarray
    next_edge_attr: np.ndarray
    next_slot_mask: np.ndarray
    terminated: bool
    source: str = "policy"
    episode: int = -1  # training episode counter, for re-simulation
    step: int = -1  # decision step within that episode
    parent: int = -1  # row of the original transition of a refined one
    # what an expert row teaches the actor: -1, the executed joint action; 0, keep (the expert changed
    # the topology where doing nothing was safe too: ``teacher.imitate_rho``); > 0, that joint action
    # (teacher data: the expert's choice, which a ``--policy`` roll-in may not have run)
    imitation: int = -1
    # every line's loading one step after doing nothing in s (simulated; what the loading forecast
    # learns, ``sac.forecast``); None (stored as NaN): not recorded, or keep ends the game
    keep_rho: np.ndarray | None = None
    # the legal slots the coordinator maps to keep in s and s' (``noop_configs: keep``: a configuration
    # equal to the current topology); None (stored as False): none, every other mode
    kept_mask: np.ndarray | None = None
    next_kept_mask: np.ndarray | None = None


class ReplayBuffer:
    def __init__(
        self,
        capacity: int,
        n_nodes: int,
        node_dim: int,
        n_edges: int,
        edge_dim: int,
        n_slots: int,
        n_agents: int,
    ) -> None:
        self.capacity = capacity
        f16, f32 = np.float16, np.float32
        self.data: dict[str, np.ndarray] = {
            "x": np.zeros((capacity, n_nodes, node_dim), f16),
            "edge_attr": np.zeros((capacity, n_edges, edge_dim), f16),
            "slot_mask": np.zeros((capacity, n_slots), bool),
            "proposals": np.zeros((capacity, n_agents), np.int32),
            "joint": np.zeros(capacity, np.int64),
            "reward": np.zeros(capacity, f32),
            "cost": np.zeros(capacity, f32),
            "cost_sum": np.zeros(capacity, f32),
            "cost_voltage": np.zeros(capacity, f32),
            "cost_overload": np.zeros(capacity, f32),
            "grid_steps": np.zeros(capacity, np.int32),
            "next_x": np.zeros((capacity, n_nodes, node_dim), f16),
            "next_edge_attr": np.zeros((capacity, n_edges, edge_dim), f16),
            "next_slot_mask": np.zeros((capacity, n_slots), bool),
            "terminated": np.zeros(capacity, bool),
            "source": np.zeros(capacity, np.int8),
            "episode": np.full(capacity, -1, np.int64),
            "step": np.full(capacity, -1, np.int64),
            "parent": np.full(capacity, -1, np.int64),
            "refined": np.zeros(capacity, bool),
            "imitation": np.full(capacity, -1, np.int64),
            "keep_rho": np.full((capacity, n_edges // 2), np.nan, f32),  # two directed edges a line
            "kept_mask": np.zeros((capacity, n_slots), bool),
            "next_kept_mask": np.zeros((capacity, n_slots), bool),
        }
        self.position = 0
        self.size = 0
        self.added = 0  # transitions ever added: a row's serial number is ``added`` when it was written

    def __len__(self) -> int:
        return self.size

    def add(self, t: Transition) -> int:
        """Append a transition; returns its row."""
        row = self.position
        for key, value in vars(t).items():
            if key == "source":
                value = SOURCES.index(value)
            elif value is None:  # keep_rho not recorded (NaN), no kept slots (False)
                value = False if self.data[key].dtype == bool else np.nan
            self.data[key][row] = value
        self.data["refined"][row] = False
        self.position = (self.position + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self.added += 1
        return row

    def holds(self, row: int, serial: int) -> bool:
        """Whether ``row`` still holds the transition written with ``serial`` (not overwritten)."""
        return 0 <= self.added - 1 - serial < self.capacity and (serial % self.capacity) == row

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        index = rng.integers(0, self.size, size=batch_size)
        d = self.data

        def f(key: str) -> torch.Tensor:
            return torch.from_numpy(d[key][index].astype(np.float32))

        return Batch(
            x=f("x"),
            edge_attr=f("edge_attr"),
            slot_mask=torch.from_numpy(d["slot_mask"][index]),
            joint=torch.from_numpy(d["joint"][index]),
            reward=f("reward"),
            cost=f("cost"),
            cost_sum=f("cost_sum"),
            grid_steps=f("grid_steps"),
            next_x=f("next_x"),
            next_edge_attr=f("next_edge_attr"),
            next_slot_mask=torch.from_numpy(d["next_slot_mask"][index]),
            terminated=f("terminated"),
            index=torch.from_numpy(index),
            expert=torch.from_numpy((d["source"][index] == SOURCES.index("expert")).astype(np.float32)),
            imitation=torch.from_numpy(
                np.where(d["imitation"][index] < 0, d["joint"][index], d["imitation"][index])
            ),
            keep_rho=torch.from_numpy(d["keep_rho"][index]),
            kept_mask=torch.from_numpy(d["kept_mask"][index]),
            next_kept_mask=torch.from_numpy(d["next_kept_mask"][index]),
        )

    def row(self, index: int) -> dict[str, Any]:
        out = {k: v[index] for k, v in self.data.items()}
        out["source"] = SOURCES[int(out["source"])]
        return out

    def state_dict(self) -> dict[str, Any]:
        n = self.size
        return {
            "capacity": self.capacity,
            "position": self.position,
            "size": n,
            "added": self.added,
            "data": {k: v[:n].copy() if n < self.capacity else v.copy() for k, v in self.data.items()},
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["capacity"] != self.capacity:
            raise ValueError(f"buffer capacity {state['capacity']} != {self.capacity}")
        for key, value in state["data"].items():
            self.data[key][: len(value)] = value
        self.position, self.size = int(state["position"]), int(state["size"])
        self.added = int(state.get("added", self.size))
