"""The Safety-LLM and ACE prompts (paper Fig. ``prompt-template``), filled from a stored transition.

A prompt is built from a :class:`PromptInput`: the grid2op observation *of the stored state* (a
snapshot taken when the transition was recorded, never the live environment), the joint action the
agents executed there as ``{line_id: new_bus_id}`` changes, its reward and safety indicators, and any
earlier failed proposals for this transition (the refiner's "failure told back" on retries).

Two templates share one code path:

* ``safety`` (Safety-LLM, the paper's method): all six sections of Fig. ``prompt-template``:
  overview with the voltage band, top-K loaded lines with severity, voltage abnormalities, crucial
  substations with their bus-0 / bus-1 / disconnected lines and bus voltages, RL bad-action examples
  with reward and voltage impact, cooldowns; then the fixed answer format.
* ``ace`` (the ACE baseline): the same task *without the safety information* -- no voltage band, no
  voltage abnormalities or bus voltages, no severity labels, no voltage impact of the bad action.

Line ends and bus ids follow :mod:`magrid.grid.actions`: a change moves the end of the line in a
crucial substation (else the origin end); bus 0 is busbar 1 and bus 1 is busbar 2.  The text is
deterministic for a given state (sorted, fixed precision), so prompts can key the response cache.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from magrid.grid.actions import ActionSets
from magrid.grid.safety import SafetyModel

Template = Literal["safety", "ace"]
# "paper": Fig. prompt-template's order; "fixed-first": the same lines, with the answer format moved up
# and the "NOW, ... at step t" line below them, after the grid overview: everything before it is then
# the same for every state of a grid, and a backend that reuses a computed prefix (llama.cpp) evaluates
# it once; a retry, whose failures told back come last but for the cooldowns, evaluates little more
Order = Literal["paper", "fixed-first"]
ANSWER_PREFIX = "proposed LINE changes: "


@dataclass(frozen=True)
class PromptInput:
    """What the prompt of one stored transition is made of."""

    obs: Any  # grid2op observation of the stored state s_t
    executed: dict[int, int]  # sub_id -> action index the agents executed at s_t
    reward: float  # mean reward per grid step of the transition
    cost_voltage: float  # C_v, mean over the transition's grid steps
    cost_overload: float  # C_l
    voltage_violations_before: int  # out-of-band buses at s_t
    voltage_violations_after: int  # out-of-band buses at s_{t+1}
    step: int  # grid step of s_t within its episode
    failures: tuple[tuple[dict[int, int], str], ...] = field(default_factory=tuple)


@dataclass(frozen=True)
class Prompt:
    text: str
    template: Template
    crucial_subs: tuple[int, ...]  # the substations whose line ends the answer moves (the focus)
    candidate_lines: tuple[int, ...]  # lines the answer may name (connected, not cooling, at an agent)


class PromptBuilder:
    """Fills a template for one grid: its action sets, safety model and thresholds."""

    def __init__(
        self,
        action_sets: ActionSets,
        safety: SafetyModel,
        template: Template = "safety",
        top_k: int = 5,
        overload_threshold: float = 0.95,
        max_crucial: int = 4,
        order: Order = "paper",
    ) -> None:
        self.sets = action_sets
        self.safety = safety
        self.template = template
        self.order = order
        self.top_k = top_k
        self.overload_threshold = overload_threshold
        self.max_crucial = max_crucial
        self.n_line = int(action_sets.n_line)

    # -- pieces ------------------------------------------------------------------------------------
    def loaded_lines(self, obs: Any) -> list[int]:
        """Top-K lines by loading at or above the threshold; the most loaded line if none is."""
        rho = np.asarray(obs.rho, dtype=float)
        order = [int(i) for i in np.argsort(-rho, kind="stable")]
        over = [i for i in order if rho[i] >= self.overload_threshold]
        return (over or order[:1])[: self.top_k]

    def voltage_nodes(self, obs: Any) -> tuple[list[tuple[int, float]], list[tuple[int, float]]]:
        """(under-voltage, over-voltage) nodes as (node id, pu); node id = sub + n_sub * bus."""
        self.safety.bus_voltages_pu(obs)
        per_bus = self.safety.last_bus_pu  # (n_sub, 2), 0 where not energised
        band = self.safety.band
        under, over = [], []
        for sub in range(per_bus.shape[0]):
            for bus in (0, 1):
                v = float(per_bus[sub, bus])
                if v <= 0:
                    continue
                node = sub + per_bus.shape[0] * bus
                if v < band.low:
                    under.append((node, v))
                elif v > band.high:
                    over.append((node, v))
        return under, over

    def crucial_substations(self, obs: Any, lines: list[int], voltage_nodes: list[int]) -> list[int]:
        """Substations at the ends of the loaded lines (then of voltage nodes) that have an agent."""
        n_sub = self.safety.n_sub
        subs: list[int] = []
        for line in lines:
            for sub in (int(self.sets.line_or_sub[line]), int(self.sets.line_ex_sub[line])):
                if sub in self.sets.subs and sub not in subs:
                    subs.append(sub)
        for node in voltage_nodes:
            sub = node % n_sub
            if sub in self.sets.subs and sub not in subs:
                subs.append(sub)
        return subs[: self.max_crucial]

    def substation_lines(self, obs: Any, sub_id: int) -> tuple[list[int], list[int], list[int]]:
        """Lines of ``sub_id`` on bus 0, on bus 1, and disconnected."""
        topo = np.asarray(obs.topo_vect)
        bus0, bus1, off = [], [], []
        for line in range(self.n_line):
            for end_sub, pos in (
                (self.sets.line_or_sub[line], self.sets.line_or_pos[line]),
                (self.sets.line_ex_sub[line], self.sets.line_ex_pos[line]),
            ):
                if int(end_sub) != sub_id:
                    continue
                bus = int(topo[int(pos)])
                (off if bus <= 0 else bus0 if bus == 1 else bus1).append(line)
        return sorted(set(bus0)), sorted(set(bus1)), sorted(set(off))

    def candidate_lines(self, obs: Any, crucial: list[int]) -> list[int]:
        """Lines an answer may name: connected, not cooling down, with an end at a crucial substation."""
        cooling = np.asarray(obs.time_before_cooldown_line) > 0
        sub_cooling = np.asarray(obs.time_before_cooldown_sub) > 0
        out = []
        for sub in crucial:
            if sub_cooling[sub]:
                continue
            bus0, bus1, _ = self.substation_lines(obs, sub)
            out.extend(line for line in bus0 + bus1 if not cooling[line])
        return sorted(set(out))

    def bad_action(self, obs: Any, executed: dict[int, int]) -> dict[int, int]:
        changes: dict[int, int] = {}
        for sub_id, index in sorted(executed.items()):
            changes.update(self.sets.to_changes(sub_id, index, obs))
        return changes

    # -- the template ------------------------------------------------------------------------------
    def build(self, item: PromptInput) -> Prompt:
        obs, safety = item.obs, self.template == "safety"
        band = self.safety.band
        rho = np.asarray(obs.rho, dtype=float)
        lines = self.loaded_lines(obs)
        under, over = self.voltage_nodes(obs)
        crucial = self.crucial_substations(obs, lines, [n for n, _ in under + over] if safety else [])
        per_bus = self.safety.last_bus_pu
        n_sub = per_bus.shape[0]
        now = [f"NOW, let's analyze the current situation at step {item.step} step by step.", ""]
        fixed_first = self.order == "fixed-first"
        out: list[str] = [
            "You are an expert power grid operator with deep knowledge of transmission line overloads"
            + (" and voltage regulation." if safety else "."),
            "",
            *([] if fixed_first else now),
            "1. Grid overview",
            f"  - Total elements: {int(self.sets.dim_topo)}",
            f"  - Operable substations: {_ids(self.sets.sub_ids)}",
            f"  - Total lines: {self.n_line}",
        ]
        if safety:
            out.append(f"  - Voltage normal range: {band.low:.3f}-{band.high:.3f} pu")
        answer_format = [
            "Please provide your response in the following format:",
            "1. [Analysis of critical issues]",
            "2. [Analysis of current topology]",
            "3. [Deep reasoning of bad line change examples]",
            "4. Proposed line changes (bus_id must be 0 or 1)",
            "",
            ANSWER_PREFIX + "{line_id : new_bus_id}",
        ]
        out.append("")
        if fixed_first:  # all above is the same for every state of the grid
            out += [*answer_format, "", *now]
        out += [f"2. Top-{self.top_k} loaded lines (threshold: {100 * self.overload_threshold:.0f}%)"]
        for line in lines:
            label = f"{100 * rho[line]:.1f}%" + (f", {_severity(rho[line])}" if safety else "")
            out += [
                f"  - Line {line} ({label})",
                f"    Connection: Sub {int(self.sets.line_or_sub[line])}"
                f" <-> Sub {int(self.sets.line_ex_sub[line])}",
                f"    Active power flow: {float(obs.p_or[line]):.1f} MW",
            ]
        section = 3
        if safety:
            out += [
                "",
                f"{section}. Voltage abnormalities",
                f"  Under-voltage nodes (<{band.low:.3f} pu): {_nodes(under)}",
                f"  Over-voltage nodes (>{band.high:.3f} pu): {_nodes(over)}",
            ]
            section += 1
        out += ["", f"{section}. Crucial substations (overload{' / voltage' if safety else ''}-related)"]
        for sub in crucial:
            bus0, bus1, off = self.substation_lines(obs, sub)
            out += [
                f"  Sub {sub}:",
                f"  - Bus 0 lines: {_ids(bus0)}",
                f"  - Bus 1 lines: {_ids(bus1)}",
                f"  - Disconnected lines: {_ids(off)}",
            ]
            if safety:
                nodes = [(sub + n_sub * b, float(per_bus[sub, b])) for b in (0, 1) if per_bus[sub, b] > 0]
                out.append(f"  - Voltage nodes: {_nodes(nodes)}")
        section += 1
        bad = self.bad_action(obs, item.executed)
        out += [
            "",
            f"{section}. Bad action examples (RL-derived)",
            f"  - Avoid: {format_changes(bad) if bad else '{} (no change: the agents kept the topology)'}",
            f"  - Reward: {item.reward:.3f}",
        ]
        if safety:
            out.append(
                "  - Voltage impact: "
                + _voltage_impact(item.voltage_violations_before, item.voltage_violations_after)
                + f"; overloaded lines share {100 * item.cost_overload:.1f}%"
            )
        for changes, reason in item.failures:
            out.append(f"  - Also rejected: {format_changes(changes)} ({reason})")
        section += 1
        cooling = np.asarray(obs.time_before_cooldown_line)
        in_cooldown = [int(i) for i in np.flatnonzero(cooling > 0)]
        out += [
            "",
            f"{section}. Operational constraints",
            f"  - Lines in cooldown: {_ids(in_cooldown)}",
            f"  - Remaining steps: {_ids([int(cooling[i]) for i in in_cooldown])}",
            "  - Only lines at the crucial substations can be moved; one substation changes per step.",
        ]
        if not fixed_first:
            out += ["", *answer_format]
        return Prompt(
            "\n".join(out), self.template, tuple(crucial), tuple(self.candidate_lines(obs, crucial))
        )


def format_changes(changes: dict[int, int]) -> str:
    return "{" + ", ".join(f"{line} : {bus}" for line, bus in sorted(changes.items())) + "}"


def _ids(values: Any) -> str:
    values = list(values)
    return ", ".join(str(int(v)) for v in values) if values else "none"


def _nodes(nodes: list[tuple[int, float]]) -> str:
    return ", ".join(f"Node {n}: {v:.3f} pu" for n, v in nodes) if nodes else "none"


def _severity(rho: float) -> str:
    if rho >= 1.0:
        return "critical: over its thermal limit"
    if rho >= 0.95:
        return "high"
    return "moderate"


def _voltage_impact(before: int, after: int) -> str:
    if after > before:
        return f"out-of-band buses rose from {before} to {after}"
    if after < before:
        return f"out-of-band buses fell from {before} to {after}"
    return f"out-of-band buses unchanged ({before})"
