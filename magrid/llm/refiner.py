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

import hashlib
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
from magrid.config import METHODS, RefineConfig
from magrid.errors import MagridInputError
from magrid.grid.actions import ActionSets
from magrid.llm.audit import SAME_ACTION
from magrid.llm.backends import Completion, LLMBackend, Request, make_backend
from magrid.llm.parse import parse_answer
from magrid.llm.prompt import PromptBuilder, PromptInput
from magrid.marl.parallel_env import DecisionStep, SubstationParallelEnv
from magrid.nn.heads import ActionLayout

AUDIT_FILE = "refinements.jsonl"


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

    @classmethod
    def of(
        cls,
        twin: SubstationParallelEnv,
        live: SubstationParallelEnv,
        step: DecisionStep,
        row: int,
        serial: int,
        episode: int,
        decision_step: int,
        grid_step: int,
    ) -> Snapshot:
        """The snapshot of a decision step: ``twin`` forked at ``s_t``, ``live`` the environment after
        ``step`` (its state ``s_{t+1}``)."""
        terminated = step.terminated
        return cls(
            env=twin,
            row=row,
            serial=serial,
            executed=dict(step.executed),
            step_rewards=list(step.rewards),
            cost=step.cost_mean,
            cost_voltage=step.cost_voltage_mean,
            cost_overload=step.cost_overload_mean,
            terminated=terminated,
            episode=episode,
            decision_step=decision_step,
            grid_step=grid_step,
            violations_before=out_of_band_buses(twin, twin.obs),
            violations_after=0 if terminated else out_of_band_buses(live, live.obs),
            rho_after=[] if terminated else _rounded(live.obs.rho),
        )


@dataclass
class Proposal:
    changes: dict[int, int] = field(default_factory=dict)  # {line_id: new_bus_id}
    actions: dict[int, int] | None = None  # sub_id -> action index (PGRL proposes these directly)
    prompt: str = ""
    crucial_subs: tuple[int, ...] = ()
    completion: Completion | None = None
    reason: str = ""  # why nothing usable was proposed
    dropped: dict[int, str] = field(default_factory=dict)
    sample: int = 0  # which of a best-of-N try's answers


class Proposer(Protocol):
    """Proposes for one try; one with ``propose_all`` (best-of-N) gives several, the best is kept."""

    source: str

    def propose(
        self, snap: Snapshot, failures: list[tuple[dict[int, int], str]], attempt: int
    ) -> Proposal: ...


def prompt_input(snap: Snapshot, failures: list[tuple[dict[int, int], str]]) -> PromptInput:
    """What the prompt of a stored transition is made of (its own state, never the live one)."""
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


def try_seed(seed: int, serial: int, attempt: int, sample: int = 0) -> int:
    """The request seed of a try (sample 0: the seed magrid always used, so cached answers stay valid)."""
    base = (seed * 1_000_003 + serial * 7 + attempt) % 2**31
    if sample == 0:
        return base
    digest = hashlib.sha256(f"{base}:{sample}".encode()).digest()
    return int.from_bytes(digest[:4], "little") % 2**31


class LLMProposer:
    """Prompt -> LLM -> parsed ``{line: bus}``; with ``samples`` N > 1, N sampled answers per try.

    ``forbid_repeat`` asks constrained decoding to exclude the executed action's exact changes (the
    prompt's ``Avoid: {...}``; see :class:`~magrid.llm.parse.AnswerGrammar`).
    """

    source = "llm"

    def __init__(
        self,
        backend: LLMBackend,
        builder: PromptBuilder,
        max_changes: int,
        seed: int,
        samples: int = 1,
        forbid_repeat: bool = False,
    ) -> None:
        self.backend, self.builder, self.max_changes, self.seed = backend, builder, max_changes, seed
        self.samples, self.forbid_repeat = samples, forbid_repeat

    def prompt_input(self, snap: Snapshot, failures: list[tuple[dict[int, int], str]]) -> PromptInput:
        return prompt_input(snap, failures)

    def propose(self, snap: Snapshot, failures: list[tuple[dict[int, int], str]], attempt: int) -> Proposal:
        return self.propose_all(snap, failures, attempt)[0]

    def propose_all(
        self, snap: Snapshot, failures: list[tuple[dict[int, int], str]], attempt: int
    ) -> list[Proposal]:
        """The try's ``samples`` answers, each asked with its own seed (so each is cached on its own)."""
        prompt = self.builder.build(self.prompt_input(snap, failures))
        forbid = None
        if self.forbid_repeat:
            forbid = tuple(sorted(self.builder.bad_action(snap.env.obs, snap.executed).items()))
        out = []
        for sample in range(self.samples):
            request = Request(
                prompt.text,
                prompt.candidate_lines,
                self.max_changes,
                seed=try_seed(self.seed, snap.serial, attempt, sample),
                forbid=forbid,
            )
            completion = self.backend.complete(request)
            proposal = Proposal(
                prompt=prompt.text, crucial_subs=prompt.crucial_subs, completion=completion, sample=sample
            )
            if completion.error:
                proposal.reason = f"LLM: {completion.error}"
            else:
                parsed = parse_answer(completion.text, self.builder.n_line, max_changes=self.max_changes)
                proposal.changes, proposal.dropped = parsed.changes, parsed.dropped
                proposal.reason = parsed.reason
            out.append(proposal)
        return out


