"""One method, one seed: the training loop, logging, checkpoints and resume.

A run folder ``runs/<method>-<grid>/seed-<n>-<time>/`` holds ``config.yaml`` (enough to rerun it),
``progress.csv``, TensorBoard events in ``tb/``, ``checkpoints/last.pt`` and ``summary.json`` (what
the run did: whether it reached ``learning_starts`` and its first refinement round); with evaluation
during training (``eval.every``) also ``evaluations.csv`` and ``checkpoints/best.pt`` (chosen on
training windows by default: ``eval.split``).

``steps`` counts grid steps (the paper's interaction steps).  The environment skips safe grid steps on
its own (see :mod:`magrid.marl.parallel_env`), so the agents act at *decision steps*, where the grid
is in danger; a transition spans the grid steps until the next decision, its reward is their
discounted sum ``sum_t gamma^t r_t`` and its discount ``gamma^k``.  One gradient update follows each
decision step.  Before ``learning_starts`` decisions every agent proposes uniformly among its legal
actions and the coordinator's rule picks; afterwards agents sample from their policies and the
coordinator follows the critic.

``steps`` is honoured exactly: the last decision step's safe stretch is cut at the budget.  That
decision stays *pending* (in the checkpoint, not in the buffer, no update from it): the state at the
budget is the one a longer straight run passes through there, and a run resumed with more ``steps``
plays the rest of the stretch, then stores the whole transition and updates, as the straight run does.
(Evaluation during training at the budget evaluates that state, and the row ``progress.csv`` writes at
the budget is kept: a resumed run has these two rows more than a straight one, nothing else differs.)

Checkpoints hold the learner (encoder, heads, critics, targets, optimisers, temperatures,
multiplier), the replay buffer, every RNG state (the run's generator, torch, numpy's and Python's
global ones) and the counters, written atomically.  The environment cannot be pickled, so a
checkpoint also holds the current episode's place in the sequence and the actions executed since its
reset, with the grid steps each spanned: on resume the episode is replayed (Grid2Op is deterministic
for a seed), which puts the environment in exactly the state it was in.  The refiner's pool of stored
states is rebuilt the same way: each entry names its episode and decision step, and the actions of
every episode the pool still refers to are in the checkpoint.

A checkpoint is only ever written *between* decision steps (or at the budget, inside a stretch, with
its decision pending: above): Ctrl-C (or SIGTERM) sets a flag, the
decision step under way finishes (a refinement round stops at its next transition and the rest is
finished on resume), then the checkpoint is written and the run leaves.  A second Ctrl-C leaves at
once without one (the last periodic checkpoint stays, and ``progress.csv`` is cut back to it on
resume).  A crash writes none either: a state caught inside a decision step (proposals drawn, the
grid stepped, nothing stored) cannot be resumed exactly.  So a resumed run ends in exactly the state
of a straight one, wherever it stopped (tests/test_train.py stops runs at several points).
"""

from __future__ import annotations

import json
import logging
import random
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from magrid.agents.references import make_reference_agent
from magrid.algos.replay import SOURCES, ReplayBuffer, Transition, discounted_sum
from magrid.algos.sac import Learner, build_model
from magrid.config import TrainConfig
from magrid.errors import MagridInputError
from magrid.grid.datasets import with_dataset, with_safe_mode
from magrid.grid.make import hardest_first
from magrid.grid.screening import forecast_max, keep_forecast
from magrid.io import atomic_path, atomic_write_text, load_checkpoint, orphaned
from magrid.llm.refiner import make_refiner
from magrid.marl.parallel_env import SubstationParallelEnv
from magrid.marl.shield import ranked_candidates
from magrid.nn.heads import ActionLayout
from magrid.provenance import provenance
from magrid.runs.logger import RunLogger
from magrid.runs.policy import (
    gate_by,
    pure_policy_proposals,
    require_forecast,
    require_loading,
    run_shield,
    values_scorer,
)
from magrid.runs.rundir import RunDir
from magrid.runs.teacher import CandidateStates, imitation_targets, load_candidates, load_into_buffer

# settings that change what a run writes, not what it learns: a resume may change them (evaluation
# during training draws nothing from the run, tests/test_train.py)
RESUMABLE_CHANGES = {"steps", "log_every", "checkpoint_every", "eval"}
log = logging.getLogger(__name__)


def atomic_torch_save(obj: Any, path: Path) -> None:
    with atomic_path(path) as tmp:
        torch.save(obj, tmp)


@dataclass
class Counters:
    step: int = 0  # grid steps
    decisions: int = 0
    episodes: int = 0
    episode_return: float = 0.0
    episode_cost: float = 0.0
    episode_grid_steps: int = 0
    episode_decisions: int = 0
    episode_overload_steps: int = 0
    episode_voltage_steps: int = 0
    episode_actions: list[dict[str, int]] = field(default_factory=list)
    episode_lengths: list[int] = field(default_factory=list)  # grid steps of each of those decisions
    recent: list[dict[str, float]] = field(default_factory=list)


@dataclass
class PendingDecision:
    """What a decision step's transition needs from ``s_t``, until its safe stretch ends (the budget
    may cut it: see :meth:`Trainer.step_once`); checkpointed without the twin, which a resume rebuilds."""

    x: np.ndarray
    edge_attr: np.ndarray
    slot_mask: np.ndarray
    proposals: np.ndarray
    proposed_joint: int  # the joint action of what was sent to run (-1: more than one change)
    source: str  # who chose it (replay.SOURCES), when it is what ran
    imitation: int  # what an expert's proposal teaches the actor (Transition.imitation)
    keep_rho: np.ndarray | None  # keep's per-line simulation from s_t (the loading forecast's target)
    grid_step: int  # the episode's grid step at s_t
    refine: bool  # whether the refiner was active: the twin is for its pool
    twin: SubstationParallelEnv | None = None  # s_t, forked for the refiner
    kept_mask: np.ndarray | None = None  # the slots mapped to keep at s_t (None: a checkpoint before it)

    def state(self) -> dict[str, Any]:
        return {k: v for k, v in vars(self).items() if k != "twin"}


