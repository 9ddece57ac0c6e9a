"""Refinement of low-reward joint transitions (paper sections 3.4-3.5), mapped back to the agents.

The pipeline, one round every ``f`` decision steps (= gradient updates), for up to ``per_round``
stored transitions with mean reward per grid step below ``r_thr`` that were not refined before
(worst first), until ``N_LLM`` refined transitions have been appended in all:

1. **propose** -- the LLM proposer builds the Safety-LLM or ACE prompt from the transition's stored
   state (:mod:`magrid.llm.prompt`), asks the backend and parses ``{line_id: new_bus_id}``
   (:mod:`magrid.llm.parse`); the PGRL proposer takes the physics heuristic's best untried
   configuration instead (line loading -> candidate substations -> one-step simulation);
2. **map to agents** -- each change goes to the agent of the substation whose line end it moves
   (:meth:`~magrid.grid.actions.ActionSets.from_changes`); a change outside that agent's action set is
   dropped with its reason;
3. **check** -- each agent's action against its legality mask, then the coordinator's rule (at most
   ``MAX_SUB_CHANGED`` substations, the most loaded first);
4. **re-simulate** -- from a twin of the environment forked at the stored state
   (:meth:`~magrid.marl.parallel_env.SubstationParallelEnv.fork`), through the same decision step the
   agents lived (safe steps included);
5. **verdict** -- *accepted* when the mean reward per grid step is higher, the mean safety cost no
   higher, and no game over appears that the original did not have; the refined joint transition
   ``(s, a*, r*, C_v*, C_l*, s*)`` is then **appended** with ``source = llm | pgrl`` and ``parent`` =
   the original's row.  Otherwise the reason is told back to the proposer and it tries again, up to
   ``K`` tries; then the original stays alone.  The original is never changed.

Every try is one JSON line in ``refinements.jsonl`` of the run folder: prompt, raw answer, parsed
changes, per-agent actions, verdict and reason, reward and cost before and after, latency.  A failing
LLM (down, slow, garbage, hostile) is a recorded reason, never an exception.
"""

from __future__ import annotations

import json
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from magrid.agents.references import PGRLAgent
from magrid.algos.replay import ReplayBuffer, Transition, discounted_sum
from magrid.config import RefineConfig
from magrid.grid.actions import ActionSets
from magrid.llm.backends import Completion, LLMBackend, Request
from magrid.llm.parse import parse_answer
from magrid.llm.prompt import PromptBuilder, PromptInput
from magrid.marl.parallel_env import SubstationParallelEnv
from magrid.nn.heads import ActionLayout

AUDIT_FILE = "refinements.jsonl"
SAME_ACTION = "the same action the agents executed"


@dataclass
class Snapshot:
    """A stored transition that may be refined: its row, and a twin of the environment at ``s_t``."""

    env: SubstationParallelEnv  # forked before the agents' action ran
    row: int
    serial: int
    executed: dict[int, int]
    step_rewards: list[float]
    cost: float  # mean over the transition's grid steps
    cost_voltage: float
    cost_overload: float
    terminated: bool
    episode: int
    decision_step: int
    grid_step: int  # grid step of s_t within its episode
    violations_before: int
    violations_after: int
    rho_after: list[float]

    @property
    def mean_reward(self) -> float:
        return float(np.mean(self.step_rewards)) if self.step_rewards else 0.0


@dataclass
class Proposal:
    changes: dict[int, int] = field(default_factory=dict)  # {line_id: new_bus_id}
    actions: dict[int, int] | None = None  # sub_id -> action index (PGRL proposes these directly)
    prompt: str = ""
    crucial_subs: tuple[int, ...] = ()
    completion: Completion | None = None
    reason: str = ""  # why nothing usable was proposed
    dropped: dict[int, str] = field(default_factory=dict)


class Proposer(Protocol):
    source: str

    def propose(
        self, snap: Snapshot, failures: list[tuple[dict[int, int], str]], attempt: int
    ) -> Proposal: ...