class RandomProposer:
    """The control: legal ``{line: bus}`` changes drawn at random where the prompt points the LLM.

    The draw uses the LLM prompt's own focus: the crucial substations (the ends of the most loaded
    lines, then of the voltage nodes) and the lines an answer may name there (connected, not cooling
    down).  One substation that is not cooling down is drawn among those with such lines, then 1 to
    ``max_changes`` of its lines, and each moves to the other bus (a change that changes something);
    a draw equal to the executed action or to a change rejected before on this transition is drawn
    again.  What comes out is a ``{line: bus}`` proposal like a parsed answer and goes through the
    same mapping, masks, coordinator, re-simulation and verdict: its parse rate is 100 % by
    construction, its mapping rate need not be (the resulting topology may be outside the agent's
    action set, or strand an injection).  Seeded by (seed, transition, try): reruns draw the same.
    """

    source = "random"

    def __init__(self, builder: PromptBuilder, max_changes: int, seed: int, redraws: int = 20) -> None:
        self.builder, self.max_changes, self.seed, self.redraws = builder, max_changes, seed, redraws

    def propose(self, snap: Snapshot, failures: list[tuple[dict[int, int], str]], attempt: int) -> Proposal:
        obs = snap.env.obs
        sets = self.builder.sets
        prompt = self.builder.build(prompt_input(snap, failures))
        focus = set(prompt.crucial_subs)
        topo = np.asarray(obs.topo_vect)
        cooling = np.asarray(obs.time_before_cooldown_sub) > 0
        by_sub: dict[int, list[tuple[int, int]]] = {}
        for line in prompt.candidate_lines:
            sub_id, pos = sets.line_end(int(line), focus)  # the end a change of this line moves
            if sub_id in focus and sub_id in sets.subs and not cooling[sub_id] and int(topo[pos]) > 0:
                by_sub.setdefault(sub_id, []).append((int(line), 2 - int(topo[pos])))  # the other bus
        summary = f"random draw at subs {sorted(by_sub)} (crucial: {list(prompt.crucial_subs)})"
        if not by_sub:
            return Proposal(prompt=summary, crucial_subs=prompt.crucial_subs, reason="no line to move")
        rng = np.random.default_rng([self.seed, snap.serial, attempt, 0x5EED])
        avoid = [self.builder.bad_action(obs, snap.executed)] + [changes for changes, _ in failures]
        subs = sorted(by_sub)
        changes: dict[int, int] = {}
        for _ in range(self.redraws):
            moves = by_sub[subs[int(rng.integers(len(subs)))]]
            k = int(rng.integers(1, min(self.max_changes, len(moves)) + 1))
            picked = rng.choice(len(moves), size=k, replace=False)
            changes = dict(sorted(moves[int(i)] for i in picked))
            if changes not in avoid:
                break
        return Proposal(changes=changes, prompt=summary, crucial_subs=prompt.crucial_subs)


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
    """Keeps stored states of low-reward transitions and refines them in rounds (see module doc).

    ``shadows`` are proposers measured beside the run's own on the same transitions: each transition
    the proposer refines is also tried by each shadow, with the same ``K`` tries (its own failures
    told back), mapping, masks, coordinator, re-simulation and verdict, and audited under the
    shadow's name with ``shadow: true``; a shadow's accepted refinement is never appended, and a
    shadow draws nothing from the run's random generators (the twin it re-simulates is a fork), so
    the training run is the same with or without them.
    """

    def __init__(
        self,
        config: RefineConfig,
        proposer: Proposer,
        layout: ActionLayout,
        gamma: float,
        run_dir: str | Path | None = None,
        shadows: list[Proposer] | None = None,
    ) -> None:
        self.config = config
        self.proposer = proposer
        self.shadows = list(shadows or [])
        self.shadow_stats = {
            p.source: {"examined": 0, "tries": 0, "accepted": 0, "parsed": 0, "mapped": 0, "llm_seconds": 0.0}
            for p in self.shadows
        }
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
        step: DecisionStep,
        live: SubstationParallelEnv,
        episode: int,
        decision_step: int,
        grid_step: int,
    ) -> bool:
        """Keep ``twin`` (forked at ``s_t``) when the transition's mean reward is below ``r_thr``."""
        if not self.active or not step.rewards or float(np.mean(step.rewards)) >= self.config.r_thr:
            return False
        self.pool[serial] = Snapshot.of(twin, live, step, row, serial, episode, decision_step, grid_step)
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
        """The proposer's up to ``K`` tries on ``snap`` (then each shadow's); the row appended, if any."""
        row = self._refine(self.proposer, snap, buffer, round_index, self.stats, append=True)
        for shadow in self.shadows:
            stats = self.shadow_stats[shadow.source]
            stats["examined"] += 1
            self._refine(shadow, snap, buffer, round_index, stats, append=False)
        return row

    def _refine(
        self,
        proposer: Proposer,
        snap: Snapshot,
        buffer: ReplayBuffer,
        round_index: int,
        stats: dict[str, Any],
        append: bool,
    ) -> int | None:
        failures: list[tuple[dict[int, int], str]] = []
        for attempt in range(1, self.config.tries + 1):
            t0 = time.perf_counter()
            many = getattr(proposer, "propose_all", None)
            proposals = many(snap, failures, attempt) if many else [proposer.propose(snap, failures, attempt)]
            stats["tries"] += 1
            first = proposals[0]
            record: dict[str, Any] = {
                "round": round_index,
                "row": snap.row,
                "serial": snap.serial,
                "episode": snap.episode,
                "decision_step": snap.decision_step,
                "grid_step": snap.grid_step,
                "attempt": attempt,
                "source": proposer.source,
                "prompt": first.prompt,
                "crucial_subs": list(first.crucial_subs),
                "original": {f"sub_{s}": i for s, i in snap.executed.items()},
                "original_changes": _changes_of(snap),
                "reward_before": snap.mean_reward,
                "cost_before": snap.cost,
                "game_over_before": snap.terminated,
                "rho_state": _rounded(snap.env.obs.rho),
                "rho_original_after": snap.rho_after,
            }
            if not append:
                record["shadow"] = True
            best, judged = self._best(snap, proposals)
            kept = best.proposal
            completions = [p.completion for p in proposals if p.completion is not None]
            if kept.completion is not None:
                fresh = [c for c in completions if not c.cached]
                record.update(
                    answer=kept.completion.text,
                    llm_error=kept.completion.error,
                    latency_s=sum(c.latency_s for c in completions),
                    new_tokens=sum(c.new_tokens for c in completions),
                    prompt_tokens=kept.completion.prompt_tokens,
                    cached=not fresh,
                    llm_calls=len(fresh),
                )
                seconds = sum(c.latency_s for c in fresh)
                if append:
                    self.stats_latency += seconds
                else:
                    stats["llm_seconds"] += seconds
            if len(proposals) > 1:  # best-of-N: every distinct answer, and which was kept
                record.update(samples=len(proposals), distinct=len(judged), chosen=kept.sample)
                record["candidates"] = [j.summary() for j in judged]
            record["changes"] = {str(k): v for k, v in kept.changes.items()}
            record.update(best.fields)
            stats["parsed"] += int(best.parsed)
            stats["mapped"] += int(best.mapped)
            row = None
            if best.verdict == "accepted":
                stats["accepted"] += 1
                if append:
                    assert best.executed is not None and best.outcome is not None
                    transition = self._transition(snap, best.executed, best.outcome, buffer, proposer.source)
                    row = buffer.add(transition)
                    buffer.data["refined"][snap.row] = True
                    record["appended_row"] = row
            record.update(verdict=best.verdict, reason=best.reason, seconds=time.perf_counter() - t0)
            self._write(record)
            if best.verdict == "accepted":
                return row
            failures.append((kept.changes, best.reason))
        return None

    def _best(self, snap: Snapshot, proposals: list[Proposal]) -> tuple[Judged, list[Judged]]:
        """Judge each distinct proposal (one re-simulation per distinct joint action); the best of them
        (accepted first, then the higher reward per step, the lower cost, the earlier sample)."""
        judged: list[Judged] = []
        seen: set[Any] = set()
        outcomes: dict[tuple[tuple[int, int], ...], Outcome] = {}
        for proposal in proposals:
            key = _proposal_key(proposal)
            if key in seen:
                continue
            seen.add(key)
            judged.append(self._judge(snap, proposal, outcomes))
        return max(judged, key=Judged.rank), judged

    def _judge(
        self,
        snap: Snapshot,
        proposal: Proposal,
        outcomes: dict[tuple[tuple[int, int], ...], Outcome] | None = None,
    ) -> Judged:
        """Map, check, re-simulate and compare one proposal (appends nothing: :meth:`_refine` does).

        ``outcomes`` holds the re-simulations of this try by joint action: two answers that map to the
        same action are simulated once.
        """
        if proposal.reason:
            return Judged(proposal, "failed", proposal.reason)
        env = snap.env
        obs = env.obs
        sets = env.action_sets
        fields: dict[str, Any] = {}
        dropped = {str(k): v for k, v in proposal.dropped.items()}
        if proposal.actions is not None:
            per_agent = dict(proposal.actions)
        else:
            mapped = sets.from_changes(proposal.changes, obs, focus=set(proposal.crucial_subs))
            per_agent = mapped.actions
            dropped.update({str(k): v for k, v in mapped.dropped.items()})
        fields["agents"] = {f"sub_{s}": i for s, i in per_agent.items()}
        fields["dropped"] = dropped
        if proposal.changes and not per_agent:
            reason = "no change maps to an agent's action set: " + "; ".join(dropped.values())
            return Judged(proposal, "rejected", reason, fields, parsed=True)
        masks = env.all_masks()
        resolution = env.coordinator.resolve(obs, per_agent, {s: masks[s] for s in per_agent})
        fields["refused"] = {f"sub_{s}": r for s, r in resolution.refused.items()}
        fields["executed"] = {f"sub_{s}": i for s, i in resolution.executed.items()}
        if per_agent and not resolution.executed:
            kept = [f"sub {s}: configuration {i} is the current topology" for s, i in resolution.kept.items()]
            prefix = "nothing to run: " if kept else "illegal now: "  # kept: legal, mapped to keep
            reason = prefix + "; ".join([*resolution.refused.values(), *kept])
            return Judged(proposal, "rejected", reason, fields, parsed=True)
        if resolution.executed == snap.executed:
            return Judged(proposal, "rejected", SAME_ACTION, fields, parsed=True, mapped=True)
        key = tuple(sorted(resolution.executed.items()))
        outcome = outcomes.get(key) if outcomes is not None else None
        if outcome is None:
            outcome = resimulate(env, resolution.executed)
            if outcomes is not None:
                outcomes[key] = outcome
        fields.update(
            reward_after=outcome.mean_reward,
            cost_after=outcome.cost,
            game_over_after=outcome.terminated,
            grid_steps_after=outcome.grid_steps,
            rho_after=outcome.rho_after,
        )
        judged = Judged(proposal, "rejected", "", fields, dict(resolution.executed), outcome, True, True)
        if outcome.terminated and not snap.terminated:
            judged.reason = f"game over after {outcome.grid_steps} grid steps"
        elif outcome.mean_reward <= snap.mean_reward:
            judged.reason = f"not better: reward {snap.mean_reward:.3f} -> {outcome.mean_reward:.3f} per step"
        elif outcome.cost > snap.cost + 1e-9:
            judged.reason = f"safety cost rose {snap.cost:.3f} -> {outcome.cost:.3f}"
        else:
            judged.verdict = "accepted"
            judged.reason = (
                f"reward {snap.mean_reward:.3f} -> {outcome.mean_reward:.3f}, "
                f"cost {snap.cost:.3f} -> {outcome.cost:.3f}"
            )
        return judged

    def _transition(
        self,
        snap: Snapshot,
        executed: dict[int, int],
        outcome: Outcome,
        buffer: ReplayBuffer,
        source: str | None = None,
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
            source=source or self.proposer.source,
            episode=snap.episode,
            step=snap.decision_step,
            parent=snap.row,
            keep_rho=original["keep_rho"],  # the same state s: keep's forecast is the original's
            kept_mask=original["kept_mask"],
            next_kept_mask=outcome.next_kept_mask,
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
            "shadow_stats": {name: dict(stats) for name, stats in self.shadow_stats.items()},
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
        for name, stats in state.get("shadow_stats", {}).items():
            if name in self.shadow_stats:
                self.shadow_stats[name].update(stats)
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
    next_kept_mask: np.ndarray | None = None  # SubstationParallelEnv.kept_mask of s'

    @property
    def mean_reward(self) -> float:
        return float(np.mean(self.step_rewards)) if self.step_rewards else 0.0


@dataclass
class Judged:
    """One proposal's verdict, with the audit fields it adds to its try's record."""

    proposal: Proposal
    verdict: str  # accepted | rejected | failed
    reason: str
    fields: dict[str, Any] = field(default_factory=dict)
    executed: dict[int, int] | None = None
    outcome: Outcome | None = None
    parsed: bool = False
    mapped: bool = False

    def rank(self) -> tuple[float, ...]:
        """Accepted first, then simulated without a new game over, then by reward, cost, sample."""
        o = self.outcome
        level = {"accepted": 3.0, "rejected": 1.0, "failed": 0.0}[self.verdict]
        if self.verdict == "rejected" and o is not None:
            level = 2.0 if "game over" not in self.reason else 1.5
        reward = o.mean_reward if o is not None else -np.inf
        cost = -o.cost if o is not None else -np.inf
        return (level, reward, cost, -float(self.proposal.sample))

    def summary(self) -> dict[str, Any]:
        c = self.proposal.completion
        out: dict[str, Any] = {
            "sample": self.proposal.sample,
            "changes": {str(k): v for k, v in self.proposal.changes.items()},
            "verdict": self.verdict,
            "reason": self.reason,
        }
        if c is not None:
            out.update(answer=c.text, latency_s=c.latency_s, cached=c.cached)
        if self.outcome is not None:
            out.update(reward_after=self.outcome.mean_reward, cost_after=self.outcome.cost)
        return out


def _proposal_key(proposal: Proposal) -> Any:
    """Proposals with the same key are the same answer (best-of-N keeps the distinct ones)."""
    if proposal.reason:
        return ("failed", proposal.reason)
    actions = tuple(sorted(proposal.actions.items())) if proposal.actions is not None else None
    return (tuple(sorted(proposal.changes.items())), actions)


def resimulate(env: SubstationParallelEnv, executed: dict[int, int]) -> Outcome:
    """Run ``executed`` from ``env``'s state on a fresh twin (``env`` itself is left as it is)."""
    twin = env.fork()
    twin.step({f"sub_{s}": i for s, i in executed.items()})
    step = twin.last_step
    return Outcome(
        step_rewards=list(step.rewards),
        cost=step.cost_mean,
        cost_voltage=step.cost_voltage_mean,
        cost_overload=step.cost_overload_mean,
        grid_steps=step.grid_steps,
        terminated=step.terminated,
        next_x=twin.graph.x,
        next_edge_attr=twin.graph.edge_attr,
        next_slot_mask=twin.slot_mask(),
        rho_after=_rounded(twin.obs.rho),
        next_kept_mask=twin.kept_mask(),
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
    method = METHODS[config.method]
    if method.refiner is None:
        return None
    refine = config.refine
    main = method.refiner if refine.proposer == "method" else refine.proposer
    if main in refine.shadow:
        raise MagridInputError(
            f"refine.shadow {refine.shadow}: {main} already refines this {config.method} run; "
            f"shadow proposers are the others ({', '.join(p for p in SHADOWS if p != main)})"
        )
    builder = PromptBuilder(
        env.action_sets,
        env.safety,
        template=method.template or "safety",
        top_k=refine.top_k,
        overload_threshold=env.danger_rho,
        order=refine.prompt_order,
    )
    backend: list[LLMBackend] = []  # one backend (one loaded model) for the proposer and a shadow

    def proposer_of(name: str) -> Proposer:
        if name == "pgrl":
            return PGRLProposer(env.action_sets)
        if name == "random":
            return RandomProposer(builder, refine.max_changes, config.seed)
        if not backend:
            backend.append(make_backend(config.llm))
        return LLMProposer(
            backend[0],
            builder,
            refine.max_changes,
            config.seed,
            samples=config.llm.samples,
            forbid_repeat=refine.forbid_repeat,
        )

    shadows = [proposer_of(name) for name in refine.shadow]
    return Refiner(refine, proposer_of(main), layout, config.sac.gamma, run_dir, shadows=shadows)


SHADOWS = ("llm", "random", "pgrl")