def hardest_windows(env: SubstationParallelEnv, n: int, candidates: int, seed: int) -> list[int]:
    """The validation episodes: of at most ``candidates`` evenly spaced windows of ``env``'s split,
    the ``n`` on which doing nothing survives least, then is most often in danger (fewer if the
    split has fewer).  Windows that doing nothing plays safely would tell the checkpoints apart by
    nothing; these are where a decision matters."""
    size = env.split_size
    screened = sorted({int(i) for i in np.linspace(0, size - 1, min(candidates, size)).round()})
    passes = {i: env.do_nothing_pass(i, seed) for i in screened}
    return hardest_first({i: (p.survived, p.danger_steps) for i, p in passes.items()}, n)


def build(config: TrainConfig, split: str = "train") -> tuple[SubstationParallelEnv, Learner, ActionLayout]:
    """The environment and the learner of a configuration (fresh weights).

    Every global RNG is seeded (as Stable-Baselines3's ``set_random_seed``), not only torch's: the
    run draws from its own generator, but a library drawing from numpy's or Python's global one would
    otherwise make the run depend on the process, and their states could not be checkpointed usefully.
    """
    torch.manual_seed(config.seed)
    np.random.seed(config.seed)  # the global generator, which libraries may use
    random.seed(config.seed)
    env = SubstationParallelEnv.from_config(config, split)
    layout = ActionLayout.from_action_sets(env.action_sets)
    return env, Learner(build_model(layout, env.graphs, config), config), layout


