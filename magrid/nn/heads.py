"""Per-agent actor heads and the central critics, over a fixed layout of the union action space.

Layout (:class:`ActionLayout`): the joint actions the coordinator can execute in one step (one
substation at a time) form a union ``U = {keep} + all agents' non-keep configurations``, indexed
``0 .. 1 + A - 1``.  An agent's own choices are its *slots*: its keep plus its configurations.

* :class:`ActorHead`: one head shared by all agents.  Slot logits are ``phi(h_sub) . e_slot + b_slot``
  with ``h_sub`` the agent's substation embedding (detached: the encoder learns from the critics, as
  in SAC with a shared encoder) and ``e_slot`` a learned embedding of that configuration; masked slots
  get ``-inf``; a softmax per agent gives ``pi_i``.  Each agent needs only its own node: decentralised
  execution.
* :class:`CentralCritic`: ``Q(s, j) = phi([g ; h_sub(j)]) . e_j + b_j`` for every joint action ``j`` of
  ``U``, from the graph embedding ``g``, the embedding of the substation ``j`` touches and a learned
  embedding of ``j``; ``Q(s, keep)`` from ``g`` alone.  ``sigmoid=True`` makes it the safety critic
  ``Q_c`` in (0, 1).
* :class:`LineLoadingHead`: every line's loading ahead, from the embeddings of its two ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from magrid.grid.actions import ActionSets


@dataclass(frozen=True)
class ActionLayout:
    """Index maps between agents' actions, slots and the union of joint actions."""

    sub_ids: list[int]  # agent order
    sizes: list[int]  # per agent, keep included

    @classmethod
    def from_action_sets(cls, sets: ActionSets) -> ActionLayout:
        return cls(list(sets.sub_ids), [sets.size(s) for s in sets.sub_ids])

    @property
    def n_agents(self) -> int:
        return len(self.sub_ids)

    @property
    def n_slots(self) -> int:
        return sum(self.sizes)

    @property
    def n_joint(self) -> int:
        """Size of the union: keep + every non-keep configuration."""
        return 1 + sum(n - 1 for n in self.sizes)

    @property
    def slot_agent(self) -> np.ndarray:
        return np.repeat(np.arange(self.n_agents), self.sizes)

    @property
    def slot_offsets(self) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(self.sizes)[:-1]]).astype(np.int64)

    @property
    def joint_agent(self) -> np.ndarray:
        """Agent of each non-keep joint action (length ``n_joint - 1``)."""
        return np.repeat(np.arange(self.n_agents), [n - 1 for n in self.sizes])

    @property
    def joint_slot(self) -> np.ndarray:
        """Slot of each non-keep joint action."""
        offsets = self.slot_offsets
        return np.concatenate([offsets[i] + np.arange(1, n) for i, n in enumerate(self.sizes)]).astype(
            np.int64
        )

    @property
    def joint_actions(self) -> list[tuple[int, int]]:
        """Every non-keep joint action as ``(sub_id, index)``, in joint order (joint index 1, 2, ...)."""
        return [
            (self.sub_ids[agent], index) for agent, size in enumerate(self.sizes) for index in range(1, size)
        ]

    def joint_of(self, sub_id: int, index: int) -> int:
        """Joint index of configuration ``index`` of substation ``sub_id`` (0 for keep): the one
        lookup from what the coordinator executed (by substation) to the critics' joint actions."""
        return self.joint_index(self.sub_ids.index(sub_id), index)

    def joint_index(self, agent: int, index: int) -> int:
        """Joint index of ``index`` of agent ``agent`` (0 for keep)."""
        if index == 0:
            return 0
        return 1 + sum(n - 1 for n in self.sizes[:agent]) + index - 1

    def joint_to_agent_action(self, joint: int) -> tuple[int, int] | None:
        """(agent, index) of a non-keep joint action, None for keep."""
        if joint == 0:
            return None
        rest = joint - 1
        for agent, n in enumerate(self.sizes):
            if rest < n - 1:
                return agent, rest + 1
            rest -= n - 1
        raise IndexError(joint)


