"""A simulation shield at execution: the policy's few best candidates are simulated before one runs.

The L2RPN winners that learned a policy did not run its first choice blindly: PARL simulated its
top-k, binbinchen / CurriculumAgent simulated the senior's best actions.  The shield does that for the
per-substation agents, and first of all does no harm:

1. keep (change nothing) is simulated one step ahead; when its forecast is safe -- no game over and
   every line loaded below ``act_rho`` -- keep runs, whatever the policy proposed.  At 1.0 the shield
   acts only on an overload; a trained run's shield acts, unless told otherwise, from its grid's danger
   threshold, before an overload, as the greedy expert does (``shield_act_rho``; what the training
   episodes of every grid measured chose over 1.0);
2. otherwise the ``k`` best joint candidates (ranked by the caller: the central critics, ties by the
   actors; the policy's own choice first) are simulated, and among those that neither end the game
   nor raise the safety cost over keep's and that beat keep's max loading, the best by ``choice``
   runs: ``loading`` (the default) the lowest simulated max loading, the greedy expert's rule;
   ``safety`` first those that take the grid out of danger (simulated max loading below ``act_rho``)
   by their simulated safety cost (a bus out of its voltage band counts there, not in the loading),
   then the rest by loading -- survival first, then the paper's safety cost among the candidates
   that are equally out of danger;
   when the lowest simulated max loading among them still overloads a line, the ``reserve`` (the DC
   screen's next candidates, ``shield_unsafe`` in all: the greedy expert's ``top_unsafe`` habit) is
   simulated too, so a hard state gets the expert's wider search and an easy one costs only the K;
3. when none qualifies, the best reconnection of a disconnected line runs if it beats keep, else keep.

Which safety cost must not rise is ``cost``: ``paper`` the paper's C (fractions of buses out of band
and of overloaded lines, weighted 0.9 / 0.1: mostly voltage), ``metric`` the evaluation's SafetyCost
share of the step (0.9 for any overloaded line, 0.1 for any bus out of band: mostly overloads).  Under
``paper`` a candidate that ends an overload by moving one more bus out of band is refused, and an
overloaded line that stays so trips; the greedy expert, which looks at the loading alone, takes it.
``paper-then-metric`` keeps the paper's C wherever it leaves a candidate below the line limits and,
where every candidate it admits (the reserve's too) still overloads a line, admits those the metric's
share admits as well: the voltage protection stays where it costs no overload.  ``none`` checks no
safety cost: any candidate that does not end the game qualifies, the greedy expert's rule, which takes
a move that ends a climb in loading by moving a bus out of band while keep's own forecast is still
below the line limits (held-out episode 5 of ieee36-neurips, docs/results/parts-ieee36-neurips/);
with the ``safety`` choice it ranks by the metric's share.

Keep is simulated once a decision, and the candidates on its forecast network by lightsim2grid's
power flows (:class:`~magrid.grid.screening.ForecastGrid`, the figures grid2op's step gives), through
grid2op's step where that cannot answer.

``k = 0`` is the pure policy: nothing is simulated and the policy's choice runs.  Each decision says
whether it overrode the policy, so evaluations can report how often the shield stepped in.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from itertools import zip_longest
from typing import Any, Literal, get_args

import numpy as np

from magrid.config import ShieldChoice, ShieldCost
from magrid.grid.actions import ActionSets
from magrid.grid.safety import Indicators, SafetyModel
from magrid.grid.screening import ForecastGrid, ForecastResult, best_reconnection

Candidate = tuple[int, int]  # (sub_id, action index)
# the safety cost a candidate may not raise over keep's (the paper's C, the SafetyCost metric's share),
# or "none": no cost check, only the game over (the greedy expert's rule)
CostRule = Literal["paper", "metric", "none"]
# what computes the candidates to simulate and the reserve, ``() -> (ranked, reserve)``: called only when
# keep's forecast is unsafe, so a state where keep is safe costs one simulation and no ranking (a DC
# screen of every configuration)
Candidates = Callable[[], tuple[Sequence[Candidate], Sequence[Candidate]]]


def given(ranked: Sequence[Candidate], reserve: Sequence[Candidate] = ()) -> Candidates:
    """Candidates already ranked (and a reserve), as :meth:`Shield.decide` takes them."""
    return lambda: (ranked, reserve)


@dataclass(frozen=True)
class Outcome:
    """One simulated step: did it end the game, its max loading, the paper's safety cost C and the step's
    share of the SafetyCost metric."""

    game_over: bool
    max_rho: float
    cost: float
    metric_cost: float

    def safe(self, act_rho: float = 1.0) -> bool:
        """No game over, and every line loaded below ``act_rho``."""
        return not self.game_over and self.max_rho < act_rho


@dataclass(frozen=True)
class ShieldDecision:
    executed: dict[int, int]  # sub_id -> action index to run ({} = keep)
    action: Any | None = None  # a grid2op action to run instead (a reconnection), else None
    overridden: bool = False  # what runs differs from the policy's choice
    simulations: int = 0  # keep's and the candidates' (a reconnection search simulates on its own)
    reason: str = ""


class Shield:
    """Simulates keep and the ``k`` best candidates, runs the safest (see the module docstring)."""

    def __init__(
        self,
        action_sets: ActionSets,
        safety: SafetyModel,
        k: int,
        act_rho: float = 1.0,
        choice: ShieldChoice = "loading",
        cost: ShieldCost = "paper",
        direct: bool = True,
    ) -> None:
        if k < 0:
            raise ValueError("the shield's k must be >= 0")
        if choice not in get_args(ShieldChoice):
            raise ValueError(f"the shield's choice must be one of {get_args(ShieldChoice)}, not {choice!r}")
        if cost not in get_args(ShieldCost):
            raise ValueError(f"the shield's cost must be one of {get_args(ShieldCost)}, not {cost!r}")
        self.sets, self.safety, self.k, self.act_rho, self.choice = action_sets, safety, k, act_rho, choice
        self.cost = cost
        # candidates by ForecastGrid's power flows (the same outcomes); False: to time without them
        self.direct = direct

    @staticmethod
    def admits(result: Outcome, keep: Outcome, rule: CostRule) -> bool:
        """``result`` neither ends the game nor raises ``rule``'s safety cost over keep's."""
        if result.game_over:
            return False
        if rule == "none":
            return True
        if rule == "paper":
            return result.cost <= keep.cost
        return result.metric_cost <= keep.metric_cost

    def preference(self, result: Outcome, rule: CostRule = "paper") -> tuple[float, ...]:
        """How a qualifying candidate ranks, lowest best (see ``choice`` in the module docstring)."""
        if self.choice == "loading":
            return (result.max_rho,)
        if result.max_rho < self.act_rho:  # out of danger: the safety cost decides, then the loading
            return (0.0, result.cost if rule == "paper" else result.metric_cost, result.max_rho)
        return (1.0, 0.0, result.max_rho)

    def outcome(self, result: ForecastResult | None) -> Outcome:
        """A simulated step's outcome (None: it ends the game or grid2op refuses it)."""
        return self.outcomes([result])[0]

    def outcomes(self, results: Sequence[ForecastResult | None]) -> list[Outcome]:
        """:meth:`outcome` of each result, their safety indicators computed together."""
        indicators = iter(self.safety.many_indicators([r for r in results if r is not None]))
        game_over = Outcome(True, float("inf"), float("inf"), float("inf"))
        return [game_over if r is None else _outcome_of(next(indicators)) for r in results]

    def decide(
        self,
        obs: Any,
        action_space: Any,
        policy_choice: Mapping[int, int],
        candidates_of: Candidates,
    ) -> ShieldDecision:
        """What runs: ``policy_choice`` (sub -> index, {} = keep) checked against keep and the first K
        of the ranking ``candidates_of()`` returns (a repeat counted once), and its reserve too when the
        lowest simulated max loading among those still overloads a line; ``candidates_of`` is called
        only when keep is unsafe."""
        choice = dict(policy_choice)
        if self.k == 0:
            return ShieldDecision(choice, reason="pure policy")
        forecast = ForecastGrid(obs, action_space, direct=self.direct)
        keep = self.outcome(forecast.keep)
        if keep.safe(self.act_rho):
            return ShieldDecision({}, overridden=bool(choice), simulations=1, reason="keep is safe")
        ranked, reserve = candidates_of()
        candidates: list[Candidate] = []
        if choice:
            (proposed,) = choice.items()  # the coordinator changes one substation at a time
            candidates.append(proposed)
        seen = set(candidates)
        for candidate in ranked:
            if len(candidates) >= self.k:
                break
            if candidate not in seen:
                seen.add(candidate)
                candidates.append(candidate)

        def simulated(batch: Sequence[Candidate]) -> list[Outcome]:
            return self.outcomes([forecast.candidate(self.sets, *c) for c in batch])

        outcomes = simulated(candidates)

        def admitted(rules: tuple[CostRule, ...]) -> list[tuple[int, Outcome]]:
            """(position in the ranking, outcome) of the candidates some rule of ``rules`` admits."""
            return [(i, o) for i, o in enumerate(outcomes) if any(self.admits(o, keep, r) for r in rules)]

        def lowest_rho(rules: tuple[CostRule, ...]) -> float:
            """The lowest simulated max loading they admit: is the search wide enough?"""
            return min((o.max_rho for _, o in admitted(rules)), default=float("inf"))

        rules: tuple[CostRule, ...] = (self.cost,) if self.cost in ("metric", "none") else ("paper",)
        if reserve and lowest_rho(rules) >= 1.0:  # still overloaded: the expert's wider search
            more = [c for c in reserve if c not in seen]
            outcomes += simulated(more)
            candidates += more
        if self.cost == "paper-then-metric" and lowest_rho(rules) >= 1.0:
            rules = ("paper", "metric")  # the paper's C leaves every candidate overloaded: relax it
        simulations = 1 + len(candidates)
        best = min(admitted(rules), key=lambda a: (self.preference(a[1], rules[-1]), a[0]), default=None)
        # out of danger (``safety``) is below act_rho, which keep's unsafe forecast reaches: it beats keep
        if best is not None and best[1].max_rho < keep.max_rho:
            executed = dict([candidates[best[0]]])
            return ShieldDecision(
                executed, overridden=executed != choice, simulations=simulations, reason="safest candidate"
            )
        found = best_reconnection(obs, action_space)
        if found is not None and found[1] < keep.max_rho:
            return ShieldDecision(
                {}, action=found[0], overridden=True, simulations=simulations, reason="reconnection"
            )
        return ShieldDecision({}, overridden=bool(choice), simulations=simulations, reason="keep")