class Trainer:
    def __init__(self, config: TrainConfig, run_dir: str | Path, resume: bool = False) -> None:
        torch.set_num_threads(config.threads)
        files = RunDir(run_dir)
        if resume and config.safe_reconnect is None and files.config_file.exists():
            config = config.model_copy(update={"safe_reconnect": files.config().trained_reconnecting()})
        config = with_safe_mode(with_dataset(config))  # config.yaml records the data, network, safe mode
        self.config = config
        self.run_dir = Path(run_dir)
        self.files = files
        self.env, self.learner, self.layout = build(config)
        require_forecast(self.learner, config.eval.act_forecast, "eval.act_forecast")
        require_loading(self.learner, config.eval.gate, "eval.gate")
        # sac.loading_critic: the teacher's states with every candidate's simulated loading (a resumed
        # run reads them again: they are data, not state)
        self.candidates: CandidateStates | None = (
            load_candidates(config.teacher.folders, config, self.layout.n_joint)
            if config.sac.loading_critic
            else None
        )
        g = self.env.graphs
        self.buffer = ReplayBuffer(
            config.sac.buffer_size,
            g.n_sub,
            g.node_dim,
            2 * g.n_line,
            g.edge_dim,
            self.layout.n_slots,
            self.layout.n_agents,
        )
        self.rng = np.random.default_rng(config.seed)
        self.counters = Counters()
        self.last_losses: dict[str, float] = {}
        # the policy's (log_pi, q, qc) of the current decision; None when the proposal was not the policy's
        self._last_evaluation: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._source = "policy"  # who chose the current decision's proposal (replay.SOURCES)
        self._imitation = -1  # what an expert's proposal teaches the actor (Transition.imitation)
        self._keep_lines: np.ndarray | None = None  # keep's per-line simulation, when the expert ran it
        self._pending: PendingDecision | None = None  # a decision the budget cut inside its stretch
        self._agent_index = {s: i for i, s in enumerate(self.layout.sub_ids)}
        # actions of finished training episodes the refiner's pool still refers to (to rebuild it)
        self.episode_logs: dict[int, dict[str, Any]] = {}
        self.stop_requested = False  # set by Ctrl-C / SIGTERM; the loop stops between decision steps
        self.checkpoint_on_stop = False  # whether the last stop wrote its checkpoint (not a second Ctrl-C)
        self.evaluations: list[dict[str, float]] = []  # evaluation during training, one row each
        # config.curriculum: the next in-order episode, the share lost by each failed one, and the
        # steps of each episode at which doing nothing reaches the danger threshold
        self.curriculum: dict[str, Any] = {"next": 1, "lost": {}, "crossings": {}}
        self.best_eval: dict[str, float] | None = None
        self.validation_episodes: list[int] | None = None  # eval.split validation: the training windows
        self._eval_env: SubstationParallelEnv | None = None
        if resume:
            self._check_resume_config()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.refiner = make_refiner(config, self.env, self.layout, self.run_dir)
        # called with (transitions done, transitions in the round) during a refinement round
        self.refine_progress: Callable[[int, int], None] | None = None
        if resume:
            self._load_checkpoint()
        else:
            self.files.config_file.write_text(yaml.safe_dump(config.model_dump(mode="json"), sort_keys=False))
            self.env.reset(seed=config.seed)
            if config.teacher.folders:
                self._learn_from_teacher()
        self.logger: RunLogger | None = None  # open while run() trains

    def _learn_from_teacher(self) -> None:
        """``--teacher DIR [DIR ...]``: the expert's transitions fill the buffer, then ``pretrain_updates``
        updates.  Several folders are pooled in the order given (aggregated DAgger).

        The critics learn on the expert's real outcomes; the actor (``teacher.actor``) by behaviour
        cloning alone, through the encoder too (``imitate``, :meth:`Learner.imitate`), or by the
        usual SAC step with its behaviour-cloning term (``sac``).  Before the first grid step; they are
        counted in the learner's updates, not in the run's grid steps.  Part of the run's start: a resumed run
        finds their result in its checkpoint.
        """
        cfg = self.config
        folders = cfg.teacher.folders
        loaded, episodes = 0, 0
        for folder in folders:
            added, held = load_into_buffer(folder, self.buffer, cfg, first_episode=episodes)
            loaded, episodes = loaded + added, episodes + held
        if loaded > self.buffer.capacity:
            # a ring buffer: the first folder's first transitions were overwritten by the last ones
            log.warning(
                "teacher %s: %d transitions, more than sac.buffer_size (%d): the first %d are not in the "
                "buffer (--set sac.buffer_size=%d keeps them all)",
                ", ".join(folders),
                loaded,
                self.buffer.capacity,
                loaded - self.buffer.capacity,
                loaded,
            )
        if len(self.buffer) < cfg.sac.batch_size:
            log.warning(
                "teacher %s: %d transitions, fewer than a batch (%d): no pre-training updates",
                ", ".join(folders),
                len(self.buffer),
                cfg.sac.batch_size,
            )
            return
        if self.candidates is not None:  # the loading critic first: its passes over the teacher's states
            for _ in range(cfg.teacher.loading_epochs):
                order = self.rng.permutation(len(self.candidates))
                for start in range(0, len(order), cfg.sac.batch_size):
                    self.last_losses = self._learn_loading(order[start : start + cfg.sac.batch_size])
        imitate = cfg.teacher.actor == "imitate"
        for _ in range(cfg.teacher.pretrain_updates):
            batch = self.buffer.sample(cfg.sac.batch_size, self.rng)
            self.last_losses = self.learner.update(batch, train_actor=not imitate)
            if imitate:
                self.last_losses.update(self.learner.imitate(batch))
            self.last_losses.update(self._learn_loading())

    def _learn_loading(self, rows: np.ndarray | None = None) -> dict[str, float]:
        """``sac.loading_critic``: one step of the loading critic on teacher states (``rows``, else a
        batch drawn from the run's generator), after each update too, so that the critic follows the
        encoder the other losses move; nothing without it."""
        data = self.candidates
        if data is None:
            return {}
        if rows is None:
            rows = self.rng.integers(len(data), size=self.config.sac.batch_size)
        return self.learner.learn_loading(
            torch.from_numpy(data.x[rows]),
            torch.from_numpy(data.edge_attr[rows]),
            torch.from_numpy(data.target[rows]),
        )

    # -- acting ------------------------------------------------------------------------------------
    def _propose(self, slot_mask: np.ndarray) -> np.ndarray:
        self._source, self._imitation = "policy", -1
        self._keep_lines = None  # keep's per-line simulation, when the expert made it for this state
        if self.config.explore.mode == "guided":
            guided = self._guided_proposal(slot_mask)
            if guided is not None:
                self._last_evaluation = None  # the coordinator runs it: no critic gate on a guided proposal
                return guided
        if self.counters.decisions < self.config.sac.learning_starts:
            self._last_evaluation = None
            proposals = np.zeros(self.layout.n_agents, dtype=np.int64)
            for i, (start, size) in enumerate(zip(self.layout.slot_offsets, self.layout.sizes, strict=True)):
                proposals[i] = int(self.rng.choice(np.flatnonzero(slot_mask[start : start + size])))
            return proposals
        graph = self.env.graph
        # kept: the coordinator's gate and the shield read the same evaluation (one encoder pass)
        self._last_evaluation = self.learner.evaluate_state(graph.x, graph.edge_attr, slot_mask)
        return self.learner.proposals(self._last_evaluation[0], self.rng)

    def _shielded(self, proposals: np.ndarray, slot_mask: np.ndarray, kept_mask: np.ndarray) -> np.ndarray:
        """``shield = K > 0``: the policy's proposals checked by the simulation shield (one changed agent).

        The same rule as a shielded evaluation (magrid/marl/shield.py); a reconnection the shield would
        choose is left to the environment's safe mode (which runs it where the run reconnects lines),
        so here it keeps.
        """
        env, layout = self.env, self.layout
        if getattr(self, "_shield", None) is None:
            self._shield = run_shield(env.action_sets, env.safety, self.config, env.grid.danger_rho)
            self._joint = layout.joint_actions
        assert self._last_evaluation is not None  # the shield checks the policy's own proposals
        log_pi, q, qc = self._last_evaluation
        masks = env.all_masks()
        policy = env.coordinator.resolve(
            env.obs,
            {s: int(p) for s, p in zip(layout.sub_ids, proposals, strict=True)},
            masks,
            scorer=values_scorer(layout, q),
            keep_score=float(q[0]),
        )
        joint_slot = layout.joint_slot

        changes = slot_mask & ~kept_mask  # the shield simulates changes only (noop_configs: keep)

        def candidates() -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
            value = self.learner.candidate_values(q, qc)[1:]
            return ranked_candidates(value, log_pi[joint_slot], self._joint, changes[joint_slot]), []

        decision = self._shield.decide(env.obs, env.env.action_space, policy.executed, candidates)
        to_run = np.zeros_like(proposals)
        for sub_id, index in decision.executed.items():
            to_run[self._agent_index[sub_id]] = index
        return to_run

    def _proposed_joint(self, proposals: np.ndarray) -> int:
        """The joint action of a proposal vector with at most one change (else -1)."""
        changed = np.flatnonzero(proposals)
        if changed.size == 0:
            return 0
        if changed.size > 1:
            return -1
        return self.layout.joint_index(int(changed[0]), int(proposals[changed[0]]))

    def _guided_proposal(self, slot_mask: np.ndarray) -> np.ndarray | None:
        """``explore.mode = guided`` (see :class:`~magrid.config.ExploreConfig`); None: the policy's turn."""
        cfg = self.config.explore
        draw = float(self.rng.random())
        proposals = np.zeros(self.layout.n_agents, dtype=np.int64)  # all keep
        if self.counters.decisions >= self.config.sac.learning_starts:
            return self._expert_proposal(proposals) if draw < cfg.expert_after else None
        if draw < cfg.keep:
            return proposals
        if draw < cfg.keep + cfg.expert:
            return self._expert_proposal(proposals)
        candidates = [
            (sub_id, int(index))
            for sub_id, start, size in zip(
                self.layout.sub_ids, self.layout.slot_offsets, self.layout.sizes, strict=True
            )
            for index in np.flatnonzero(slot_mask[start + 1 : start + size]) + 1
        ]
        screen = self._expert().screen
        if not screen.available:  # a backend without DC data (pandapower): the expert's choice instead
            return self._expert_proposal(proposals)
        top = screen.rank(self.env.obs, candidates)[: cfg.top]
        if top:
            sub_id, index, _ = top[int(self.rng.integers(len(top)))]
            proposals[self._agent_index[sub_id]] = index
        return proposals

    def _expert(self) -> Any:
        if getattr(self, "_fast_expert", None) is None:
            env = self.env
            self._fast_expert = make_reference_agent("greedy", env.env, env.action_sets, env.danger_rho)
        return self._fast_expert

    def _expert_proposal(self, proposals: np.ndarray) -> np.ndarray:
        """The fast greedy expert's configuration when its simulation beats keep's, else keep."""
        choice, _, self._keep_lines = self._expert().topology_choice(self.env.obs)
        if choice is not None:
            sub_id, index = choice
            proposals[self._agent_index[sub_id]] = index
        self._source = "expert"  # keep, when it is the expert's choice, is the expert's too
        keep_max = forecast_max(self._keep_lines)
        self._imitation = int(imitation_targets(keep_max, self.config.teacher.imitate_rho)[0])
        return proposals

    # -- the loop ----------------------------------------------------------------------------------
    def _decide(self, budget: int) -> PendingDecision:
        """Choose the joint action at ``s_t`` and step the grid with it, at most ``budget`` grid steps."""
        env = self.env
        slot_mask, kept_mask = env.slot_mask(), env.kept_mask()
        graph = env.graph
        proposals = self._propose(slot_mask)
        learned = self._last_evaluation is not None
        to_run = proposals
        if learned and self.config.shield > 0:  # the shield decides what runs (it ran its own gate)
            to_run, learned = self._shielded(proposals, slot_mask, kept_mask), False
            self._source = "shield"
        gate_by(env.coordinator, self.layout, self._last_evaluation[1] if learned else None)
        actions = {f"sub_{s}": int(to_run[i]) for i, s in enumerate(self.layout.sub_ids)}
        refine = self.refiner is not None and self.refiner.active
        # what the loading forecast learns: keep's one-step simulation from s (one simulation a decision)
        keep_rho = None
        if self.learner.model.forecast is not None:
            keep_rho = (
                self._keep_lines
                if self._keep_lines is not None
                else keep_forecast(env.obs, env.env.action_space)
            )
        decision = PendingDecision(
            x=graph.x,
            edge_attr=graph.edge_attr,
            slot_mask=slot_mask,
            proposals=proposals,
            proposed_joint=self._proposed_joint(to_run),
            source=self._source,
            imitation=self._imitation,
            keep_rho=keep_rho,
            grid_step=env.grid_steps,
            refine=refine,
            twin=env.fork() if refine else None,  # s_t, kept if the transition turns out poor
            kept_mask=kept_mask,
        )
        env.step(actions, max_grid_steps=budget)
        return decision

    def step_once(self) -> dict[str, float] | None:
        """One decision step, its transition, and the gradient updates due; episode stats at its end.

        The budget cuts the last decision step's safe stretch (``steps`` is honoured exactly); that
        decision is then *pending*: not stored, no update, kept in the checkpoint, and a run resumed
        with a larger budget plays the rest of its stretch first and completes it here, so the
        resumed run goes exactly where a straight one does.
        """
        c, env = self.counters, self.env
        budget = self.config.steps - c.step
        if self._pending is None:
            self._pending = self._decide(budget)
            executed = env.last_step.executed
            c.episode_actions.append({f"sub_{s}": i for s, i in executed.items()})
            c.episode_lengths.append(0)
        else:
            env.continue_stretch(max_grid_steps=budget)
        step = env.last_step
        c.step += step.grid_steps - c.episode_lengths[-1]
        c.episode_lengths[-1] = step.grid_steps
        if step.cut:
            return None
        decision, self._pending = self._pending, None
        executed = step.executed
        joint = self.layout.joint_of(*next(iter(executed.items()))) if executed else 0
        reward = discounted_sum(step.rewards, self.config.sac.gamma)
        terminated, truncated = step.terminated, step.truncated
        next_graph = env.graph
        next_mask = env.slot_mask()
        grid_steps = step.grid_steps
        serial = self.buffer.added
        source = decision.source if joint == decision.proposed_joint else "policy"
        row = self.buffer.add(
            Transition(
                x=decision.x,
                edge_attr=decision.edge_attr,
                slot_mask=decision.slot_mask,
                proposals=decision.proposals,
                joint=joint,
                reward=reward,
                cost=step.cost_mean,
                cost_sum=step.cost,
                cost_voltage=step.cost_voltage_mean,
                cost_overload=step.cost_overload_mean,
                grid_steps=grid_steps,
                next_x=next_graph.x,
                next_edge_attr=next_graph.edge_attr,
                next_slot_mask=next_mask,
                terminated=terminated,
                source=source,
                episode=c.episodes,
                step=c.episode_decisions,
                imitation=decision.imitation if source == "expert" else -1,
                keep_rho=decision.keep_rho,
                kept_mask=decision.kept_mask,
                next_kept_mask=env.kept_mask(),
            )
        )
        if decision.twin is not None:
            self.refiner.observe(
                decision.twin, row, serial, step, env, c.episodes, c.episode_decisions, decision.grid_step
            )
        c.decisions += 1
        c.episode_return += step.reward
        c.episode_cost += step.cost
        c.episode_grid_steps += grid_steps
        c.episode_decisions += 1
        c.episode_overload_steps += step.overload_steps
        c.episode_voltage_steps += step.voltage_steps
        if c.decisions > self.config.sac.learning_starts and len(self.buffer) >= self.config.sac.batch_size:
            for _ in range(self.config.sac.updates_per_step):
                batch = self.buffer.sample(self.config.sac.batch_size, self.rng)
                self.last_losses = self.learner.update(batch)
                if self.config.sac.imitate:  # the expert's rows shape the encoder too
                    self.learner.imitate(batch)
                self.last_losses.update(self._learn_loading())
        if self.refiner is not None and c.decisions % self.config.refine.every == 0:
            self.refiner.run_round(self.buffer, progress=self.refine_progress, should_stop=self._should_stop)
        if terminated or truncated:
            if self.refiner is not None:
                self._log_episode(c.episodes, env.episode_index, env.base_seed, c)
            stats = {
                "survival": c.episode_grid_steps,
                "return": c.episode_return,
                "ep_cost": c.episode_cost / max(c.episode_grid_steps, 1),
                "game_over": float(terminated),
                "decisions": c.episode_decisions,
                "overload_rate": 100 * c.episode_overload_steps / max(c.episode_grid_steps, 1),
                "voltage_rate": 100 * c.episode_voltage_steps / max(c.episode_grid_steps, 1),
            }
            c.recent = [*c.recent[-9:], stats]
            c.episodes += 1
            c.episode_return = c.episode_cost = 0.0
            c.episode_grid_steps = c.episode_decisions = 0
            c.episode_overload_steps = c.episode_voltage_steps = 0
            c.episode_actions = []
            c.episode_lengths = []
            self._next_episode(env, terminated)
            return stats
        return None

    # -- which episode next (config.curriculum) ------------------------------------------------------
    def _next_episode(self, env: SubstationParallelEnv, failed: bool) -> None:
        """Reset onto the next training episode: the next in order (the paper's), or with
        ``config.curriculum`` a failed one by priority and / or a start just before danger."""
        cur, state = self.config.curriculum, self.curriculum
        if not cur.enabled:
            env.reset()
            return
        played = env.episode_index
        lost = 1.0 - env.grid_steps / max(env.env.max_episode_duration(), 1) if failed else 0.0
        if lost > 0:
            state["lost"][played] = lost
        else:
            state["lost"].pop(played, None)
        index = state["next"]
        if state["lost"] and cur.priority and self.rng.random() < cur.priority:
            failed_ones = sorted(state["lost"])
            weights = np.array([state["lost"][k] for k in failed_ones])
            index = int(self.rng.choice(failed_ones, p=weights / weights.sum()))
        else:
            state["next"] += 1
        start = None
        if cur.danger_starts and self.rng.random() < cur.danger_starts:
            first, crossings = self._danger_crossings(env, index)
            if crossings:
                start = max(first, int(self.rng.choice(crossings)) - cur.lead)
        env.reset(options={"episode": index, "start": start})

    def _danger_crossings(self, env: SubstationParallelEnv, index: int) -> tuple[int, list[int]]:
        """Episode ``index``'s first step in its time series, and the steps (in the time series) at
        which doing nothing first loads a line to the danger threshold, each danger period once; one
        do-nothing pass per episode, kept for the rest of the run (and in its checkpoint)."""
        if index not in self.curriculum["crossings"]:
            baseline = env.do_nothing_pass(index)
            self.curriculum["crossings"][index] = (baseline.first, baseline.crossings)
        first, crossings = self.curriculum["crossings"][index]
        return first, list(crossings)

    def _log_episode(self, number: int, index: int, base_seed: int, c: Counters) -> None:
        """Keep a finished episode's actions while the refiner's pool refers to it (see _restore_states)."""
        self.episode_logs[number] = {
            "index": index,
            "start": self.env.episode_start,
            "base_seed": base_seed,
            "actions": list(c.episode_actions),
            "lengths": list(c.episode_lengths),
        }
        self._prune_episode_logs()

    def _prune_episode_logs(self) -> None:
        wanted = {snap.episode for snap in self.refiner.pool.values()} if self.refiner is not None else set()
        for number in [n for n in self.episode_logs if n not in wanted]:
            del self.episode_logs[number]

    def _should_stop(self) -> bool:
        """Ctrl-C / SIGTERM asked, or this is a pool worker whose compare is gone (:func:`orphaned`)."""
        return self.stop_requested or orphaned()

    def request_stop(self, signum: int | None = None, frame: Any = None) -> None:
        """Stop at the end of the decision step under way (a second request leaves at once)."""
        if self.stop_requested:
            raise KeyboardInterrupt
        self.stop_requested = True
        if signum is not None:
            sys.stderr.write(
                "\nstopping after this decision step to write a checkpoint (Ctrl-C again: leave now, "
                "without one)\n"
            )

    def run(self, progress: Callable[[dict[str, float]], None] | None = None) -> dict[str, float]:
        """Train to ``steps`` grid steps; raises KeyboardInterrupt after a checkpoint when stopped.

        The checkpoint on a stop is written between decision steps only (at the budget: with the cut
        decision pending), so that it is a state the straight run passes through (module docstring).
        """
        cfg, c = self.config, self.counters
        self.stop_requested = False
        self.checkpoint_on_stop = False
        for note in self.start_notes():
            log.warning(note)
        if not (self.files.last).exists():
            self.save_checkpoint()  # a crash before the first periodic checkpoint still resumes
        self.logger = RunLogger(self.files, c.step)
        t0, s0 = time.time(), c.step
        # Ctrl-C and a kill both checkpoint first.  SIGINT is set explicitly because a process started in
        # the background by a non-interactive shell inherits it ignored, and Python then never raises.
        previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
        for sig in previous:
            signal.signal(sig, self.request_stop)
        try:
            while True:
                if self.refiner is not None and self.refiner.pending:  # a round stopped part-way
                    self.refiner.finish_round(
                        self.buffer, self.refine_progress, should_stop=self._should_stop
                    )
                if orphaned():  # a pool worker whose compare was killed: stop as on Ctrl-C
                    self.stop_requested = True
                if self.stop_requested or c.step >= cfg.steps:
                    break
                before = c.step
                episode = self.step_once()
                if episode is not None:
                    self.logger.scalars(
                        {
                            f"Metrics/Ep{k.capitalize()}" if k != "ep_cost" else "Metrics/EpCost": v
                            for k, v in episode.items()
                        },
                        c.step,
                    )
                every = cfg.eval.every
                if every and c.step // every > before // every:
                    self.evaluate_now()
                if c.step // cfg.log_every > before // cfg.log_every or c.step >= cfg.steps:
                    row = self._row(t0, s0)
                    self.logger.row(row, c.step)
                    if progress:
                        progress(row)
                if c.step // cfg.checkpoint_every > before // cfg.checkpoint_every:
                    self.save_checkpoint()
            # between decision steps (or at the budget, a decision pending): a state a straight run passes
            self.save_checkpoint()
            self.checkpoint_on_stop = True
            self.write_summary()
        finally:  # a second Ctrl-C or a crash lands here mid-step: no checkpoint of that state
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            self.logger.close()
            self.logger = None
        for note in self.end_notes():
            log.warning(note)
        if self.stop_requested:
            raise KeyboardInterrupt
        return self._row(t0, s0)

    def _row(self, t0: float, s0: int) -> dict[str, float]:
        c = self.counters
        recent = c.recent or [
            {"survival": 0, "return": 0.0, "ep_cost": 0.0, "game_over": 0.0, "decisions": 0}
        ]
        rates = [r for r in recent if "overload_rate" in r] or [{"overload_rate": 0.0, "voltage_rate": 0.0}]
        elapsed = max(time.time() - t0, 1e-9)
        row = {
            "step": c.step,
            "decisions": c.decisions,
            "episodes": c.episodes,
            "steps_per_s": (c.step - s0) / elapsed,
            "Metrics/EpSurvival": float(np.mean([r["survival"] for r in recent])),
            "Metrics/EpReturn": float(np.mean([r["return"] for r in recent])),
            "Metrics/EpCost": float(np.mean([r["ep_cost"] for r in recent])),
            "Metrics/GameOverRate": float(np.mean([r["game_over"] for r in recent])),
            "Metrics/EpOverloadRate": float(np.mean([r["overload_rate"] for r in rates])),
            "Metrics/EpVoltageRate": float(np.mean([r["voltage_rate"] for r in rates])),
            "Metrics/LagrangeMultiplier": self.learner.multiplier.value,
            "alpha/mean": float(self.learner.alpha.mean()),
        }
        keys = (
            "loss/reward_critic",
            "loss/safety_critic",
            "loss/encoder",
            "loss/actor",
            "loss/actor_safety",
            "loss/alpha",
            "loss/bc",
            "loss/forecast",
            "q/reward",
            "q/safety",
            "entropy/mean",
        ) + (("loss/loading",) if self.candidates is not None else ())  # older runs' columns unchanged
        row.update({k: self.last_losses.get(k, float("nan")) for k in keys})
        if self.refiner is not None:
            st = self.refiner.stats
            row.update(
                {
                    "refine/rounds": st["rounds"],
                    "refine/tries": st["tries"],
                    "refine/accepted": st["accepted"],
                    "refine/parse_rate": st["parsed"] / max(st["tries"], 1),
                    "refine/llm_seconds": self.refiner.stats_latency,
                }
            )
        if self.config.eval.every:  # the latest evaluation (NaN before the first)
            last = self.evaluations[-1] if self.evaluations else {}
            row.update({f"eval/{k}": last.get(k, float("nan")) for k in ("survival", "return", "cost")})
        return row

    def close(self) -> None:
        """Close the training environment and the evaluation one."""
        self.env.close()
        if self._eval_env is not None:
            self._eval_env.close()

    # -- evaluation during training ------------------------------------------------------------------
    def evaluate_now(self) -> dict[str, float]:
        """Play ``eval.episodes`` episodes with the current policy, as SB3's EvalCallback does: training
        windows (``eval.split: validation``, :func:`hardest_windows`) or held-out ones (``eval``).

        The decisions are those of ``magrid evaluate --agent RUN``: deterministic proposals (each
        agent's most probable action) and the coordinator's gate (``eval.gate``, the reward critic by
        default; :func:`~magrid.runs.policy.gate_values`), safe steps as in training.
        The evaluation has its own environment (perturbed only by ``eval.augment``) and draws no random
        number of the run, so it
        leaves the training run exactly as it was: a run with evaluation learns what one without
        learns.  A new best (most survival steps, then most reward) is written to ``best.pt``.
        """
        cfg = self.config
        if self._eval_env is None:
            self._eval_env = SubstationParallelEnv.from_config(cfg, cfg.eval.split, cfg.eval.max_steps)
        env = self._eval_env
        if cfg.eval.split == "validation" and self.validation_episodes is None:
            ev = cfg.eval
            self.validation_episodes = hardest_windows(env, ev.episodes, ev.candidates, ev.seed)
        results = []
        for i in range(cfg.eval.episodes):
            if cfg.eval.split == "validation":  # a training window, with a fresh seed on each repeat
                index = self.validation_episodes[i % len(self.validation_episodes)]
                repeat = i // len(self.validation_episodes)
                env.reset(seed=cfg.eval.seed + repeat * env.split_size, options={"episode": index})
            else:
                env.reset(seed=cfg.eval.seed) if i == 0 else env.reset()
            total, cost, done, terminated = 0.0, 0.0, False, False
            while not done:
                # keep where eval.act_rho / act_forecast say the pure policy would (PolicyAgent there
                # also reconnects lines where the run does; here the environment's safe mode does so
                # on its next safe step)
                ev = cfg.eval
                proposals = pure_policy_proposals(
                    self.learner, self.layout, env, ev.gate, ev.act_rho, ev.act_forecast
                )
                actions = {}
                if proposals is not None:
                    actions = {f"sub_{s}": int(proposals[k]) for k, s in enumerate(self.layout.sub_ids)}
                env.step(actions)
                total += env.last_step.reward
                cost += env.last_step.cost
                terminated = env.last_step.terminated
                done = terminated or env.last_step.truncated
            results.append((env.grid_steps, total, cost / max(env.grid_steps, 1), float(terminated)))
        step = self.counters.step
        row = {
            "step": float(step),
            "survival": float(np.mean([r[0] for r in results])),
            "return": float(np.mean([r[1] for r in results])),
            "cost": float(np.mean([r[2] for r in results])),
            "game_over": float(np.mean([r[3] for r in results])),
        }
        self.evaluations.append(row)
        if self.logger is not None:
            self.logger.scalars(
                {f"eval/{k}": row[k] for k in ("survival", "return", "cost", "game_over")}, step
            )
        rows = "".join(",".join(f"{r[k]:g}" for k in row) + "\n" for r in self.evaluations)
        atomic_write_text(self.files.evaluations_file, ",".join(row) + "\n" + rows)
        best = self.best_eval
        if best is None or (row["survival"], row["return"]) > (best["survival"], best["return"]):
            self.best_eval = row
            atomic_torch_save({"learner": self.learner.state_dict(), "eval": row}, self.files.best)
        return row

    # -- what a run did --------------------------------------------------------------------------
    def start_notes(self) -> list[str]:
        """Warnings due before a run starts: it cannot train, or cannot refine, with its budget.

        Every decision step spans at least one grid step, so ``steps`` bounds the decisions; how many
        a run actually gets depends on how often the grid is in danger (``danger_rho``), which
        :meth:`end_notes` reports.
        """
        cfg, c = self.config, self.counters
        left = cfg.steps - c.step  # the most decision steps still possible
        need = max(cfg.sac.learning_starts + 1, cfg.sac.batch_size)
        notes = []
        if self.learner.updates == 0 and (cfg.sac.updates_per_step == 0 or c.decisions + left < need):
            notes.append(
                f"this run will train nothing: learning starts after decision step {need} and "
                f"{cfg.steps} grid steps give at most {c.decisions + left} decisions; "
                "its weights stay the random initial ones"
            )
        elif self.learner.updates == 0:
            notes.append(
                f"learning starts after {need} decision steps (grid steps with max rho >= "
                f"{self.env.danger_rho:g}); a run with fewer trains nothing"
            )
        refiner = self.refiner
        if refiner is not None and refiner.stats["rounds"] == 0 and c.decisions + left < cfg.refine.every:
            notes.append(
                f"this run will refine nothing: the first refinement round is at decision step "
                f"{cfg.refine.every}, beyond the {c.decisions + left} decisions of {cfg.steps} grid steps"
            )
        return notes

    def end_notes(self) -> list[str]:
        """Warnings about what the run did not do (also in ``summary.json``)."""
        cfg, c = self.config, self.counters
        notes = []
        if self.learner.updates == 0:
            need = max(cfg.sac.learning_starts + 1, cfg.sac.batch_size)
            notes.append(
                f"trained nothing: {c.decisions} decision steps in {c.step} grid steps, learning starts "
                f"after {need}; the run's weights are the random initial ones (more --steps, or a lower "
                "--danger-rho or sac.learning_starts)"
            )
        if self.refiner is not None and self.refiner.stats["rounds"] == 0:
            notes.append(
                f"refined nothing: {c.decisions} decision steps, the first refinement round is at "
                f"{cfg.refine.every} (refine.every)"
            )
        return notes

    def write_summary(self) -> Path:
        """``summary.json``: whether the run finished, trained and refined (:meth:`RunDir.summary`)."""
        c, cfg = self.counters, self.config
        summary = {
            "steps": c.step,
            "target_steps": cfg.steps,
            "finished": c.step >= cfg.steps,
            "decisions": c.decisions,
            "episodes": c.episodes,
            "updates": self.learner.updates,
            "learning_starts": cfg.sac.learning_starts,
            "trained": self.learner.updates > 0,
            "refinement_rounds": self.refiner.stats["rounds"] if self.refiner is not None else None,
            "refined": self.refiner.stats["accepted"] if self.refiner is not None else None,
            "threads": cfg.threads,
            # transitions the fast expert chose (teacher data and guided exploration) held in the buffer
            "expert_transitions": int(
                (self.buffer.data["source"][: len(self.buffer)] == SOURCES.index("expert")).sum()
            ),
            "best_eval": self.best_eval,
            "warnings": self.end_notes(),
            "provenance": provenance(),
        }
        path = self.files.summary_file
        atomic_write_text(path, json.dumps(summary, indent=1) + "\n")
        return path

    # -- checkpoints -------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything the run's future depends on (the checkpoint); tests compare two of these."""
        c = self.counters
        env = self.env
        if self.refiner is not None:
            self._prune_episode_logs()
        return {
            "learner": self.learner.state_dict(),
            "buffer": self.buffer.state_dict(),
            "rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "numpy_rng": np.random.get_state(),
            "python_rng": random.getstate(),
            "counters": {k: v for k, v in vars(c).items()},
            # "episode" is the environment's counter after the reset (index + 1), as in older checkpoints
            "env": {
                "base_seed": env.base_seed,
                "index": env.episode_index,
                "start": env.episode_start,
                "episode": env.episode_index + 1,
                "actions": list(c.episode_actions),
                "lengths": list(c.episode_lengths),
            },
            "pending": self._pending.state() if self._pending is not None else None,
            "episode_logs": self.episode_logs,
            "curriculum": self.curriculum,
            "last_losses": self.last_losses,
            "refiner": self.refiner.state_dict() if self.refiner is not None else None,
            "evaluations": list(self.evaluations),
            "best_eval": self.best_eval,
            "validation_episodes": self.validation_episodes,
            "threads": self.config.threads,
        }

    def save_checkpoint(self, path: Path | None = None) -> Path:
        path = path or self.files.last
        atomic_torch_save(self.state_dict(), path)
        return path

    def _check_resume_config(self) -> None:
        """A resume continues the recorded run: only ``steps`` and logging settings may change.

        The thread count is checked with the rest: torch's CPU kernels split their sums by thread,
        so another count rounds differently and the run goes elsewhere (docs/methods.md).
        """
        recorded = self.files.config()
        recorded = recorded.model_copy(update={"safe_reconnect": recorded.trained_reconnecting()})
        given = self.config.model_dump(exclude=RESUMABLE_CHANGES)
        wanted = recorded.model_dump(exclude=RESUMABLE_CHANGES)
        if given != wanted:
            keys = sorted(k for k in wanted if given.get(k) != wanted[k])
            if "threads" in keys:
                raise MagridInputError(
                    f"--resume {self.run_dir}: the run trains with {recorded.threads} torch threads, not "
                    f"{self.config.threads} (another count gives other numbers; see docs/methods.md)"
                )
            raise MagridInputError(
                f"--resume {self.run_dir}: settings differ from the run's config.yaml: {', '.join(keys)}"
            )
        # evaluations may come more or less often; on other episodes or acting otherwise they would not
        # be comparable with the best so far (best.pt)
        evaluated = {k for k, v in self.config.eval if k != "every" and v != getattr(recorded.eval, k)}
        if evaluated:
            raise MagridInputError(
                f"--resume {self.run_dir}: eval.{', eval.'.join(sorted(evaluated))} differ from the run's "
                "config.yaml (only eval.every may change: best.pt was chosen on its evaluations)"
            )

    def _load_checkpoint(self) -> None:
        path = self.files.last
        state = load_checkpoint(path, f"--resume {self.run_dir}")
        self.learner.load_state_dict(state["learner"])
        self.buffer.load_state_dict(state["buffer"])
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        if "numpy_rng" in state:
            np.random.set_state(state["numpy_rng"])
            random.setstate(state["python_rng"])
        for k, v in state["counters"].items():
            setattr(self.counters, k, v)
        self.last_losses = state["last_losses"]
        self.evaluations = list(state.get("evaluations", []))
        self.best_eval = state.get("best_eval")
        self.validation_episodes = state.get("validation_episodes")
        self.episode_logs = dict(state.get("episode_logs", {}))
        self.curriculum = state.get("curriculum", self.curriculum)
        env_state = state["env"]
        current = {
            "index": env_state.get("index", env_state["episode"] - 1),
            "start": env_state.get("start"),
            "base_seed": env_state["base_seed"],
            "actions": env_state["actions"],
            "lengths": env_state.get("lengths"),  # older checkpoints: no cut decision steps to replay
        }
        pending = state.get("pending")
        last = len(current["actions"]) - 1
        pending_fork = {last} if pending and pending["refine"] else set()
        twins = self._restore_states(state.get("refiner") if self.refiner else None, current, pending_fork)
        if pending is not None:
            self._pending = PendingDecision(**pending, twin=twins.get(last))
        RunLogger.truncate(self.files, self.counters.step)

    def _restore_states(
        self, refiner_state: dict[str, Any] | None, current: dict[str, Any], pending_fork: set[int]
    ) -> dict[int, SubstationParallelEnv]:
        """Rebuild the grid states a checkpoint cannot hold (a Grid2Op environment does not pickle) by
        replaying episodes: the refiner pool's twins, the pending decision's twin (``pending_fork``),
        and, last, the current episode, which leaves the environment where the run stopped (same seed,
        same executed actions, a cut stretch cut again: the same grid state).  Each episode is replayed
        once; returns the current episode's twins at ``pending_fork``."""
        wanted: dict[int, set[int]] = {}
        for entry in (refiner_state or {}).get("pool", []):
            wanted.setdefault(int(entry["episode"]), set()).add(int(entry["decision_step"]))
        now = self.counters.episodes
        in_pool_now = wanted.pop(now, set())
        twins: dict[tuple[int, int], SubstationParallelEnv] = {}
        for number, steps in wanted.items():
            log = self.episode_logs.get(number)
            if log is None:  # not in the checkpoint (none is ever missing): those entries are dropped
                continue
            for d, twin in self._replay(log, steps).items():
                twins[(number, d)] = twin
        current_twins = self._replay(current, in_pool_now | pending_fork)
        for d in in_pool_now:
            twins[(now, d)] = current_twins[d]
        if refiner_state:
            self.refiner.load_state_dict(
                refiner_state, twin_of=lambda e: twins.get((int(e["episode"]), int(e["decision_step"])))
            )
        # a state both pooled and pending gets a twin of its own: each is stepped apart
        return {d: current_twins[d].fork() if d in in_pool_now else current_twins[d] for d in pending_fork}

    def _replay(
        self, log: dict[str, Any], fork_at: set[int] = frozenset()
    ) -> dict[int, SubstationParallelEnv]:
        """Reset to a logged episode and step its actions; twins forked before the decisions asked.

        Grid2Op is deterministic for an episode's seed, and the safe steps between decisions are a
        function of the observation, so the same actions (each cut at its logged number of grid
        steps) lead through the same states.
        """
        env = self.env
        env.reset(seed=log["base_seed"], options={"episode": log["index"], "start": log.get("start")})
        lengths = log.get("lengths") or [None] * len(log["actions"])
        twins = {}
        for d, (actions, length) in enumerate(zip(log["actions"], lengths, strict=True)):
            if d in fork_at:
                twins[d] = env.fork()
            env.step(actions, max_grid_steps=length)
        if len(log["actions"]) in fork_at:
            twins[len(log["actions"])] = env.fork()
        return twins


def train(
    config: TrainConfig,
    out: str | Path = "runs",
    run_dir: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[dict[str, float]], None] | None = None,
) -> Path:
    """Train ``config`` (or resume ``run_dir``); returns the run folder."""
    run_dir = Path(run_dir) if run_dir else RunDir.new(config, out).path
    trainer = Trainer(config, run_dir, resume=resume)
    trainer.run(progress)
    trainer.close()
    return run_dir