def _mlp(inp: int, hidden: int, out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(inp, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, out)
    )


class ActorHead(nn.Module):
    """Slot logits ``phi(h_i) . e_slot + b_slot``: one MLP shared by all agents, one embedding per slot.

    The bilinear form keeps the cost per state at one MLP call per agent plus a dot product per slot,
    which is what makes thousands of configurations affordable on a CPU.
    """

    def __init__(self, layout: ActionLayout, node_dim: int, hidden: int = 128, action_dim: int = 32) -> None:
        super().__init__()
        self.layout = layout
        self.slot_embedding = nn.Embedding(layout.n_slots, action_dim)
        self.slot_bias = nn.Parameter(torch.zeros(layout.n_slots))
        self.phi = _mlp(node_dim, hidden, action_dim)
        self.register_buffer("slot_agent", torch.as_tensor(layout.slot_agent), persistent=False)

    def logits(self, h_agents: torch.Tensor, slot_mask: torch.Tensor) -> torch.Tensor:
        """Masked slot logits (B, S) from agent node embeddings (B, N_agents, d)."""
        per_slot = self.phi(h_agents)[:, self.slot_agent]  # (B, S, a)
        logits = (per_slot * self.slot_embedding.weight).sum(-1) + self.slot_bias
        return logits.masked_fill(~slot_mask, float("-inf"))

    def log_probs(self, logits: torch.Tensor) -> torch.Tensor:
        """Per-agent log-softmax over slots (B, S)."""
        batch, _ = logits.shape
        idx = self.slot_agent.unsqueeze(0).expand(batch, -1)
        peak = torch.full((batch, self.layout.n_agents), float("-inf"), device=logits.device)
        peak = peak.scatter_reduce(1, idx, logits, reduce="amax", include_self=True)
        shifted = logits - peak.gather(1, idx)
        total = torch.zeros_like(peak).scatter_add(1, idx, shifted.exp())
        return shifted - total.log().gather(1, idx)


class CentralCritic(nn.Module):
    """``Q(s, j) = phi([g ; h_i(j)]) . e_j + b_j`` per non-keep joint action; ``Q(s, keep)`` from ``g``."""

    def __init__(
        self,
        layout: ActionLayout,
        node_dim: int,
        graph_dim: int,
        hidden: int = 128,
        action_dim: int = 32,
        sigmoid: bool = False,
    ) -> None:
        super().__init__()
        self.layout = layout
        self.sigmoid = sigmoid
        self.joint_embedding = nn.Embedding(layout.n_joint - 1, action_dim)
        self.joint_bias = nn.Parameter(torch.zeros(layout.n_joint - 1))
        self.keep = _mlp(graph_dim, hidden, 1)
        self.phi = _mlp(graph_dim + node_dim, hidden, action_dim)
        self.register_buffer("joint_agent", torch.as_tensor(layout.joint_agent), persistent=False)

    def forward(self, g: torch.Tensor, h_agents: torch.Tensor) -> torch.Tensor:
        """Q(s, j) for every joint action, (B, n_joint)."""
        batch, n_agents, _ = h_agents.shape
        per_agent = self.phi(torch.cat([g.unsqueeze(1).expand(batch, n_agents, -1), h_agents], dim=-1))
        q_moves = (per_agent[:, self.joint_agent] * self.joint_embedding.weight).sum(-1) + self.joint_bias
        q = torch.cat([self.keep(g), q_moves], dim=1)
        return torch.sigmoid(q) if self.sigmoid else q