def _outcome_of(indicators: Indicators) -> Outcome:
    return Outcome(False, indicators.max_rho, indicators.cost, indicators.metric_cost)


def ranked_candidates(
    score: np.ndarray, tie_break: np.ndarray, joint: Sequence[Candidate], allowed: np.ndarray
) -> list[Candidate]:
    """The allowed joint candidates ``(sub_id, index)``, best ``score`` first, ties by ``tie_break``."""
    order = np.lexsort((-tie_break, -score))
    return [joint[i] for i in order if allowed[i]]


def shared_ranking(screened: Sequence[Candidate], ranked: Sequence[Candidate], k: int) -> list[Candidate]:
    """The shield's ranking from two sources: ``screened`` (the DC screen's best, as many as its share
    of the K) and the critics' ``ranked``.  The screen's and the critics' first ``k - len(screened)``
    are taken in turns, then the critics' next ones (they fill the places of repeats and of the
    policy's own choice).  Taking turns with the whole of ``ranked`` would give the screen at most
    half of the K, whatever its share."""
    critics_share = max(k - len(screened), 0)
    head = interleave(screened, ranked[:critics_share])
    seen = set(head)
    return head + [c for c in ranked[critics_share:] if c not in seen]


def interleave(first: Sequence[Candidate], second: Sequence[Candidate]) -> list[Candidate]:
    """``first[0], second[0], first[1], ...`` without repeats: two rankings shared fairly.  Linear
    time: ``second`` is often every legal configuration of the grid."""
    merged: list[Candidate] = []
    seen: set[Candidate] = set()
    for pair in zip_longest(first, second):
        for candidate in pair:
            if candidate is not None and candidate not in seen:
                seen.add(candidate)
                merged.append(candidate)
    return merged