class LLMProposer:
    """Prompt -> LLM -> parsed ``{line: bus}``."""

    source = "llm"

    def __init__(self, backend: LLMBackend, builder: PromptBuilder, max_changes: int, seed: int) -> None:
        self.backend, self.builder, self.max_changes, self.seed = backend, builder, max_changes, seed

    def prompt_input(self, snap: Snapshot, failures: list[tuple[dict[int, int], str]]) -> PromptInput:
        return PromptInput(
            obs=snap.env.obs,
            executed=snap.executed,
            reward=snap.mean_reward,
            cost_voltage=snap.cost_voltage,
            cost_overload=snap.cost_overload,
            voltage_violations_before=snap.violations_before,
            voltage_violations_after=snap.violations_after,
            step=snap.grid_step,
            failures=tuple(failures),
        )

    def propose(self, snap: Snapshot, failures: list[tuple[dict[int, int], str]], attempt: int) -> Proposal:
        prompt = self.builder.build(self.prompt_input(snap, failures))
        request = Request(
            prompt.text,
            prompt.candidate_lines,
            self.max_changes,
            seed=(self.seed * 1_000_003 + snap.serial * 7 + attempt) % 2**31,
        )
        completion = self.backend.complete(request)
        proposal = Proposal(prompt=prompt.text, crucial_subs=prompt.crucial_subs, completion=completion)
        if completion.error:
            proposal.reason = f"LLM: {completion.error}"
            return proposal
        parsed = parse_answer(completion.text, self.builder.n_line, max_changes=self.max_changes)
        proposal.changes, proposal.dropped, proposal.reason = parsed.changes, parsed.dropped, parsed.reason
        return proposal


class PGRLProposer:
    """The physics heuristic in the LLM's place: the best untried configuration by one-step simulation."""

    source = "pgrl"

    def __init__(self, action_sets: ActionSets, top_lines: int = 3) -> None:
        self.sets, self.top_lines = action_sets, top_lines
        self._tried: set[tuple[int, int]] = set()

    def propose(self, snap: Snapshot, failures: list[tuple[dict[int, int], str]], attempt: int) -> Proposal:
        obs = snap.env.obs
        if attempt == 1:  # a new transition: only the agents' own action has been tried
            self._tried = set(snap.executed.items())
        expert = PGRLAgent(snap.env.env.action_space, self.sets, top_lines=self.top_lines)
        for sub_id, index, score in expert.ranked_topologies(obs):
            if (sub_id, index) in self._tried or not np.isfinite(score):
                continue
            self._tried.add((sub_id, index))
            changes = self.sets.to_changes(sub_id, index, obs)
            return Proposal(changes=changes, actions={sub_id: index}, prompt=f"simulated max rho {score:.3f}")
        return Proposal(reason="no untried configuration at the loaded lines' substations")


def out_of_band_buses(env: SubstationParallelEnv, obs: Any) -> int:
    v_pu, _ = env.safety.bus_voltages_pu(obs)
    band = env.safety.band
    return int(np.sum((v_pu < band.low) | (v_pu > band.high)))