class LineLoadingHead(nn.Module):
    """Every line's loading ahead, from the embeddings of its two ends and its own features.

    ``rho_hat(l) = rho_now(l) + phi([h_or(l) ; h_ex(l) ; e_l])``: the head learns the change over
    persistence (a line's loading moves little in one step; the change is what carries information).
    ``e_l`` is the line's edge in its origin -> extremity direction (the first ``n_line`` edges),
    ``rho_now`` its column ``rho_column`` (the newest frame's loading).  A run's learned one-step
    forecast of keep (``sac.forecast``), and the encoder-reuse example's head at any horizon
    (``scripts/encoder_reuse.py``).
    """

    def __init__(
        self, node_dim: int, edge_dim: int, edge_index: np.ndarray, rho_column: int = 0, hidden: int = 64
    ) -> None:
        super().__init__()
        n_line = edge_index.shape[1] // 2
        self.n_line, self.rho_column = n_line, rho_column
        self.register_buffer("line_or", torch.as_tensor(edge_index[0, :n_line]), persistent=False)
        self.register_buffer("line_ex", torch.as_tensor(edge_index[1, :n_line]), persistent=False)
        self.phi = _mlp(2 * node_dim + edge_dim, hidden, 1)

    def forward(self, h_nodes: torch.Tensor, edge_attr: torch.Tensor) -> torch.Tensor:
        """(B, n_line) from node embeddings (B, N, d) and edge features (B, 2 n_line, E)."""
        lines = edge_attr[:, : self.n_line]
        change = self.phi(torch.cat([h_nodes[:, self.line_or], h_nodes[:, self.line_ex], lines], dim=-1))
        return lines[..., self.rho_column] + change.squeeze(-1)


def executed_distribution(
    log_pi: torch.Tensor,
    score: torch.Tensor,
    layout: ActionLayout,
    joint_slot: torch.Tensor,
    joint_agent: torch.Tensor,
    keep_slots: torch.Tensor,
    gate: bool = True,
    kept: torch.Tensor | None = None,
) -> torch.Tensor:
    """Probability of each joint action being the one the coordinator executes, (B, n_joint).

    Every agent ``i`` proposes from ``pi_i``; the coordinator runs the non-keep proposal with the
    highest ``score`` (the critic's value), and with ``gate`` only if that beats the score of keep
    (``score[:, 0]``).  So joint action ``j`` of agent ``i`` runs when ``i`` proposes it, no other agent
    proposes anything scored higher, and (gated) ``score(j) > score(keep)``:

        P(j) = pi_i(j) * prod_{l != i} (1 - sum_{m of l, score(m) > score(j)} pi_l(m))
        P(keep) = 1 - sum_j P(j)

    ``kept`` (B, A) marks joint actions the coordinator maps to keep (``noop_configs: keep``: the
    substation's current configuration): proposing one is proposing keep, so it neither runs nor
    outranks another agent's proposal, and its probability is keep's.  Differentiable in every ``pi``.
    """
    pi = log_pi.exp()
    pi_joint = pi[:, joint_slot]  # (B, A) non-keep joint actions
    if kept is not None:
        pi_joint = pi_joint * (~kept).to(pi_joint.dtype)
    order = torch.argsort(score[:, 1:], dim=1, descending=True)
    pi_sorted = pi_joint.gather(1, order)
    agent_sorted = joint_agent[order]  # (B, A)
    one_hot = torch.nn.functional.one_hot(agent_sorted, layout.n_agents).to(pi.dtype)  # (B, A, N)
    mass = one_hot * pi_sorted.unsqueeze(-1)
    above = torch.cumsum(mass, dim=1) - mass  # mass of each agent's strictly higher-ranked actions
    log_free = torch.log((1.0 - above).clamp_min(1e-8))  # (B, A, N)
    others = log_free.sum(-1) - (log_free * one_hot).sum(-1)
    p_sorted = pi_sorted * others.exp()
    p_joint = torch.zeros_like(pi_joint).scatter(1, order, p_sorted)
    if gate:
        p_joint = p_joint * (score[:, 1:] > score[:, :1]).to(p_joint.dtype)
    p_keep = (1.0 - p_joint.sum(1, keepdim=True)).clamp_min(0.0)
    return torch.cat([p_keep, p_joint], dim=1)
