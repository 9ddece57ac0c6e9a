"""A trained run as a ``grid2op.Agent.BaseAgent``: decentralised execution of the learned agents.

``grid2op.Runner`` and ``magrid evaluate --agent runs/<run>`` both take it.  Out of danger it does what
the environment did in training (reconnect lines where the run trained so, revert to the reference
topology); in danger every
substation agent proposes its most probable action from its own node embedding, and the coordinator
runs the proposal the central critic values most.  With a shield (``shield = K > 0``,
:mod:`magrid.marl.shield`) keep and the K best joint actions by the critics are simulated first and
the safest runs; ``shield_log`` counts the danger decisions and how often the shield overrode the policy.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from grid2op.Agent import BaseAgent

from magrid.agents.references import safe_mode_action
from magrid.algos.sac import EncodedState, Learner, build_model
from magrid.config import PolicyOptions, TrainConfig
from magrid.errors import MagridInputError
from magrid.grid.actions import ActionSets, load_action_sets
from magrid.grid.datasets import resolve_grid
from magrid.grid.graph import GraphBuilder
from magrid.grid.safety import SafetyModel
from magrid.grid.screening import DCScreen
from magrid.io import load_checkpoint
from magrid.marl.coordinator import Coordinator
from magrid.marl.shield import Shield, ranked_candidates, shared_ranking
from magrid.nn.heads import ActionLayout
from magrid.runs.rundir import RunDir


def require_forecast(learner: Learner, act_forecast: float | None, name: str) -> None:
    """A trigger on the learned loading forecast needs a run that learned one: a one-line error."""
    if act_forecast is not None and learner.model.forecast is None:
        raise MagridInputError(
            f"{name}: this run has no loading forecast (train it with --set sac.forecast=true)"
        )


def require_loading(learner: Learner, gate: str | None, name: str) -> None:
    """The loading gate needs a run that learned a loading critic: a one-line error."""
    if gate == "loading" and learner.model.loading is None:
        raise MagridInputError(
            f"{name}: gate loading needs a run with a loading critic (train it with --set "
            "sac.loading_critic=true and teacher data from magrid teach --all-candidates: the "
            "+loading variant)"
        )


def run_shield(
    action_sets: ActionSets,
    safety: SafetyModel,
    config: TrainConfig,
    grid_danger_rho: float,
    options: PolicyOptions | None = None,
) -> Shield:
    """The shield a run acts with, in training (its own settings) and evaluated (``options`` over
    them); where neither sets the trigger, ``shield_act_rho`` is the grid's danger threshold, where the
    greedy expert acts."""
    acts = (options or PolicyOptions()).as_acted(config, grid_danger_rho)
    return Shield(
        action_sets,
        safety,
        acts["shield"],
        acts["shield_act_rho"],
        acts["shield_choice"],
        acts["shield_cost"],
    )


def acting_state(
    learner: Learner, obs: Any, graph: Any, act_rho: float | None, act_forecast: float | None
) -> EncodedState | None:
    """The encoded state where the pure policy acts, None where it keeps: the max loading reaches
    ``act_rho`` and the learned forecast of keep's max loading reaches ``act_forecast`` (None: no such
    trigger).  The triggers of ``magrid evaluate`` (:class:`PolicyAgent`) and of the training
    evaluation; the decision that follows reads the same embeddings."""
    if act_rho is not None and float(obs.rho.max()) < act_rho:
        return None
    encoded = learner.encode_state(graph.x, graph.edge_attr)
    if act_forecast is None:
        return encoded
    loading = learner.forecast_encoded(encoded)
    return encoded if loading is not None and float(loading.max()) >= act_forecast else None


def gate_values(
    gate: str,
    learner: Learner,
    layout: ActionLayout,
    log_pi: np.ndarray,
    q: np.ndarray,
    qc: np.ndarray,
    loading_drop: np.ndarray | None = None,
) -> np.ndarray:
    """Per joint action (keep first, at index 0), the score ``gate`` picks proposals by; one runs only
    if it scores above keep (above keep plus ``gate_margin`` where :class:`PolicyAgent` applies one).
    ``actor``: its agent's log-probability of it over that agent's keep (keep itself 0); ``loading``:
    the loading critic's predicted drop of the max loading (``loading_drop``, keep 0)."""
    if gate == "loading":
        assert loading_drop is not None  # require_loading checked the run has a loading critic
        return loading_drop
    if gate == "actor":
        keep_of_agent = layout.slot_offsets[layout.joint_agent]
        return np.concatenate([[0.0], log_pi[layout.joint_slot] - log_pi[keep_of_agent]])
    return learner.candidate_values(q, qc) if gate == "lagrangian" else q


