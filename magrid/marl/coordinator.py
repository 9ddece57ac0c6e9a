"""Joint action -> one legal Grid2Op action.

Grid2Op changes at most ``MAX_SUB_CHANGED`` substations per step (1 by default), and grid2op's own
multi-agent environment turns an illegal sum into do-nothing.  magrid arbitrates itself:

1. each agent's proposal is checked: an index outside its action set, or one its mask forbids now
   (cooldown, isolated injection), is *refused* with a reason and that agent keeps;
2. the valid proposals are ranked: by ``scorer`` when one is given (the central critic's value of the
   joint action "this proposal alone", higher first), else by the loading of the most loaded line at
   the proposing substation (the rule-based picker used before training), ties by substation id;
   With ``unchanged_keeps`` (a run's ``noop_configs: keep``) a proposal equal to the substation's
   current topology is *kept*: mapped to keep, so it neither reaches Grid2Op nor spends a cooldown;
3. the first ``max_sub_changed`` run; the others are *deferred* for this step.  With a scorer that
   values keep too (``keep_score``, the critic's value of changing nothing), a proposal runs only if
   it is valued above keep: the critic gates execution.

With one substation per step the joint action space is the union of the agents' sets
(``1 + sum(n_i)`` joint actions), which a central critic can value directly.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from magrid.grid.actions import KEEP, ActionSets

Scorer = Callable[[Any, list[tuple[int, int]]], np.ndarray]
KeepScorer = Callable[[Any], float]


@dataclass(frozen=True)
class Resolution:
    executed: dict[int, int]  # sub_id -> action index that ran
    refused: dict[int, str] = field(default_factory=dict)  # sub_id -> reason
    deferred: dict[int, int] = field(default_factory=dict)  # sub_id -> valid proposal that did not run
    kept: dict[int, int] = field(default_factory=dict)  # sub_id -> proposal equal to its topology, kept


class Coordinator:
    def __init__(
        self,
        action_sets: ActionSets,
        max_sub_changed: int = 1,
        scorer: Scorer | None = None,
        unchanged_keeps: bool = False,
    ) -> None:
        if max_sub_changed < 1:
            raise ValueError("max_sub_changed must be at least 1")
        self.action_sets = action_sets
        self.max_sub_changed = max_sub_changed
        self.scorer = scorer
        self.unchanged_keeps = unchanged_keeps  # TrainConfig.noop_configs == "keep"
        self.keep_scorer: KeepScorer | None = None
        # lines at each substation, for the rule-based ranking
        self._sub_lines = {
            s: np.flatnonzero((action_sets.line_or_sub == s) | (action_sets.line_ex_sub == s))
            for s in action_sets.subs
        }

    def rank(
        self, obs: Any, proposals: list[tuple[int, int]], scorer: Scorer | None = None
    ) -> list[tuple[int, int]]:
        scorer = scorer or self.scorer
        if scorer is not None:
            scores = np.asarray(scorer(obs, proposals), dtype=float)
        else:
            rho = np.asarray(obs.rho)
            scores = np.array(
                [rho[self._sub_lines[s]].max() if self._sub_lines[s].size else 0.0 for s, _ in proposals]
            )
        order = sorted(range(len(proposals)), key=lambda i: (-scores[i], proposals[i][0]))
        return [proposals[i] for i in order]

    def resolve(
        self,
        obs: Any,
        proposals: Mapping[int, int],
        masks: Mapping[int, np.ndarray],
        scorer: Scorer | None = None,
        keep_score: float | None = None,
    ) -> Resolution:
        """Refuse, gate, rank and pick (``scorer`` / ``keep_score`` override the coordinator's own)."""
        refused: dict[int, str] = {}
        kept: dict[int, int] = {}
        valid: list[tuple[int, int]] = []
        for sub_id, index in sorted(proposals.items()):
            index = int(index)
            if index == KEEP:
                continue
            size = self.action_sets.size(sub_id)
            if not 0 <= index < size:
                refused[sub_id] = f"action {index} outside 0..{size - 1}"
            elif not masks[sub_id][index]:
                refused[sub_id] = self.action_sets.legality(obs, sub_id, index).reason or "masked out"
            elif self.unchanged_keeps and self.action_sets.is_unchanged(obs, sub_id, index):
                kept[sub_id] = index
            else:
                valid.append((sub_id, index))
        scorer = scorer or self.scorer
        if keep_score is None and self.keep_scorer is not None:
            keep_score = self.keep_scorer(obs)
        held: list[tuple[int, int]] = []
        if keep_score is not None and scorer is not None and valid:
            scores = np.asarray(scorer(obs, valid), dtype=float)
            held = [v for v, sc in zip(valid, scores, strict=True) if sc <= keep_score]
            valid = [v for v, sc in zip(valid, scores, strict=True) if sc > keep_score]
        ranked = self.rank(obs, valid, scorer) if len(valid) > self.max_sub_changed else valid
        executed = dict(ranked[: self.max_sub_changed])
        deferred = dict(ranked[self.max_sub_changed :] + held)
        return Resolution(executed, refused, deferred, kept)

    def to_action(self, action_space: Any, obs: Any, executed: Mapping[int, int]) -> Any:
        """One Grid2Op action setting every executed substation's configuration."""
        if not executed:
            return action_space({})
        subs = [(s, self.action_sets.set_bus_vector(s, i, obs)) for s, i in executed.items()]
        return action_space({"set_bus": {"substations_id": subs}})
