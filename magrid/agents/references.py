"""Reference agents: do-nothing, reconnect, greedy expert, and the paper's PGRL heuristic.

All are ``grid2op.Agent.BaseAgent`` subclasses, so ``grid2op.Runner`` and the L2RPN scoring utilities
run them unchanged.  They share two habits of the top L2RPN agents:

* *safe mode*: while the grid is not in danger (max line loading below ``danger_rho``), reconnect a
  disconnected line when allowed and a simulation says that is safe, else bring a split substation
  back to its reference topology when a simulation says that is safe, else do nothing;
* *simulate before acting*: in danger, candidate actions are simulated one step ahead
  (``obs.simulate``) and the one with the lowest resulting max loading is taken, provided it beats
  doing nothing and does not end the episode.

The greedy expert ranks the union of all substations' action sets with a DC screen and simulates the
most promising (:mod:`magrid.grid.screening`); ``greedy-exhaustive`` simulates all of them.  PGRL
(paper, Sec. baselines) simulates only the substations at the ends of the most loaded lines, which is
its physics guidance.  Every simulation goes through :func:`magrid.grid.screening.simulate`, which gives
``obs.simulate``'s numbers without copying the simulated observation.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from grid2op.Agent import BaseAgent

from magrid.config import ExpertConfig, expert_defaults
from magrid.grid.actions import KEEP, ActionSets
from magrid.grid.screening import (
    DCScreen,
    ForecastGrid,
    best_reconnection,
    forecast_max,
    lines_or_nan,
    result_max_rho,
    safe_reconnection,
    simulated_max_rho,
)

REFERENCE_AGENTS = ("do-nothing", "reconnect", "greedy", "greedy-exhaustive", "pgrl")


def revert_action(obs: Any, action_space: Any, action_sets: ActionSets, danger_rho: float) -> Any | None:
    """Bring one split substation back to its reference topology, if a simulation says it is safe."""
    topo = np.asarray(obs.topo_vect)
    for sub_id, sub in action_sets.subs.items():
        part = topo[sub.start : sub.start + len(sub.elements)]
        if (part == 2).any() and int(obs.time_before_cooldown_sub[sub_id]) == 0:
            vector = np.where(part > 0, 1, 0).astype(np.int32)
            action = action_space({"set_bus": {"substations_id": [(sub_id, vector)]}})
            if simulated_max_rho(obs, action) < danger_rho:
                return action
    return None


def safe_mode_action(
    obs: Any,
    action_space: Any,
    action_sets: ActionSets | None,
    danger_rho: float,
    revert: bool = True,
    reconnect: bool = True,
) -> Any:
    """What an agent does while the grid is not in danger: reconnect where that is safe
    (:func:`~magrid.grid.screening.safe_reconnection`), else revert, else nothing (``reconnect`` /
    ``revert`` False: skip that part)."""
    reconnection = safe_reconnection(obs, action_space, danger_rho) if reconnect else None
    if reconnection is not None:
        return reconnection
    if revert and action_sets is not None:
        action = revert_action(obs, action_space, action_sets, danger_rho)
        if action is not None:
            return action
    return action_space({})


class DoNothingAgent(BaseAgent):
    """Never acts."""

    def act(self, observation: Any, reward: float, done: bool = False) -> Any:
        return self.action_space({})


class ReconnectAgent(BaseAgent):
    """Reconnects a disconnected line when its cooldown allows; the safest one when several can.

    The classic baseline: like grid2op's ``RecoPowerlineAgent`` it reconnects even where the simulation
    says that overloads the grid (only a game over stops it); safe mode checks first
    (:func:`~magrid.grid.screening.reconnection_is_safe`)."""

    def act(self, observation: Any, reward: float, done: bool = False) -> Any:
        found = best_reconnection(observation, self.action_space)
        return found[0] if found else self.action_space({})


class _TopologyExpert(BaseAgent):
    """Safe mode plus simulated topology search in danger; subclasses choose the candidates."""

    # candidates by lightsim2grid's power flows on keep's forecast network where they answer
    # (ForecastGrid: the numbers grid2op's step gives, a fraction of its cost), else by grid2op's step;
    # False: every one by grid2op's step (the exhaustive reference, and benches timing what it saves)
    direct = True

    def __init__(self, action_space: Any, action_sets: ActionSets, danger_rho: float = 0.95) -> None:
        super().__init__(action_space)
        self.action_sets = action_sets
        self.danger_rho = danger_rho

    def candidate_substations(self, obs: Any) -> Iterable[int]:
        raise NotImplementedError

    def candidates(self, obs: Any) -> list[tuple[int, int]]:
        """The legal ``(sub_id, index)`` changes of the candidate substations, keep excluded."""
        masks = self.action_sets.legal_masks(obs, sub_ids=self.candidate_substations(obs))
        return [
            (sub_id, int(index))
            for sub_id, mask in masks.items()
            for index in np.flatnonzero(mask)
            if index != KEEP
        ]

    def forecast(self, obs: Any) -> ForecastGrid:
        """One decision's look-ahead: keep simulated once, the candidates by ForecastGrid (or, with
        ``direct`` off, each by grid2op's step)."""
        return ForecastGrid(obs, self.action_space, direct=self.direct)

    def simulated(
        self, obs: Any, candidates: Iterable[tuple[int, int]], forecast: ForecastGrid | None = None
    ) -> list[tuple[int, int, float]]:
        """``(sub_id, index, simulated max loading)`` of each candidate, in the given order (inf where it
        ends the game), on ``forecast`` (a new one if not given)."""
        forecast = forecast or self.forecast(obs)
        return [
            (sub_id, index, result_max_rho(forecast.candidate(self.action_sets, sub_id, index)))
            for sub_id, index in candidates
        ]

    def ranked_topologies(
        self, obs: Any, forecast: ForecastGrid | None = None
    ) -> list[tuple[int, int, float]]:
        """The simulated candidates ``(sub_id, index, simulated max loading)``, best (lowest) first."""
        candidates = self.candidates(obs)
        if not candidates:
            return []
        return sorted(self.simulated(obs, candidates, forecast), key=lambda f: f[2])

    def topology_choice(self, obs: Any) -> tuple[tuple[int, int] | None, float, np.ndarray]:
        """The best simulated configuration if it beats keep's simulation, else None; its simulated max
        loading (keep's when None); and every line's loading under keep (as :func:`keep_forecast` gives
        it: all NaN where keep ends the game), so that one simulation of keep serves the expert and the
        loading forecast's target.  The expert's decision as teacher data records it."""
        forecast = self.forecast(obs)
        keep_lines = lines_or_nan(None if forecast.keep is None else forecast.keep.rho, int(type(obs).n_line))
        keep = forecast_max(keep_lines)
        ranked = self.ranked_topologies(obs, forecast)
        if ranked and ranked[0][2] < keep:
            sub_id, index, rho = ranked[0]
            return (sub_id, index), rho, keep_lines
        return None, keep, keep_lines

    def best_topology(self, obs: Any, forecast: ForecastGrid | None = None) -> tuple[Any, float] | None:
        """The candidate with the lowest simulated max loading, and that loading."""
        ranked = self.ranked_topologies(obs, forecast)
        if not ranked:
            return None
        sub_id, index, score = ranked[0]
        return self.action_sets.to_action(self.action_space, sub_id, index, obs), score

    def act(self, observation: Any, reward: float, done: bool = False) -> Any:
        obs = observation
        if float(obs.rho.max()) < self.danger_rho:
            return safe_mode_action(obs, self.action_space, self.action_sets, self.danger_rho)
        do_nothing = self.action_space({})
        forecast = self.forecast(obs)
        options = [(do_nothing, result_max_rho(forecast.keep))]
        for found in (best_reconnection(obs, self.action_space), self.best_topology(obs, forecast)):
            if found is not None:
                options.append(found)
        action, score = min(options, key=lambda o: o[1])
        return action if np.isfinite(score) else do_nothing


