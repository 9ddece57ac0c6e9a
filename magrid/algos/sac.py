"""Discrete multi-agent (Safety-)SAC with a shared encoder and central critics.

Readable top to bottom; each loss is written once, with the paper's equation beside it.

Decentralised actors ``pi_i`` (one shared head, see :mod:`magrid.nn.heads`) propose; the coordinator
runs the proposal the central reward critic values most.  Expectations over actions are exact (no
reparameterisation): :func:`~magrid.nn.heads.executed_distribution` gives the probability ``P(j|s)``
that joint action ``j`` is the one executed, so

    V(s) = sum_j P(j|s) Q(s, j) + sum_i alpha_i H(pi_i(.|s))

A decision step may span ``k`` grid steps (safe steps are skipped), so the discount is ``gamma^k``.
``method="sac"`` is the baseline: the safety critic is still trained (on a detached encoder) for
logging, but neither the encoder nor the actors see it, and lambda stays 0.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, NamedTuple

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from magrid.algos.replay import Batch
from magrid.algos.safety_sac import LagrangeMultiplier, safety_hinge, safety_target
from magrid.config import TrainConfig
from magrid.nn.encoder import EncoderConfig, GridEncoder
from magrid.nn.heads import ActionLayout, ActorHead, CentralCritic, LineLoadingHead, executed_distribution


@contextmanager
def eval_mode(model: nn.Module) -> Iterator[None]:
    """``model`` in eval mode for one call, its mode restored after.  Free when it is in eval mode
    already (acting): ``train()`` / ``eval()`` walk every submodule, 5 ms of a 100 ms shield decision."""
    if not model.training:
        yield
        return
    model.eval()
    try:
        yield
    finally:
        model.train()


class EncodedState(NamedTuple):
    """One state through the encoder (a batch of one): what the actor, the critics and the loading
    forecast all read, so a decision that needs several of them runs the encoder once."""

    nodes: torch.Tensor  # (1, n_nodes, d): every node's embedding
    graph: torch.Tensor  # (1, 2d)
    edge_attr: torch.Tensor  # (1, n_edges, edge_dim): the forecast reads the lines' features too


class MultiAgentModel(nn.Module):
    """Encoder, actor head, twin reward critics and the safety critic of one grid; with
    ``sac.forecast`` also the loading forecast (every line's loading under keep), with
    ``sac.loading_critic`` the loading critic (each joint action's change of the max loading)."""

    def __init__(
        self,
        layout: ActionLayout,
        agent_nodes: list[int],
        node_dim: int,
        edge_dim: int,
        n_nodes: int,
        edge_index: np.ndarray,
        config: TrainConfig,
    ) -> None:
        super().__init__()
        m = config.model
        self.layout = layout
        self.n_nodes = n_nodes
        self.register_buffer("edge_index", torch.as_tensor(edge_index, dtype=torch.long), persistent=False)
        self.encoder = GridEncoder(EncoderConfig(node_dim, edge_dim, m.hidden, m.heads, m.layers, m.dropout))
        d, gd = m.hidden, 2 * m.hidden
        self.actor = ActorHead(layout, d, m.head_hidden, m.action_dim)
        self.q1 = CentralCritic(layout, d, gd, m.head_hidden, m.action_dim)
        self.q2 = CentralCritic(layout, d, gd, m.head_hidden, m.action_dim)
        self.qc = CentralCritic(layout, d, gd, m.head_hidden, m.action_dim, sigmoid=True)
        rho_column = (m.frame_stack - 1) * (edge_dim // m.frame_stack)  # the newest frame's rho
        self.forecast = (
            LineLoadingHead(d, edge_dim, edge_index, rho_column, m.head_hidden)
            if config.sac.forecast
            else None
        )
        self.loading = (  # a critic of the same form, its target the simulated loading (loading_loss)
            CentralCritic(layout, d, gd, m.head_hidden, m.action_dim) if config.sac.loading_critic else None
        )
        self.register_buffer("agent_nodes", torch.as_tensor(agent_nodes, dtype=torch.long), persistent=False)
        self.register_buffer("joint_slot", torch.as_tensor(layout.joint_slot), persistent=False)
        self.register_buffer("joint_agent", torch.as_tensor(layout.joint_agent), persistent=False)
        self.register_buffer("keep_slots", torch.as_tensor(layout.slot_offsets), persistent=False)

    def encode(self, x: torch.Tensor, edge_attr: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Agent node embeddings (B, N_agents, d) and graph embeddings (B, 2d) of a batch of states."""
        h, g = self.encode_nodes(x, edge_attr)
        return h[:, self.agent_nodes], g

    def encode_nodes(self, x: torch.Tensor, edge_attr: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Every node's embedding (B, n_nodes, d) and graph embeddings (B, 2d) of a batch of states.

        The batch is built by index offsets into the grid's fixed edge index (no ``Batch`` objects).
        """
        b = x.shape[0]
        dev = x.device
        offsets = (torch.arange(b, device=dev) * self.n_nodes).view(b, 1, 1)
        index = (self.edge_index.unsqueeze(0) + offsets).permute(1, 0, 2).reshape(2, -1)
        node_batch = torch.arange(b, device=dev).repeat_interleave(self.n_nodes)
        h, g = self.encoder(
            x.reshape(b * self.n_nodes, -1), index, edge_attr.reshape(-1, edge_attr.shape[-1]), node_batch
        )
        return h.view(b, self.n_nodes, -1), g

    def policy(self, h_agents: torch.Tensor, slot_mask: torch.Tensor) -> torch.Tensor:
        """Per-agent log-probabilities over slots (B, S)."""
        return self.actor.log_probs(self.actor.logits(h_agents, slot_mask))

    def distribution(
        self, log_pi: torch.Tensor, score: torch.Tensor, kept_mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        kept = None if kept_mask is None else kept_mask[:, self.joint_slot]
        return executed_distribution(
            log_pi, score, self.layout, self.joint_slot, self.joint_agent, self.keep_slots, kept=kept
        )


def build_model(layout: ActionLayout, graphs: Any, config: TrainConfig) -> MultiAgentModel:
    """The model of a grid: its agents (``layout``), the graph the encoder reads (``graphs``, a
    :class:`~magrid.grid.graph.GraphBuilder`: feature sizes, nodes, edges) and the run's settings."""
    return MultiAgentModel(
        layout, layout.sub_ids, graphs.node_dim, graphs.edge_dim, graphs.n_sub, graphs.edge_index, config
    )


def entropies(log_pi: torch.Tensor, slot_agent: torch.Tensor, n_agents: int) -> torch.Tensor:
    """Entropy of each agent's policy, (B, N_agents)."""
    # masked actions have log pi = -inf; zero them *before* the product (a where() after it would
    # still send NaN gradients through the -inf branch)
    safe_log_pi = log_pi.masked_fill(~torch.isfinite(log_pi), 0.0)
    p_log_p = log_pi.exp() * safe_log_pi
    idx = slot_agent.unsqueeze(0).expand_as(log_pi)
    return -torch.zeros(log_pi.shape[0], n_agents, device=log_pi.device).scatter_add(1, idx, p_log_p)


def behaviour_cloning(
    log_pi: torch.Tensor,
    joint: torch.Tensor,
    expert: torch.Tensor,
    layout_index: tuple[torch.Tensor, torch.Tensor, torch.Tensor],
) -> torch.Tensor:
    """Cross-entropy of every agent's policy towards the expert's joint action (0 without expert rows).

    The expert's joint action changes one substation: that agent's target is the configuration it
    ran, every other agent's target is keep.  ``L_bc = -mean_expert_rows mean_i log pi_i(target_i)``.
    """
    keep_slot, joint_agent, joint_slot = layout_index
    batch, n_agents = joint.shape[0], keep_slot.shape[0]
    targets = keep_slot.unsqueeze(0).expand(batch, n_agents).clone()
    changed = joint > 0
    which = (joint - 1).clamp_min(0)
    rows = torch.nonzero(changed).squeeze(1)
    targets[rows, joint_agent[which[rows]]] = joint_slot[which[rows]]
    log_p = log_pi.gather(1, targets).clamp_min(-1e4)  # an illegal target (none expected) stays finite
    per_row = -log_p.mean(1)
    return (per_row * expert).sum() / expert.sum().clamp_min(1.0)


# the loading critic's targets and loss (sac.loading_critic; not in the paper)
GAME_OVER_LOADING = 2.0  # a simulated game over counts as this max loading (lines trip at 2)
LOADING_TAU = 0.02  # temperature of the listwise loss: differences of 0.02 in max loading matter


def loading_targets(candidate_rho: np.ndarray) -> np.ndarray:
    """What the loading critic learns of each state's joint actions (teacher data's ``candidate_rho``:
    keep first, NaN where the masks refuse one, inf where it ends the game): the change of the simulated
    max loading against keep's, ``d_j = clip(min(rho_j, 2) - min(rho_keep, 2), -0.3, 0.5)``, NaN kept.

    Capped and clipped so that a game over and a large drop stay comparable to the moves a decision
    weighs (keep's own target is 0)."""
    rho = np.asarray(candidate_rho, dtype=np.float64)
    capped = np.minimum(np.nan_to_num(rho, nan=0.0, posinf=GAME_OVER_LOADING), GAME_OVER_LOADING)
    delta = np.clip(capped - capped[:, :1], -0.3, 0.5)
    delta[np.isnan(rho)] = np.nan
    delta[:, 0] = 0.0
    return delta.astype(np.float32)


def loading_loss(predicted: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """The loading critic's loss over a batch of states (``predicted``, ``target``: (B, n_joint), keep
    first, NaN targets left out).

    ``L_load = CE(softmax(-d / tau), softmax(-d_hat / tau)) + 0.1 SmoothL1(d_hat, d)``: listwise, as a
    decision reads it (the top of each state's ranking matters, not every configuration's value), plus
    a small regression that keeps the scale, which a gate margin reads.  A one-step ranking critic in
    the spirit of PARL's top-k simulation, learned so that no simulation is needed at decision."""
    legal = ~torch.isnan(target)
    far = torch.tensor(-1e9, device=predicted.device)
    wanted = torch.softmax(torch.where(legal, -target / LOADING_TAU, far), 1)
    log_chosen = torch.log_softmax(torch.where(legal, -predicted / LOADING_TAU, far), 1)
    listwise = -(wanted * log_chosen).sum(1).mean()
    scale = F.smooth_l1_loss(predicted[legal], target[legal], beta=0.02)
    return listwise + 0.1 * scale


# the parts of the target network that the targets of eqs. yr and yc read: the encoder and the critics
TARGET_PARTS = ("encoder", "q1", "q2", "qc")


class Learner:
    """Networks, targets, optimisers, temperatures and the multiplier; ``update`` is one gradient step."""

    def __init__(self, model: MultiAgentModel, config: TrainConfig) -> None:
        self.config = config
        self.model = model
        self.target = copy.deepcopy(model)
        for p in self.target.parameters():
            p.requires_grad_(False)
        sac = config.sac
        self.safe = config.safe
        self.normalised = config.safety_sac.mode == "normalised"
        critic_params = [*model.q1.parameters(), *model.q2.parameters(), *model.qc.parameters()]
        self.critic_opt = torch.optim.Adam(
            [
                {"params": model.encoder.parameters(), "lr": sac.lr_encoder},
                {"params": critic_params, "lr": sac.lr_critic},
            ]
        )
        self.actor_opt = torch.optim.Adam(model.actor.parameters(), lr=sac.lr_actor)

        def through_encoder(
            head: nn.Module, lr: float, lr_encoder: float = sac.lr_encoder
        ) -> torch.optim.Adam:
            """An optimiser of ``head`` and the shared encoder: a loss with its own step (the encoder
            at its own learning rate, unless given another)."""
            groups = [{"params": model.encoder.parameters(), "lr": lr_encoder}]
            return torch.optim.Adam([*groups, {"params": head.parameters(), "lr": lr}])

        # ``imitate``: behaviour cloning through the encoder; ``sac.forecast``: the loading forecast;
        # ``sac.loading_critic``: the loading critic
        self.imitation_opt = through_encoder(model.actor, sac.lr_actor)
        self.forecast_opt = None if model.forecast is None else through_encoder(model.forecast, sac.lr_critic)
        self.loading_opt = None
        if model.loading is not None:  # sac.lr_loading, where set, moves the head and the encoder alike
            self.loading_opt = through_encoder(
                model.loading, sac.lr_loading or sac.lr_critic, sac.lr_loading or sac.lr_encoder
            )
        n_agents = model.layout.n_agents
        self.device = torch.device(config.device)
        model.to(self.device)
        self.target.to(self.device)
        self.log_alpha = torch.full(
            (n_agents,), float(np.log(sac.alpha_init)), device=self.device, requires_grad=True
        )
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=sac.lr_alpha)
        ss = config.safety_sac
        self.multiplier = LagrangeMultiplier(
            ss.lambda_init if self.safe else 0.0, ss.lambda_lr, ss.signed_dual
        )
        self.slot_agent = torch.as_tensor(model.layout.slot_agent, device=self.device)
        layout = model.layout
        self.layout_index = (  # keep slot of each agent; agent and slot of each non-keep joint action
            torch.as_tensor(layout.slot_offsets, device=self.device),
            torch.as_tensor(layout.joint_agent, device=self.device),
            torch.as_tensor(layout.joint_slot, device=self.device),
        )
        self.updates = 0

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.exp().detach()

    def target_entropy(self, slot_mask: torch.Tensor) -> torch.Tensor:
        """``ratio * log(number of legal actions)`` per agent, (B, N_agents)."""
        legal = torch.zeros(
            slot_mask.shape[0], self.model.layout.n_agents, device=slot_mask.device
        ).scatter_add(1, self.slot_agent.unsqueeze(0).expand_as(slot_mask), slot_mask.float())
        return self.config.sac.target_entropy_ratio * torch.log(legal.clamp_min(1.0))

    def update(self, batch: Batch, train_actor: bool = True) -> dict[str, float]:
        """One gradient step of the critics, the encoder, the multiplier, the actor and the temperatures
        (``train_actor=False``: the critics', encoder's and multiplier's only; ``imitate`` trains the
        actor then)."""
        cfg, m, n_agents = self.config, self.model, self.model.layout.n_agents
        batch = Batch(*(t.to(self.device) for t in batch))
        discount = torch.pow(torch.tensor(cfg.sac.gamma, device=self.device), batch.grid_steps)
        not_done = 1.0 - batch.terminated

        # ---- targets (eqs. yr, yc): expectations over the executed-action distribution at s' ----
        with torch.no_grad():
            h_next, _ = m.encode(batch.next_x, batch.next_edge_attr)
            log_pi_next = m.policy(h_next, batch.next_slot_mask)
            th_next, tg_next = self.target.encode(batch.next_x, batch.next_edge_attr)
            q_next = torch.min(self.target.q1(tg_next, th_next), self.target.q2(tg_next, th_next))
            p_next = m.distribution(log_pi_next, q_next, batch.next_kept_mask)
            h_ent_next = entropies(log_pi_next, self.slot_agent, n_agents)
            v_next = (p_next * q_next).sum(1) + (self.alpha * h_ent_next).sum(1)
            y_r = batch.reward + discount * not_done * v_next  # eq. yr
            vc_next = (p_next * self.target.qc(tg_next, th_next)).sum(1)
            y_c = safety_target(
                batch.cost, batch.cost_sum, discount, vc_next, not_done, self.normalised
            )  # eq. yc

        # ---- critic and encoder (eqs. Lr, Lc, Lenc) ----
        h_nodes, g = m.encode_nodes(batch.x, batch.edge_attr)
        h = h_nodes[:, m.agent_nodes]
        j = batch.joint.unsqueeze(1)
        q1 = m.q1(g, h).gather(1, j).squeeze(1)
        q2 = m.q2(g, h).gather(1, j).squeeze(1)
        loss_r = F.mse_loss(q1, y_r) + F.mse_loss(q2, y_r)  # eq. Lr, twin
        # the baseline's safety critic learns on a detached encoder, for logging only
        qc_all = m.qc(g, h) if self.safe else m.qc(g.detach(), h.detach())
        qc = qc_all.gather(1, j).squeeze(1)
        loss_c = F.mse_loss(qc, y_c)  # eq. Lc
        lam = self.multiplier.value
        loss_enc = loss_r + (lam * loss_c if self.safe else loss_c)  # eq. Lenc: L_r + lambda_c L_c
        forecast_grads = self._forecast_gradients(h_nodes, batch)  # before backward frees the graph
        self._descend(self.critic_opt, loss_enc)
        losses_f = self._forecast_step(forecast_grads)

        # ---- Lagrange multiplier (Algorithm 1): lambda <- [lambda + eta L_co]_+ ----
        mean_qc = float(qc.detach().mean())
        if self.safe:
            self.multiplier.update(mean_qc, cfg.safety_sac.eps_c)

        losses = {
            "loss/reward_critic": loss_r.item(),
            "loss/safety_critic": loss_c.item(),
            "loss/encoder": loss_enc.item(),
            **losses_f,
            "q/reward": float(q1.detach().mean()),
            "q/safety": mean_qc,
            "Metrics/LagrangeMultiplier": self.multiplier.value,
        }
        if train_actor:
            losses.update(self._actor_step(batch, h.detach(), g.detach()))
        self._soft_update()
        return losses

    def _forecast_gradients(self, h_nodes: torch.Tensor, batch: Batch) -> tuple[float, list[Any]] | None:
        """``sac.forecast``: the loading forecast's loss and its gradients for the encoder and the head,
        from the critic step's embeddings (None: no forecast, or no row with keep's simulation).

        ``L_f = mean_{rows, lines} (rho_hat(s, l) - rho_keep(s, l))^2`` (not in the paper), with
        ``rho_keep`` every line's loading one step after doing nothing in ``s`` (simulated when ``s``
        was stored).  Keep's max loading decides whether acting is needed at all (the shield asks the
        simulator; the pure policy can ask this head, ``act_forecast``), and learning it makes the
        encoder carry the grid's flows, not only what the critics need.  Its own Adam step, as
        :meth:`imitate`'s: the reward critic's loss is 10^4-10^5 times larger, so a weighted sum would
        leave the encoder to the critics alone.
        """
        m = self.model
        recorded = torch.isfinite(batch.keep_rho).all(1)
        if m.forecast is None or not bool(recorded.any()):
            return None
        predicted = m.forecast(h_nodes[recorded], batch.edge_attr[recorded])
        loss_f = F.mse_loss(predicted, batch.keep_rho[recorded])
        params = [p for group in self.forecast_opt.param_groups for p in group["params"]]
        return loss_f.item(), list(torch.autograd.grad(loss_f, params, retain_graph=True, allow_unused=True))

    def _forecast_step(self, forecast: tuple[float, list[Any]] | None) -> dict[str, float]:
        """The forecast's optimiser step on the gradients of :meth:`_forecast_gradients`."""
        if forecast is None:
            return {}
        loss_f, grads = forecast
        params = [p for group in self.forecast_opt.param_groups for p in group["params"]]
        for p, g in zip(params, grads, strict=True):
            p.grad = g
        nn.utils.clip_grad_norm_(params, self.config.sac.grad_clip)
        self.forecast_opt.step()
        self.forecast_opt.zero_grad()
        return {"loss/forecast": loss_f}

    def _actor_step(self, batch: Batch, h_d: torch.Tensor, g_d: torch.Tensor) -> dict[str, float]:
        """The actor and temperature steps of ``update`` on its detached embeddings."""
        cfg, m, n_agents = self.config, self.model, self.model.layout.n_agents
        # ---- actor (eqs. Lpir, Lpic, Lpi) on the detached embeddings, with the updated critics ----
        with torch.no_grad():
            q_all = torch.min(m.q1(g_d, h_d), m.q2(g_d, h_d))
            qc_now = m.qc(g_d, h_d)
        log_pi = m.policy(h_d, batch.slot_mask)
        p = m.distribution(log_pi, q_all, batch.kept_mask)
        h_ent = entropies(log_pi, self.slot_agent, n_agents)
        loss_pi_r = -((p * q_all).sum(1) + (self.alpha * h_ent).sum(1)).mean()  # eq. Lpir
        loss_pi_c = (p * safety_hinge(qc_now, cfg.safety_sac.eps_c)).sum(1).mean()  # eq. Lpic
        loss_pi = loss_pi_r + (cfg.safety_sac.beta * loss_pi_c if self.safe else 0.0)  # eq. Lpi
        loss_bc = behaviour_cloning(log_pi, batch.imitation, batch.expert, self.layout_index)
        if cfg.sac.bc_weight > 0:  # the expert teaches: L_pi + w_bc L_bc (not in the paper)
            loss_pi = loss_pi + cfg.sac.bc_weight * loss_bc
        self._descend(self.actor_opt, loss_pi)

        # ---- temperatures, one per agent: move H(pi_i) towards its target ----
        gap = (h_ent.detach() - self.target_entropy(batch.slot_mask)).mean(0)
        loss_alpha = (self.log_alpha * gap).sum()
        self.alpha_opt.zero_grad()
        loss_alpha.backward()
        self.alpha_opt.step()
        return {
            "loss/actor": loss_pi.item(),
            "loss/actor_safety": loss_pi_c.item(),
            "loss/alpha": loss_alpha.item(),
            "loss/bc": loss_bc.item(),
            "alpha/mean": float(self.alpha.mean()),
            "entropy/mean": float(h_ent.detach().mean()),
        }

    def _descend(self, optimiser: torch.optim.Optimizer, loss: torch.Tensor) -> None:
        """One gradient step of ``optimiser`` on ``loss``, the gradients of every parameter it holds
        clipped together at ``sac.grad_clip``."""
        optimiser.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(
            [p for group in optimiser.param_groups for p in group["params"]], self.config.sac.grad_clip
        )
        optimiser.step()

    def _soft_update(self) -> None:
        """Target networks follow: ``theta' <- (1 - tau) theta' + tau theta``; one update counted.
        Only the parts a target value reads follow (``TARGET_PARTS``): the copy's actor, loading
        forecast and loading critic are never read, so following them would be a head's work each."""
        tau = self.config.sac.tau
        with torch.no_grad():
            for part in TARGET_PARTS:
                followed, online = getattr(self.target, part), getattr(self.model, part)
                for p_t, p_o in zip(followed.parameters(), online.parameters(), strict=True):
                    p_t.mul_(1 - tau).add_(p_o, alpha=tau)
        self.updates += 1

    def imitate(self, batch: Batch) -> dict[str, float]:
        """Behaviour cloning through the encoder (not in the paper): the teacher pre-training's actor
        step (``teacher.actor: imitate``), and after each update with ``sac.imitate``.

        ``update`` trains the actor on detached embeddings, so the encoder holds only what the critics
        need -- and critics warm-started on a few hundred expert transitions rank the expert's own
        choice first almost never (``scripts/decision_agreement.py``).  The expert's decisions are the
        reliable signal, so ``L_bc`` (:func:`behaviour_cloning`) trains the encoder and the actor
        together, and the critics learn on that encoder in ``update``.  A batch without expert rows
        changes nothing (no optimiser step: Adam's momentum would move the weights anyway).
        """
        m = self.model
        batch = Batch(*(t.to(self.device) for t in batch))
        if not bool(batch.expert.any()):
            return {"loss/bc": 0.0}
        h, _ = m.encode(batch.x, batch.edge_attr)
        log_pi = m.policy(h, batch.slot_mask)
        loss_bc = behaviour_cloning(log_pi, batch.imitation, batch.expert, self.layout_index)
        self._descend(self.imitation_opt, loss_bc)
        return {"loss/bc": loss_bc.item()}

    def learn_loading(
        self, x: torch.Tensor, edge_attr: torch.Tensor, target: torch.Tensor
    ) -> dict[str, float]:
        """One step of the loading critic and the encoder on a batch of teacher states
        (:func:`loading_loss` towards :func:`loading_targets`); its own Adam step, as the forecast's."""
        m = self.model
        assert m.loading is not None and self.loading_opt is not None
        x, edge_attr, target = x.to(self.device), edge_attr.to(self.device), target.to(self.device)
        h, g = m.encode(x, edge_attr)
        values = m.loading(g, h)
        loss = loading_loss(values - values[:, :1], target)
        self._descend(self.loading_opt, loss)
        return {"loss/loading": loss.item()}

    # -- acting ------------------------------------------------------------------------------------
    @torch.no_grad()
    def encode_state(self, x: np.ndarray, edge_attr: np.ndarray) -> EncodedState:
        """One state's embeddings (eval mode), for :meth:`evaluate_encoded` and :meth:`forecast_encoded`."""
        m = self.model
        with eval_mode(m):
            e = torch.from_numpy(np.asarray(edge_attr, np.float32)[None]).to(self.device)
            nodes, graph = m.encode_nodes(
                torch.from_numpy(np.asarray(x, np.float32)[None]).to(self.device), e
            )
        return EncodedState(nodes, graph, e)

    @torch.no_grad()
    def evaluate_encoded(
        self, state: EncodedState, slot_mask: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Slot log-probabilities (S,), reward values ``min(Q1, Q2)`` and safety values (n_joint,)."""
        m = self.model
        with eval_mode(m):
            h, g = state.nodes[:, m.agent_nodes], state.graph
            log_pi = m.policy(h, torch.from_numpy(slot_mask[None]).to(self.device))[0].cpu().numpy()
            q = torch.min(m.q1(g, h), m.q2(g, h))[0].cpu().numpy()
            qc = m.qc(g, h)[0].cpu().numpy()
        return log_pi, q, qc

    @torch.no_grad()
    def forecast_encoded(self, state: EncodedState) -> np.ndarray | None:
        """Every line's forecast loading one step after doing nothing (None: the run has no forecast)."""
        m = self.model
        if m.forecast is None:
            return None
        with eval_mode(m):
            loading = m.forecast(state.nodes, state.edge_attr)[0].cpu().numpy()
        return loading

    @torch.no_grad()
    def loading_drop(self, state: EncodedState) -> np.ndarray | None:
        """The loading critic's predicted drop of the max loading one step ahead for every joint action
        against keep (keep 0; positive: the loading falls), None: the run has no loading critic."""
        m = self.model
        if m.loading is None:
            return None
        with eval_mode(m):
            values = m.loading(state.graph, state.nodes[:, m.agent_nodes])[0]
        return (values[:1] - values).cpu().numpy()

    def evaluate_state(
        self, x: np.ndarray, edge_attr: np.ndarray, slot_mask: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`evaluate_encoded` of a state given as arrays."""
        return self.evaluate_encoded(self.encode_state(x, edge_attr), slot_mask)

    def forecast_loading(self, x: np.ndarray, edge_attr: np.ndarray) -> np.ndarray | None:
        """:meth:`forecast_encoded` of a state given as arrays."""
        if self.model.forecast is None:
            return None
        return self.forecast_encoded(self.encode_state(x, edge_attr))

    def act(
        self,
        x: np.ndarray,
        edge_attr: np.ndarray,
        slot_mask: np.ndarray,
        rng: np.random.Generator | None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per-agent proposals (N_agents,) and the critic's values of every joint action (n_joint,)."""
        log_pi, q, _ = self.evaluate_state(x, edge_attr, slot_mask)
        return self.proposals(log_pi, rng, deterministic), q

    def proposals(
        self, log_pi: np.ndarray, rng: np.random.Generator | None, deterministic: bool = False
    ) -> np.ndarray:
        """Each agent's action from its slot log-probabilities: sampled, or the most probable."""
        layout = self.model.layout
        proposals = np.zeros(layout.n_agents, dtype=np.int64)
        for i, (start, size) in enumerate(zip(layout.slot_offsets, layout.sizes, strict=True)):
            lp = log_pi[start : start + size]
            if deterministic or rng is None:
                proposals[i] = int(np.argmax(lp))
            else:
                probs = np.exp(lp - lp.max())
                proposals[i] = int(rng.choice(size, p=probs / probs.sum()))
        return proposals

    def candidate_values(self, q: np.ndarray, qc: np.ndarray) -> np.ndarray:
        """What joint actions are ranked by before a shield simulates them: the reward critic's value,
        minus ``lambda_c`` times the safety critic's for Safety-SAC (the Lagrangian the actor maximises)."""
        return q - self.multiplier.value * qc if self.safe else q

    # -- persistence -------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "model": self.model.state_dict(),
            "target": self.target.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "imitation_opt": self.imitation_opt.state_dict(),  # a resumed imitating run continues exactly
            **({"forecast_opt": self.forecast_opt.state_dict()} if self.forecast_opt is not None else {}),
            **({"loading_opt": self.loading_opt.state_dict()} if self.loading_opt is not None else {}),
            "alpha_opt": self.alpha_opt.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "multiplier": self.multiplier.state_dict(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.target.load_state_dict(state["target"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        if "imitation_opt" in state:  # checkpoints written before imitation have none
            self.imitation_opt.load_state_dict(state["imitation_opt"])
        if self.forecast_opt is not None:
            self.forecast_opt.load_state_dict(state["forecast_opt"])
        if self.loading_opt is not None:
            self.loading_opt.load_state_dict(state["loading_opt"])
        self.alpha_opt.load_state_dict(state["alpha_opt"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.multiplier.load_state_dict(state["multiplier"])
        self.updates = int(state["updates"])