class Refiner:
    """Keeps stored states of low-reward transitions and refines them in rounds (see module doc)."""

    def __init__(
        self,
        config: RefineConfig,
        proposer: Proposer,
        layout: ActionLayout,
        gamma: float,
        run_dir: str | Path | None = None,
    ) -> None:
        self.config = config
        self.proposer = proposer
        self.layout = layout
        self.gamma = gamma
        self.agent_index = {s: i for i, s in enumerate(layout.sub_ids)}
        self.pool: OrderedDict[int, Snapshot] = OrderedDict()  # serial -> snapshot, oldest first
        self.pending: list[int] = []  # serials the round in progress has still to examine
        self.pending_round = 0
        self.pending_total = 0
        self.audit_path = Path(run_dir) / AUDIT_FILE if run_dir else None
        self.stats = {"rounds": 0, "examined": 0, "tries": 0, "accepted": 0, "parsed": 0, "mapped": 0}
        self.stats_latency = 0.0

    @property
    def active(self) -> bool:
        """Whether the budget of appended refined transitions is not spent yet."""
        return self.stats["accepted"] < self.config.n_llm

    # -- collecting --------------------------------------------------------------------------------
    def observe(
        self,
        twin: SubstationParallelEnv,
        row: int,
        serial: int,
        executed: dict[int, int],
        info: dict[str, Any],
        terminated: bool,
        live: SubstationParallelEnv,
        episode: int,
        decision_step: int,
        grid_step: int,
    ) -> bool:
        """Keep ``twin`` (forked at ``s_t``) when the transition's mean reward is below ``r_thr``."""
        rewards = list(info["step_rewards"])
        if not self.active or not rewards or float(np.mean(rewards)) >= self.config.r_thr:
            return False
        steps = int(info["grid_steps"])
        self.pool[serial] = Snapshot(
            env=twin,
            row=row,
            serial=serial,
            executed=dict(executed),
            step_rewards=rewards,
            cost=info["cost"] / steps,
            cost_voltage=info["cost_voltage"] / steps,
            cost_overload=info["cost_overload"] / steps,
            terminated=terminated,
            episode=episode,
            decision_step=decision_step,
            grid_step=grid_step,
            violations_before=out_of_band_buses(twin, twin.obs),
            violations_after=0 if terminated else out_of_band_buses(live, live.obs),
            rho_after=[] if terminated else _rounded(live.obs.rho),
        )
        while len(self.pool) > self.config.pool_size:
            self.pool.popitem(last=False)
        return True

    # -- one round ---------------------------------------------------------------------------------
    def run_round(
        self,
        buffer: ReplayBuffer,
        round_index: int | None = None,
        progress: Callable[[int, int], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> list[int]:
        """Refine up to ``per_round`` pooled transitions; returns the rows appended.

        ``progress(done, total)`` is called before each transition and at the end: a round can take a
        minute with a slow LLM, and a training bar that stands still that long looks hung.
        ``should_stop()`` is asked between transitions (Ctrl-C during a long round): the transitions
        not examined yet stay in :attr:`pending` (and in checkpoints), and :meth:`finish_round` goes on
        with them, so a stopped and resumed round examines what the whole round would have.
        """
        for serial in [s for s, snap in self.pool.items() if not buffer.holds(snap.row, s)]:
            del self.pool[serial]  # overwritten in the ring buffer: nothing to refine any more
        todo = sorted(self.pool.values(), key=lambda s: (s.mean_reward, s.serial))[: self.config.per_round]
        self.stats["rounds"] += 1
        rnd = self.stats["rounds"] if round_index is None else round_index
        self.pending = [snap.serial for snap in todo]
        self.pending_round = rnd
        self.pending_total = len(todo)
        return self.finish_round(buffer, progress, should_stop)

    def finish_round(
        self,
        buffer: ReplayBuffer,
        progress: Callable[[int, int], None] | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> list[int]:
        """Examine the transitions of the round in progress that are still :attr:`pending`."""
        appended = []
        total = self.pending_total
        while self.pending:
            if not self.active:
                self.pending = []
                break
            if should_stop is not None and should_stop():
                return appended
            if progress:
                progress(total - len(self.pending), total)
            snap = self.pool.pop(self.pending.pop(0))
            self.stats["examined"] += 1
            row = self.refine(snap, buffer, self.pending_round)
            if row is not None:
                appended.append(row)
        if progress:
            progress(total, total)
        return appended

    def refine(self, snap: Snapshot, buffer: ReplayBuffer, round_index: int = 0) -> int | None:
        failures: list[tuple[dict[int, int], str]] = []
        for attempt in range(1, self.config.tries + 1):
            t0 = time.perf_counter()
            proposal = self.proposer.propose(snap, failures, attempt)
            self.stats["tries"] += 1
            record: dict[str, Any] = {
                "round": round_index,
                "row": snap.row,
                "serial": snap.serial,
                "episode": snap.episode,
                "decision_step": snap.decision_step,
                "grid_step": snap.grid_step,
                "attempt": attempt,
                "source": self.proposer.source,
                "prompt": proposal.prompt,
                "crucial_subs": list(proposal.crucial_subs),
                "original": {f"sub_{s}": i for s, i in snap.executed.items()},
                "original_changes": _changes_of(snap),
                "reward_before": snap.mean_reward,
                "cost_before": snap.cost,
                "game_over_before": snap.terminated,
                "rho_state": _rounded(snap.env.obs.rho),
                "rho_original_after": snap.rho_after,
            }
            if proposal.completion is not None:
                c = proposal.completion
                record.update(
                    answer=c.text,
                    llm_error=c.error,
                    latency_s=c.latency_s,
                    new_tokens=c.new_tokens,
                    prompt_tokens=c.prompt_tokens,
                    cached=c.cached,
                )
                if not c.cached:
                    self.stats_latency += c.latency_s
            record["changes"] = {str(k): v for k, v in proposal.changes.items()}
            row, verdict, reason = self._judge(snap, proposal, record, buffer)
            record.update(verdict=verdict, reason=reason, seconds=time.perf_counter() - t0)
            self._write(record)
            if row is not None:
                return row
            failures.append((proposal.changes, reason))
        return None

    def _judge(
        self, snap: Snapshot, proposal: Proposal, record: dict[str, Any], buffer: ReplayBuffer
    ) -> tuple[int | None, str, str]:
        """Map, check, re-simulate and compare; appends the refined transition when it is better."""
        if proposal.reason:
            return None, "failed", proposal.reason
        self.stats["parsed"] += 1
        env = snap.env
        obs = env.obs
        sets = env.action_sets
        dropped = {str(k): v for k, v in proposal.dropped.items()}
        if proposal.actions is not None:
            per_agent = dict(proposal.actions)
        else:
            mapped = sets.from_changes(proposal.changes, obs, focus=set(proposal.crucial_subs))
            per_agent = mapped.actions
            dropped.update({str(k): v for k, v in mapped.dropped.items()})
        record["agents"] = {f"sub_{s}": i for s, i in per_agent.items()}
        record["dropped"] = dropped
        if proposal.changes and not per_agent:
            return None, "rejected", "no change maps to an agent's action set: " + "; ".join(dropped.values())
        masks = env.all_masks()
        resolution = env.coordinator.resolve(obs, per_agent, {s: masks[s] for s in per_agent})
        record["refused"] = {f"sub_{s}": r for s, r in resolution.refused.items()}
        record["executed"] = {f"sub_{s}": i for s, i in resolution.executed.items()}
        if per_agent and not resolution.executed:
            return None, "rejected", "illegal now: " + "; ".join(resolution.refused.values())
        self.stats["mapped"] += 1
        if resolution.executed == snap.executed:
            return None, "rejected", SAME_ACTION
        outcome = resimulate(env, resolution.executed)
        record.update(
            reward_after=outcome.mean_reward,
            cost_after=outcome.cost,
            game_over_after=outcome.terminated,
            grid_steps_after=outcome.grid_steps,
            rho_after=outcome.rho_after,
        )
        if outcome.terminated and not snap.terminated:
            return None, "rejected", f"game over after {outcome.grid_steps} grid steps"
        if outcome.mean_reward <= snap.mean_reward:
            return (
                None,
                "rejected",
                (f"not better: reward {snap.mean_reward:.3f} -> {outcome.mean_reward:.3f} per step"),
            )
        if outcome.cost > snap.cost + 1e-9:
            return None, "rejected", f"safety cost rose {snap.cost:.3f} -> {outcome.cost:.3f}"
        row = buffer.add(self._transition(snap, resolution.executed, outcome, buffer))
        buffer.data["refined"][snap.row] = True
        self.stats["accepted"] += 1
        record["appended_row"] = row
        return (
            row,
            "accepted",
            (
                f"reward {snap.mean_reward:.3f} -> {outcome.mean_reward:.3f}, "
                f"cost {snap.cost:.3f} -> {outcome.cost:.3f}"
            ),
        )

    def _transition(
        self, snap: Snapshot, executed: dict[int, int], outcome: Outcome, buffer: ReplayBuffer
    ) -> Transition:
        original = buffer.row(snap.row)
        proposals = np.zeros(self.layout.n_agents, dtype=np.int64)
        joint = 0
        for sub_id, index in executed.items():
            proposals[self.agent_index[sub_id]] = index
            joint = self.layout.joint_index(self.agent_index[sub_id], index)
        return Transition(
            x=original["x"],
            edge_attr=original["edge_attr"],
            slot_mask=original["slot_mask"],
            proposals=proposals,
            joint=joint,
            reward=discounted_sum(outcome.step_rewards, self.gamma),
            cost=outcome.cost,
            cost_sum=outcome.cost * outcome.grid_steps,
            cost_voltage=outcome.cost_voltage,
            cost_overload=outcome.cost_overload,
            grid_steps=outcome.grid_steps,
            next_x=outcome.next_x,
            next_edge_attr=outcome.next_edge_attr,
            next_slot_mask=outcome.next_slot_mask,
            terminated=outcome.terminated,
            source=self.proposer.source,
            episode=snap.episode,
            step=snap.decision_step,
            parent=snap.row,
        )

    def _write(self, record: dict[str, Any]) -> None:
        if self.audit_path is None:
            return
        self.audit_path.parent.mkdir(parents=True, exist_ok=True)
        with self.audit_path.open("a") as handle:  # one line per try, flushed: a crash loses nothing
            handle.write(json.dumps(record, default=_json_default) + "\n")

    def state_dict(self) -> dict[str, Any]:
        """Counters, the round in progress and the pool *without* its twins (Grid2Op does not pickle).

        Each pooled entry keeps the episode and decision step of its state, from which the trainer
        rebuilds the twin by replaying that episode (:meth:`load_state_dict`'s ``twin_of``).
        """
        pool = [{k: v for k, v in vars(snap).items() if k != "env"} for snap in self.pool.values()]
        return {
            "stats": dict(self.stats),
            "latency": self.stats_latency,
            "pool": pool,
            "pending": list(self.pending),
            "pending_round": self.pending_round,
            "pending_total": self.pending_total,
        }

    def load_state_dict(
        self,
        state: dict[str, Any],
        twin_of: Callable[[dict[str, Any]], SubstationParallelEnv | None] | None = None,
    ) -> None:
        """Restore :meth:`state_dict`; ``twin_of(entry)`` rebuilds a pooled entry's environment twin.

        Without ``twin_of`` (or in a checkpoint of an older magrid, which had no pool) the pool starts
        empty and refinement goes on with the transitions that come after the resume; an entry whose
        twin cannot be rebuilt (``twin_of`` returns None) is dropped.
        """
        self.stats.update(state["stats"])
        self.stats_latency = float(state["latency"])
        self.pool.clear()
        if twin_of is not None:
            for entry in state.get("pool", []):
                twin = twin_of(entry)
                if twin is not None:
                    self.pool[int(entry["serial"])] = Snapshot(env=twin, **entry)
        self.pending = [s for s in state.get("pending", []) if s in self.pool]
        self.pending_round = int(state.get("pending_round", 0))
        self.pending_total = int(state.get("pending_total", 0))


@dataclass
class Outcome:
    step_rewards: list[float]
    cost: float
    cost_voltage: float
    cost_overload: float
    grid_steps: int
    terminated: bool
    next_x: np.ndarray
    next_edge_attr: np.ndarray
    next_slot_mask: np.ndarray
    rho_after: list[float]

    @property
    def mean_reward(self) -> float:
        return float(np.mean(self.step_rewards)) if self.step_rewards else 0.0


def resimulate(env: SubstationParallelEnv, executed: dict[int, int]) -> Outcome:
    """Run ``executed`` from ``env``'s state on a fresh twin (``env`` itself is left as it is)."""
    twin = env.fork()
    _, _, terms, _, infos = twin.step({f"sub_{s}": i for s, i in executed.items()})
    info = next(iter(infos.values()))
    steps = int(info["grid_steps"])
    return Outcome(
        step_rewards=list(info["step_rewards"]),
        cost=info["cost"] / steps,
        cost_voltage=info["cost_voltage"] / steps,
        cost_overload=info["cost_overload"] / steps,
        grid_steps=steps,
        terminated=bool(next(iter(terms.values()))),
        next_x=twin.graph.x,
        next_edge_attr=twin.graph.edge_attr,
        next_slot_mask=twin.slot_mask(),
        rho_after=_rounded(twin.obs.rho),
    )


def _changes_of(snap: Snapshot) -> dict[str, int]:
    out: dict[str, int] = {}
    for sub_id, index in snap.executed.items():
        out.update(
            {str(k): v for k, v in snap.env.action_sets.to_changes(sub_id, index, snap.env.obs).items()}
        )
    return out


def _rounded(values: Any) -> list[float]:
    return [round(float(v), 4) for v in np.asarray(values)]


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return asdict(value) if hasattr(value, "__dataclass_fields__") else str(value)


def make_refiner(
    config: Any, env: SubstationParallelEnv, layout: ActionLayout, run_dir: str | Path | None = None
) -> Refiner | None:
    """The refiner of a :class:`~magrid.config.TrainConfig`'s method (None for sac and safety-sac)."""
    from magrid.config import METHODS
    from magrid.llm.backends import make_backend

    method = METHODS[config.method]
    if method["refiner"] is None:
        return None
    proposer: Proposer
    if method["refiner"] == "pgrl":
        proposer = PGRLProposer(env.action_sets)
    else:
        builder = PromptBuilder(
            env.action_sets,
            env.safety,
            template=method["template"],
            top_k=config.refine.top_k,
            overload_threshold=env.danger_rho,
        )
        proposer = LLMProposer(make_backend(config.llm), builder, config.refine.max_changes, config.seed)
    return Refiner(config.refine, proposer, layout, config.sac.gamma, run_dir)