class ExhaustiveGreedyAgent(_TopologyExpert):
    """In danger, simulates every action of every substation and takes the best (``greedy-exhaustive``),
    each through grid2op's step: the reference the faster searches are timed against."""

    direct = False

    def candidate_substations(self, obs: Any) -> Iterable[int]:
        return self.action_sets.sub_ids


class GreedyExpertAgent(ExhaustiveGreedyAgent):
    """The greedy expert at a fraction of the cost: screen every candidate, simulate the promising ones.

    The DC screen (:class:`~magrid.grid.screening.DCScreen`) orders every legal configuration of every
    substation by its estimated max loading; the ``top`` first are simulated (``top_unsafe`` while the
    best simulated still overloads a line) and the lowest simulated max loading wins, as in the
    exhaustive search.  With ``stop_rho`` the search ends at the first candidate below it.  Without a
    screen (a backend other than lightsim2grid) it is the exhaustive search.  Each simulated candidate
    runs on keep's forecast network (:class:`~magrid.grid.screening.ForecastGrid`: the numbers
    grid2op's step gives, at a fraction of its cost), through grid2op's step where that cannot say.
    ``greedy-exhaustive`` keeps grid2op's step for every candidate: the reference the time is measured
    against.
    """

    direct = True

    def __init__(
        self,
        action_space: Any,
        action_sets: ActionSets,
        danger_rho: float = 0.95,
        screen: DCScreen | None = None,
        config: ExpertConfig | None = None,
    ) -> None:
        super().__init__(action_space, action_sets, danger_rho)
        self.screen = screen
        self.config = config or expert_defaults()

    def ranked_topologies(
        self, obs: Any, forecast: ForecastGrid | None = None
    ) -> list[tuple[int, int, float]]:
        if self.screen is None or not self.screen.available:
            return super().ranked_topologies(obs, forecast)
        order = [(sub_id, index) for sub_id, index, _ in self.screen.rank(obs, self.candidates(obs))]
        if not order:
            return []
        forecast = forecast or self.forecast(obs)
        found: list[tuple[int, int, float]] = []
        budget = self.config.top
        for position, (sub_id, index) in enumerate(order):
            if position >= budget:
                best = min((f[2] for f in found), default=np.inf)
                if best < 1.0 or budget >= self.config.top_unsafe:
                    break
                budget = self.config.top_unsafe  # still overloaded: look further down the ranking
            found.extend(self.simulated(obs, [(sub_id, index)], forecast))
            if self.config.stop_rho is not None and found[-1][2] < self.config.stop_rho:
                break
        return sorted(found, key=lambda f: f[2])