def values_scorer(layout: ActionLayout, values: np.ndarray) -> Any:
    """The coordinator's scorer of proposals ``(sub_id, index)`` by per-joint-action ``values``."""

    def scorer(_obs: Any, props: list[tuple[int, int]]) -> np.ndarray:
        return np.array([values[layout.joint_of(s, i)] for s, i in props])

    return scorer


def gate_by(
    coordinator: Coordinator, layout: ActionLayout, values: np.ndarray | None, margin: float = 0.0
) -> None:
    """Let per-joint-action ``values`` (keep first) rank a ParallelEnv coordinator's proposals and gate
    them against keep plus ``margin`` (the ``gate_margin`` :class:`PolicyAgent` applies); None: its own
    rule (a proposal that is not the policy's runs as it is)."""
    coordinator.scorer = None if values is None else values_scorer(layout, values)
    keep = None if values is None else float(values[0]) + margin
    coordinator.keep_scorer = None if keep is None else (lambda _obs: keep)


@dataclass(frozen=True)
class PureDecision:
    """The pure policy's decision on one state: each agent's most probable action, the learner's
    ``(log_pi, q, qc)`` it came from, and the gate's value of every joint action (keep first) that
    picks among the proposals and must beat keep."""

    proposals: np.ndarray
    evaluation: tuple[np.ndarray, np.ndarray, np.ndarray]
    gate_value: np.ndarray


def decide_pure(
    learner: Learner, layout: ActionLayout, encoded: EncodedState, slot_mask: np.ndarray, gate: str
) -> PureDecision:
    """The one pure-policy decision, for a ParallelEnv (:func:`pure_policy_proposals`) and for grid2op
    observations (:class:`PolicyAgent`).  With the loading gate each agent proposes its own legal
    configuration (or keep) the loading critic ranks first, so the coordinator runs the joint action
    it ranks first over all of them, where that beats keep."""
    log_pi, q, qc = learner.evaluate_encoded(encoded, slot_mask)
    drop = learner.loading_drop(encoded) if gate == "loading" else None
    values = gate_values(gate, learner, layout, log_pi, q, qc, drop)
    if drop is None:
        proposals = learner.proposals(log_pi, None, deterministic=True)
    else:
        slot_values = np.zeros(layout.n_slots)  # each agent's keep: 0
        slot_values[layout.joint_slot] = values[1:]
        proposals = learner.proposals(np.where(slot_mask, slot_values, -np.inf), None, deterministic=True)
    return PureDecision(proposals, (log_pi, q, qc), values)


def pure_policy_proposals(
    learner: Learner,
    layout: ActionLayout,
    env: Any,
    gate: str = "reward",
    act_rho: float | None = None,
    act_forecast: float | None = None,
    gate_margin: float = 0.0,
) -> np.ndarray | None:
    """The pure policy's decision in a :class:`~magrid.marl.SubstationParallelEnv` ``env``, as
    ``magrid evaluate --shield 0`` makes it (:class:`PolicyAgent`) with reconnections: each agent's
    most probable action, ``gate`` (with ``gate_margin`` over keep) set on the environment's
    coordinator; None where the triggers say keep.  The training evaluation's and the teacher's
    roll-in's decision."""
    encoded = acting_state(learner, env.obs, env.graph, act_rho, act_forecast)
    if encoded is None:
        return None
    decision = decide_pure(learner, layout, encoded, env.slot_mask(), gate)
    gate_by(env.coordinator, layout, decision.gate_value, gate_margin)
    return decision.proposals


