"""PettingZoo ParallelEnv over Grid2Op: one agent per controllable substation.

* ``possible_agents``: ``sub_<id>`` for every substation with an action set; each acts in
  ``Discrete(1 + n_configs)`` (0 = keep).  Agents stay in ``agents`` for the whole episode; one that
  may not act gets a mask with only "keep".
* Observations: ``{"observation": its substation's node features (frame-stacked) and the grid's max
  loading, "action_mask": int8 mask of the configurations legal now}``.  ``state()`` is the global view
  (all node and edge features, flattened) and :attr:`graph` the same as a :class:`GridGraph` for the
  encoder; :meth:`agent_node` names each agent's node.
* ``step``: the :class:`~magrid.marl.coordinator.Coordinator` resolves the proposals into one legal
  Grid2Op action.  Then, by default, the environment advances through safe steps on its own
  (max loading below ``danger_rho``: reconnect lines, optionally revert split substations to the
  reference topology) and returns to the agents when the grid is in danger again.  Reward and cost are
  summed over the grid steps of such a decision step; ``infos`` give the counts.
* The team reward is the normalised paper reward.  ``terminations`` are game overs, ``truncations``
  the end of the episode's time series; the two never mix.
* A proposal outside the action set or masked out is refused (reported in ``infos``), never raised,
  so ``pettingzoo.test.parallel_seed_test`` (which samples without masks) passes.  ``infos`` hold no
  wall-clock values, so two seeded runs compare equal.
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from magrid.agents.references import safe_mode_action
from magrid.config import (
    AugmentConfig,
    EpisodeSpec,
    GridConfig,
    RewardConfig,
    SafetyConfig,
    TrainConfig,
    safety_defaults,
)
from magrid.grid.actions import ActionSets, load_action_sets
from magrid.grid.datasets import resolve_grid
from magrid.grid.graph import GraphBuilder, GridGraph
from magrid.grid.make import (
    episode_plan,
    grid_splits,
    make_env,
    reset_augmented_episode,
)
from magrid.grid.reward import configured_reward_class
from magrid.grid.safety import SafetyModel
from magrid.marl.coordinator import Coordinator, Scorer


def training_augment(config: TrainConfig) -> AugmentConfig:
    """How a training configuration's episodes are perturbed: its own ``augment``, else the grid's (the
    environment applies it; the teacher's card records it)."""
    return resolve_grid(config.grid).augment if config.augment is None else config.augment


@dataclass(frozen=True)
class DecisionStep:
    """What one decision step did, for the trainer, the teacher and the refiner (the PettingZoo
    ``infos`` carry the same numbers per agent, for PettingZoo users).

    A decision step is the action and the safe stretch played after it, so the grid quantities are
    per grid step (``rewards``) or summed over the stretch (costs and step counts); ``*_mean`` divide
    by its grid steps.
    """

    rewards: list[float]  # one per grid step of the stretch
    cost: float  # C = a_v C_v + a_l C_l, summed over the stretch
    cost_voltage: float
    cost_overload: float
    grid_steps: int
    overload_steps: int  # grid steps with a line over its limit
    voltage_steps: int  # grid steps with a bus out of band
    executed: dict[int, int]  # substation -> configuration index actually run (empty: keep)
    terminated: bool  # a game over
    truncated: bool  # the episode's end (or its step cap)
    illegal_reached_grid2op: bool
    cut: bool = False  # ``max_grid_steps`` ended the safe stretch: ``continue_stretch`` plays on

    @classmethod
    def nothing_played(cls) -> DecisionStep:
        """A decision step before its first grid step: what a stretch adds its grid steps to."""
        return cls(
            rewards=[], cost=0.0, cost_voltage=0.0, cost_overload=0.0, grid_steps=0, overload_steps=0,
            voltage_steps=0, executed={}, terminated=False, truncated=False, illegal_reached_grid2op=False,
        )  # fmt: skip

    @property
    def reward(self) -> float:
        return float(sum(self.rewards))

    @property
    def cost_mean(self) -> float:
        return self.cost / max(self.grid_steps, 1)

    @property
    def cost_voltage_mean(self) -> float:
        return self.cost_voltage / max(self.grid_steps, 1)

    @property
    def cost_overload_mean(self) -> float:
        return self.cost_overload / max(self.grid_steps, 1)


@dataclass(frozen=True)
class DoNothingPass:
    """What doing nothing does on one episode: its first step in the time series, the steps it
    lasts, how many of them are in danger, and the steps at which each danger period begins."""

    first: int
    survived: int
    danger_steps: int
    crossings: list[int]


class SubstationParallelEnv(ParallelEnv):
    metadata: ClassVar[dict[str, Any]] = {"name": "magrid_substations_v0", "render_modes": []}

    @classmethod
    def from_config(
        cls, config: TrainConfig, split: str = "train", max_steps: int | None = None
    ) -> SubstationParallelEnv:
        """The environment a training configuration trains in (the teacher plays in the same one),
        its training episodes perturbed by ``config.augment`` (None: the grid's own augmentation);
        ``split="eval"`` (held-out windows) or ``"validation"`` (the training windows, perturbed only by
        ``config.eval.augment``) with ``max_steps`` are those its evaluation during training plays."""
        validation = split == "validation"
        if validation:
            augment = config.eval.augment or AugmentConfig()
        else:
            augment = training_augment(config) if split == "train" else None
        return cls(
            resolve_grid(config.grid),
            augment=augment,
            split="train" if validation else split,
            backend=config.backend,
            frame_stack=config.model.frame_stack,
            skip_safe_steps=config.skip_safe_steps,
            max_steps=config.max_episode_steps if split == "train" else max_steps,
            danger_rho=config.danger_rho,
            reconnect=config.safe_reconnect,
            safety=config.safety,
            reward=config.reward,
            noop_configs=config.noop_configs,
        )

    def __init__(
        self,
        grid: GridConfig | str,
        *,
        augment: AugmentConfig | None = None,
        split: str = "train",
        backend: str = "lightsim2grid",
        action_sets: ActionSets | str | None = None,
        frame_stack: int = 1,
        danger_rho: float | None = None,
        skip_safe_steps: bool = True,
        revert_to_reference: bool = True,
        reconnect: bool | None = None,
        max_sub_changed: int | None = None,
        scorer: Scorer | None = None,
        max_steps: int | None = None,
        safety: SafetyConfig | None = None,
        reward: RewardConfig | None = None,
        noop_configs: str = "mask",
    ) -> None:
        self.grid = resolve_grid(grid) if isinstance(grid, str) else grid
        if augment is not None:
            self.grid = self.grid.model_copy(update={"augment": augment})
        self.split = split
        self.max_steps = max_steps
        self.env = make_env(self.grid, backend=backend, reward_class=configured_reward_class(reward))
        if max_sub_changed is not None and max_sub_changed != self.env.parameters.MAX_SUB_CHANGED:
            params = self.env.parameters
            params.MAX_SUB_CHANGED = int(max_sub_changed)
            self.env.change_parameters(params)
        self.max_sub_changed = int(max_sub_changed or self.env.parameters.MAX_SUB_CHANGED)
        if isinstance(action_sets, ActionSets):
            self.action_sets = action_sets
        else:
            self.action_sets = load_action_sets(
                self.env, self.grid.action_sets or self.grid.name, action_sets
            )
        self.safety = SafetyModel(self.env, self.grid.voltage_band, safety or safety_defaults())
        self.graphs = GraphBuilder(self.env, self.safety, frame_stack)
        if noop_configs not in ("mask", "allow", "keep"):
            raise ValueError(f"noop_configs: {noop_configs!r}, expected 'mask', 'allow' or 'keep'")
        # TrainConfig.noop_configs: whether a configuration equal to the current topology is legal, and
        # whether the coordinator then runs it (allow) or maps it to keep (keep)
        self.allow_unchanged = noop_configs in ("allow", "keep")
        self.unchanged_keeps = noop_configs == "keep"
        self.coordinator = Coordinator(self.action_sets, self.max_sub_changed, scorer, self.unchanged_keeps)
        self.danger_rho = float(danger_rho if danger_rho is not None else self.grid.danger_rho)
        self.skip_safe_steps = skip_safe_steps
        self.revert_to_reference = revert_to_reference
        self.reconnect = self.grid.reconnect if reconnect is None else reconnect

        self.sub_of = {f"sub_{s}": s for s in self.action_sets.sub_ids}
        self.possible_agents = list(self.sub_of)
        self.agents: list[str] = []
        self._obs_dim = self.graphs.node_dim + 1
        n_nodes, n_edges = self.graphs.n_sub, 2 * self.graphs.n_line
        self.state_space = spaces.Box(
            -np.inf, np.inf, (n_nodes * self.graphs.node_dim + n_edges * self.graphs.edge_dim,), np.float32
        )
        self._masks_key: bytes = b""
        self._masks: dict[int, np.ndarray] = {}
        self._base_seed = 0
        self._episode = 0
        self.episode_start: int | None = None  # the start option of the episode being played
        self.obs: Any = None
        self.graph: GridGraph | None = None
        self.episode_spec: EpisodeSpec | None = None
        self.last_step: DecisionStep | None = None  # what the last step() did
        self.episode_seed: int | None = None

    # -- spaces ------------------------------------------------------------------------------------
    @functools.cache  # noqa: B019 (spaces must be the same objects; env lives long)
    def observation_space(self, agent: str) -> spaces.Space:
        size = self.action_sets.size(self.sub_of[agent])
        return spaces.Dict(
            {
                "observation": spaces.Box(-np.inf, np.inf, (self._obs_dim,), np.float32),
                "action_mask": spaces.Box(0, 1, (size,), np.int8),
            }
        )

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Space:
        return spaces.Discrete(self.action_sets.size(self.sub_of[agent]))

    def agent_node(self, agent: str) -> int:
        """Index of ``agent``'s substation node in :attr:`graph`."""
        return self.sub_of[agent]

    # -- masks -------------------------------------------------------------------------------------
    def all_masks(self) -> dict[int, np.ndarray]:
        """Every substation's legal mask (int8), from :meth:`ActionSets.legal_masks` (cached by what
        a mask depends on); one key for the whole grid skips even that on the many steps that change
        no bus and no cooldown."""
        obs = self.obs
        buses = np.asarray(obs.topo_vect, dtype=np.int8)
        cooling = np.asarray(obs.time_before_cooldown_sub) > 0
        key = buses.tobytes() + cooling.tobytes()
        if key == self._masks_key:
            return self._masks
        masks = {
            s: mask.astype(np.int8)
            for s, mask in self.action_sets.legal_masks(obs, self.allow_unchanged).items()
        }
        self._masks_key, self._masks = key, masks
        return masks

    # -- PettingZoo API ----------------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """Start the next episode of the split.

        ``reset(seed=s)`` restarts the sequence: episode 0 of the split with seed ``s``; later plain
        ``reset()`` calls play episode ``i mod n`` with seed ``s + i``.  ``options={"episode": i}``
        picks episode ``i`` of the sequence; ``options={"start": t}`` starts it at step ``t`` of its
        time series instead of its own start (later only; the window keeps its end).
        """
        if seed is not None:
            self._base_seed, self._episode = int(seed), 0
        if options and "episode" in options:
            self._episode = int(options["episode"])
        spec, episode_seed = episode_plan(
            self.grid, self.env, self._episode + 1, self._base_seed, self.split
        )[-1]
        self._episode += 1
        self.episode_start = (options or {}).get("start")
        if self.episode_start is not None and int(self.episode_start) > spec.start:
            shift = int(self.episode_start) - spec.start
            length = max(spec.length - shift, 1) if spec.length is not None else None
            spec = spec.model_copy(update={"start": spec.start + shift, "length": length})
        augment = self.grid.augment if self.split == "train" else None
        self.obs, spec = reset_augmented_episode(self.env, spec, episode_seed, self.max_steps, augment)
        self.episode_spec, self.episode_seed = spec, episode_seed
        for agent in self.possible_agents:
            self.action_space(agent).seed(episode_seed + self.sub_of[agent])
        self.graph = self.graphs.reset(self.obs)
        self.agents = list(self.possible_agents)
        self.grid_steps = 0
        self.decision_steps = 0
        self.last_step = None  # nothing to continue from another episode
        infos = {a: {"grid_steps": 0, "decision_steps": 0} for a in self.agents}
        return self._observations(), infos

    @property
    def base_seed(self) -> int:
        """The seed of the episode sequence (``reset(seed=s)``): episode ``i`` plays with seed ``s + i``."""
        return self._base_seed

    def do_nothing_pass(self, index: int, seed: int | None = None) -> DoNothingPass:
        """Play episode ``index`` of the split (with ``seed``: as ``reset(seed=seed)`` would) changing
        nothing at all, as a baseline to pick episodes by.  The environment must be reset afterwards."""
        self.reset(seed=seed, options={"episode": index})
        first = self.episode_spec.start if self.episode_spec is not None else 0
        grid, keep = self.env, self.env.action_space({})
        crossings, danger_steps, before, step, done = [], 0, False, first, False
        while not done:
            obs, _, done, _ = grid.step(keep)
            step += 1
            danger = not done and float(obs.rho.max()) >= self.danger_rho
            danger_steps += int(danger)
            if danger and not before:
                crossings.append(step)
            before = danger
        return DoNothingPass(first, step - first, danger_steps, crossings)

    @property
    def split_size(self) -> int:
        """How many episodes (windows) the split has; ``reset(options={"episode": i})`` plays ``i mod n``."""
        splits = grid_splits(self.grid, self.env)
        return len(splits.eval if self.split == "eval" else splits.train)

    @property
    def episode_index(self) -> int:
        """Index in the sequence of the episode being played (``reset(options={"episode": i})``)."""
        return self._episode - 1

    def step(
        self, actions: dict[str, Any], max_grid_steps: int | None = None
    ) -> tuple[dict, dict, dict, dict, dict]:
        """One decision step; ``max_grid_steps`` cuts the safe stretch after it (a training budget).

        A cut decision step ends in a state out of danger; it is neither a termination nor a
        truncation (the episode goes on).  ``last_step.cut`` says so, and :meth:`continue_stretch`
        plays the rest of it (magrid's trainer keeps such a decision pending until then).
        """
        proposals = {self.sub_of[a]: int(v) for a, v in actions.items() if a in self.sub_of}
        all_masks = self.all_masks()
        masks = {s: all_masks[s] for s in proposals}
        resolution = self.coordinator.resolve(self.obs, proposals, masks)
        action = self.coordinator.to_action(self.env.action_space, self.obs, resolution.executed)
        self._decision = (proposals, resolution, self.graph)
        self.decision_steps += 1
        return self._play_stretch(action, max_grid_steps, None)

    def continue_stretch(self, max_grid_steps: int | None = None) -> tuple[dict, dict, dict, dict, dict]:
        """Play on the safe stretch of a decision step ``max_grid_steps`` cut (``last_step.cut``).

        The grid goes exactly where an uncut step would have taken it (the stretch is a function of
        the observations: safe mode from each), and ``last_step`` becomes the whole decision step, as
        if it had never been cut.  A training run stopped by its budget inside a stretch continues
        it this way when resumed with a larger one (magrid/runs/trainer.py).

        Its rewards, costs and step counts (returned and in ``last_step``) are the whole decision
        step's, the cut part included: a caller adds them up once, after the stretch ends.
        """
        if self.last_step is None or not self.last_step.cut:
            raise RuntimeError("continue_stretch: the last decision step was not cut by max_grid_steps")
        return self._play_stretch(self._safe_mode(self.obs), max_grid_steps, self.last_step)

    def _safe_mode(self, obs: Any) -> Any:
        """What a safe grid step runs: a reconnection (where the grid reconnects) or a revert when one
        is due, else nothing."""
        return safe_mode_action(
            obs,
            self.env.action_space,
            self.action_sets,
            self.danger_rho,
            revert=self.revert_to_reference,
            reconnect=self.reconnect,
        )

    def _play_stretch(
        self, action: Any, max_grid_steps: int | None, before: DecisionStep | None
    ) -> tuple[dict, dict, dict, dict, dict]:
        """Run ``action``, then safe mode while the grid is out of danger (``skip_safe_steps``), at
        most ``max_grid_steps`` grid steps; ``before``: the cut part of the same decision step."""
        proposals, resolution, start_graph = self._decision
        b = before or DecisionStep.nothing_played()
        step_rewards, illegal = list(b.rewards), b.illegal_reached_grid2op
        cost_sum, cost_v, cost_l = b.cost, b.cost_voltage, b.cost_overload
        overload_steps, voltage_steps = b.overload_steps, b.voltage_steps  # steps over a limit / out of band
        grid_steps, cut = 0, False  # grid steps of this call
        while True:
            obs, reward, done, info = self.env.step(action)
            grid_steps += 1
            illegal = illegal or bool(info.get("is_illegal"))
            step_rewards.append(float(reward))
            terminated = done and bool(info.get("exception"))
            truncated = done and not terminated
            if terminated:  # the state a game over reaches has no meaningful flows: no cost from it
                break
            self.obs = obs
            indicators = self.safety.indicators(obs)
            cost_sum += indicators.cost
            cost_v += indicators.cost_voltage
            cost_l += indicators.cost_overload
            overload_steps += indicators.any_overload
            voltage_steps += indicators.any_voltage_violation
            if done or not self.skip_safe_steps or indicators.max_rho >= self.danger_rho:
                break
            if max_grid_steps is not None and grid_steps >= max_grid_steps:
                cut = True
                break
            self.graphs.push(obs)  # keep the frame stack in grid time
            action = self._safe_mode(obs)
        self.grid_steps += grid_steps
        if not terminated:  # a truncated episode's last state is real: its value still counts
            self.graph = self.graphs.push(self.obs)
        else:  # a game over has no next state: the graph stays the decision's own (also after a cut)
            self.graph = start_graph
        observations = self._observations()
        executed_any = bool(resolution.executed)
        self.last_step = DecisionStep(
            rewards=step_rewards,
            cost=cost_sum,
            cost_voltage=cost_v,
            cost_overload=cost_l,
            grid_steps=len(step_rewards),
            overload_steps=overload_steps,
            voltage_steps=voltage_steps,
            executed=dict(resolution.executed),
            terminated=terminated,
            truncated=truncated,
            illegal_reached_grid2op=illegal,
            cut=cut,
        )
        common = {
            "cost": cost_sum,
            "cost_voltage": cost_v,
            "cost_overload": cost_l,
            "overload_steps": overload_steps,
            "voltage_steps": voltage_steps,
            "joint_executed": dict(resolution.executed),
            "any_executed": executed_any,
            "illegal_reached_grid2op": illegal,
            "grid_steps": len(step_rewards),
            "step_rewards": step_rewards,
            "episode_grid_steps": self.grid_steps,
            "decision_steps": self.decision_steps,
        }
        infos = {}
        for agent in self.agents:
            sub_id = self.sub_of[agent]
            infos[agent] = {
                **common,
                "proposed": proposals.get(sub_id, 0),
                "executed": resolution.executed.get(sub_id, 0),
                "refused": resolution.refused.get(sub_id, ""),
                "deferred": sub_id in resolution.deferred,
                "kept": sub_id in resolution.kept,  # noop_configs: keep mapped it to keep
            }
        reward_sum = float(sum(step_rewards))
        rewards = dict.fromkeys(self.agents, reward_sum)
        terminations = dict.fromkeys(self.agents, terminated)
        truncations = dict.fromkeys(self.agents, truncated)
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _observations(self) -> dict[str, dict[str, np.ndarray]]:
        features = np.empty((self.graphs.n_sub, self._obs_dim), dtype=np.float32)
        features[:, :-1] = self.graph.x
        features[:, -1] = np.max(self.obs.rho)
        masks = self.all_masks()
        return {
            a: {"observation": features[self.sub_of[a]], "action_mask": masks[self.sub_of[a]]}
            for a in self.agents
        }

    def slot_mask(self) -> np.ndarray:
        """Every agent's mask end to end, in agent order: the learner's slot layout (bool)."""
        masks = self.all_masks()
        return np.concatenate([masks[s].astype(bool) for s in self.action_sets.sub_ids])

    def kept_mask(self) -> np.ndarray:
        """The legal slots the coordinator maps to keep, in :meth:`slot_mask`'s layout (bool).

        With ``noop_configs: keep`` a configuration equal to the substation's current topology is
        legal but never runs: the learner must count its probability as keep's, not as a joint action
        that executes (``executed_distribution``'s ``kept``), so it is stored beside the mask.  All
        False in the other modes (mask: such a slot is illegal; allow: it runs).
        """
        mask = self.slot_mask()
        if not self.unchanged_keeps:
            return np.zeros_like(mask)
        sets = self.action_sets
        return mask & np.concatenate([sets.unchanged_mask(self.obs, s) for s in sets.sub_ids])

    def action_masks(self) -> dict[str, np.ndarray]:
        """Every agent's current mask, also after the episode ended (for a truncated last state)."""
        masks = self.all_masks()
        return {a: masks[self.sub_of[a]] for a in self.possible_agents}

    def state(self) -> np.ndarray:
        return np.concatenate([self.graph.x.ravel(), self.graph.edge_attr.ravel()]).astype(np.float32)

    def fork(self) -> SubstationParallelEnv:
        """An independent twin in the current state, to try other actions from it.

        The refiner keeps one per stored low-reward transition and re-simulates proposals from it
        (PAPER-NOTES item 7: from the transition's own state, never the live environment).  Grid2Op's
        ``env.copy()`` carries the backend, the time series position and the random state of
        maintenance and opponents, so a twin stepped with the stored action reproduces the stored
        next state and reward (tests/test_refine.py).  About 20 ms and 1-2 MB here.  A twin's
        coordinator ranks by its rule (no critic).
        """
        twin = copy.copy(self)
        twin.env = self.env.copy()
        twin.obs = self.obs.copy()
        twin.graphs = self.graphs.fork()
        twin.coordinator = Coordinator(
            self.action_sets, self.max_sub_changed, unchanged_keeps=self.unchanged_keeps
        )
        twin.agents = list(self.agents)
        return twin

    def close(self) -> None:
        self.env.close()