class PGRLAgent(_TopologyExpert):
    """The paper's PGRL refinement heuristic as an agent.

    Candidates come from line loading: the substations at both ends of the ``top_lines`` most loaded
    lines; each of their configurations is simulated one step ahead and the one that best relieves the
    overload without a game over is kept.
    """

    def __init__(
        self, action_space: Any, action_sets: ActionSets, danger_rho: float = 0.95, top_lines: int = 3
    ) -> None:
        super().__init__(action_space, action_sets, danger_rho)
        self.top_lines = top_lines

    def candidate_substations(self, obs: Any) -> Iterable[int]:
        loaded = np.argsort(-np.asarray(obs.rho))[: self.top_lines]
        subs: list[int] = []
        for line_id in loaded:
            for sub_id in (
                int(self.action_sets.line_or_sub[line_id]),
                int(self.action_sets.line_ex_sub[line_id]),
            ):
                if sub_id in self.action_sets.subs and sub_id not in subs:
                    subs.append(sub_id)
        return subs


def make_reference_agent(name: str, env: Any, action_sets: ActionSets, danger_rho: float = 0.95) -> BaseAgent:
    """A reference agent by name (see :data:`REFERENCE_AGENTS`)."""
    if name == "do-nothing":
        return DoNothingAgent(env.action_space)
    if name == "reconnect":
        return ReconnectAgent(env.action_space)
    if name == "greedy":
        return GreedyExpertAgent(env.action_space, action_sets, danger_rho, DCScreen(env, action_sets))
    if name == "greedy-exhaustive":
        return ExhaustiveGreedyAgent(env.action_space, action_sets, danger_rho)
    if name == "pgrl":
        return PGRLAgent(env.action_space, action_sets, danger_rho)
    raise ValueError(f"unknown reference agent {name!r}; valid: {', '.join(REFERENCE_AGENTS)}")