class PolicyAgent(BaseAgent):
    def __init__(
        self,
        env: Any,
        config: TrainConfig,
        learner: Learner,
        action_sets: ActionSets | None = None,
        options: PolicyOptions | None = None,
    ) -> None:
        super().__init__(env.action_space)
        grid = resolve_grid(config.grid)
        self.config = config
        self.learner = learner
        self.action_sets = action_sets or load_action_sets(env, grid.action_sets or grid.name)
        self.layout = ActionLayout.from_action_sets(self.action_sets)
        safety = SafetyModel(env, grid.voltage_band, config.safety)
        self.graphs = GraphBuilder(env, safety, config.model.frame_stack)
        options = options or PolicyOptions()
        acts = options.as_acted(config, grid.danger_rho)  # each option where set, else the run's own
        self.shield = run_shield(self.action_sets, safety, config, grid.danger_rho, options)
        self.shield_screen = acts["shield_screen"]
        self.shield_unsafe = acts["shield_unsafe"]
        screened = self.shield_screen > 0 or self.shield_unsafe > 0
        self.screen = DCScreen(env, self.action_sets) if screened else None
        self.shield_log = {"danger_decisions": 0, "overrides": 0, "simulations": 0}
        self._joint = self.layout.joint_actions  # (sub_id, index) in the critics' joint order
        self.danger_rho = acts["act_rho"]
        self.gate = acts["gate"]
        self.gate_margin = acts["gate_margin"]
        self.safe_reconnect = acts["safe_reconnect"]
        self.act_forecast = acts["act_forecast"]
        require_forecast(learner, self.act_forecast, "act_forecast")
        require_loading(learner, self.gate, "gate")
        self.coordinator = Coordinator(
            self.action_sets, 1, unchanged_keeps=self.config.noop_configs == "keep"
        )
        self.grid_layout = dict(env.grid_layout or {})
        self._last_step = -1
        self.last_proposals: dict[int, int] = {}
        # the last decision's embeddings and (log_pi, q, qc), for inspect-policy; None out of danger
        self.last_encoded: EncodedState | None = None
        self.last_evaluation: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _graph(self, obs: Any) -> Any:
        step = int(obs.current_step)
        graph = (
            self.graphs.reset(obs)
            if step <= self._last_step or self._last_step < 0
            else self.graphs.push(obs)
        )
        self._last_step = step
        return graph

    def act(self, observation: Any, reward: float, done: bool = False) -> Any:
        obs = observation
        graph = self._graph(obs)  # every step: the frame stack follows the episode
        self.last_proposals, self.last_evaluation = {}, None
        encoded = self.last_encoded = acting_state(
            self.learner, obs, graph, self.danger_rho, self.act_forecast
        )
        if encoded is None:
            return safe_mode_action(
                obs, self.action_space, self.action_sets, self.danger_rho, reconnect=self.safe_reconnect
            )
        allow_unchanged = self.config.noop_configs != "mask"
        masks = self.action_sets.legal_masks(obs, allow_unchanged, self.layout.sub_ids)
        slot_mask = np.concatenate([masks[s] for s in self.layout.sub_ids])
        pure = decide_pure(self.learner, self.layout, encoded, slot_mask, self.gate)
        log_pi, q, qc = self.last_evaluation = pure.evaluation
        self.last_proposals = {s: int(p) for s, p in zip(self.layout.sub_ids, pure.proposals, strict=True)}
        resolution = self.coordinator.resolve(
            obs,
            self.last_proposals,
            masks,
            scorer=values_scorer(self.layout, pure.gate_value),
            keep_score=float(pure.gate_value[0]) + self.gate_margin,
        )
        if self.shield.k == 0:
            return self.coordinator.to_action(self.action_space, obs, resolution.executed)
        # what ranks the shield's candidates: the gate's values where it has its own ranking (loading)
        value = (pure.gate_value if self.gate == "loading" else self.learner.candidate_values(q, qc))[1:]
        actor = log_pi[self.layout.joint_slot]
        allowed = slot_mask[self.layout.joint_slot]
        if self.config.noop_configs == "keep":  # the shield simulates changes: an unchanged one is keep
            unchanged = np.concatenate([self.action_sets.unchanged_mask(obs, s) for s in self.layout.sub_ids])
            allowed = (slot_mask & ~unchanged)[self.layout.joint_slot]

        def candidates() -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
            """The shield's ranking (and reserve): only wanted when keep's forecast is unsafe."""
            if self.gate == "actor":
                ranked = ranked_candidates(actor, value, self._joint, allowed)
            else:
                ranked = ranked_candidates(value, actor, self._joint, allowed)
            if self.screen is None or not self.screen.available:
                return ranked, []
            # part of K from the DC screen: physics too
            legal = [c for c, ok in zip(self._joint, allowed, strict=True) if ok]
            order = [(s, i) for s, i, _ in self.screen.rank(obs, legal)]
            reserve = order[self.shield_screen : self.shield_unsafe]
            return shared_ranking(order[: self.shield_screen], ranked, self.shield.k), reserve

        decision = self.shield.decide(obs, self.action_space, resolution.executed, candidates)
        self.shield_log["danger_decisions"] += 1
        self.shield_log["overrides"] += int(decision.overridden)
        self.shield_log["simulations"] += decision.simulations
        if decision.action is not None:
            return decision.action
        return self.coordinator.to_action(self.action_space, obs, decision.executed)


def run_action_sets(run_dir: Path, env: Any, grid: Any) -> ActionSets:
    """The action sets a run folder carries (``actions.npz``: exported runs), else the grid's."""
    path = RunDir(run_dir).exported_actions
    return load_action_sets(env, grid.action_sets or grid.name, path if path.exists() else None)


def load_learner(
    run_dir: str | Path,
    env: Any,
    sets: ActionSets | None = None,
    checkpoint: str = "last",
    flag: str = "--agent",
) -> tuple[TrainConfig, Learner]:
    """The config and learner of a run folder, weights from its ``last`` (or ``best``) checkpoint.

    ``sets``: the run's action sets when the caller already has them (building them costs a pass over
    every set on ieee118).  ``best``: the learner of the best evaluation during training.  ``flag``:
    the command-line flag that named the run, for the one-line errors.
    """
    run_dir = Path(run_dir)
    config = RunDir(run_dir).config()
    path = RunDir(run_dir).checkpoint(checkpoint)
    grid = resolve_grid(config.grid)
    sets = sets if sets is not None else run_action_sets(run_dir, env, grid)
    layout = ActionLayout.from_action_sets(sets)
    graphs = GraphBuilder(env, SafetyModel(env, grid.voltage_band, config.safety), config.model.frame_stack)
    model = build_model(layout, graphs, config)
    config = config.model_copy(update={"device": "cpu"})  # decisions run on the CPU wherever it trained
    learner = Learner(model, config)
    state = load_checkpoint(path, f"{flag} {run_dir}")
    try:
        learner.load_state_dict(state["learner"])
    except (RuntimeError, KeyError) as error:
        raise MagridInputError(
            f"{flag} {run_dir}: checkpoint does not fit this grid "
            f"(trained on {config.grid}): {str(error).splitlines()[0][:120]}"
        ) from None
    model.eval()
    return config, learner


def load_policy_agent(run_dir: str | Path, env: Any, options: PolicyOptions | None = None) -> PolicyAgent:
    """A run folder as an agent, acting as ``options`` say (default: as the run was configured)."""
    options = options or PolicyOptions()
    sets = run_action_sets(Path(run_dir), env, resolve_grid(RunDir(run_dir).config().grid))
    config, learner = load_learner(run_dir, env, sets, options.checkpoint)
    return PolicyAgent(env, config, learner, action_sets=sets, options=options)
