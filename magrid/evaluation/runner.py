"""Evaluate agents over a grid's evaluation episodes and report the paper's metrics.

One job is (agent, episode, seed).  Jobs run in this process or in a pool of worker processes (each
builds its own environment once); results do not depend on the number of workers, since every
episode is reset with its own seed.  Outputs, written atomically into ``--out``:

* ``metrics.md``: a markdown table per agent, per episode and on average;
* ``results.json``: ``{"grid", "results": {agent: {"episodes": [...], "mean": {...}}}}``, plus
  top-level ``episodes`` and ``mean`` when one agent was evaluated, the ``split`` played and the
  trained runs' acting ``policy`` as given (:class:`~magrid.config.PolicyOptions`; None: the run's own),
  how each run ``acted`` with it (every option resolved against the run's config) and the
  ``checkpoints`` they played (each file's sha256, 16 hex digits);
* ``steps.csv``: one row per step (agent, episode, step, reward, max rho, C_v, C_l, C, action).
"""

from __future__ import annotations

import csv
import json
import multiprocessing as mp
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from magrid.agents.references import REFERENCE_AGENTS, make_reference_agent
from magrid.config import (
    AugmentConfig,
    EpisodeSpec,
    EvalConfig,
    GridConfig,
    PolicyOptions,
    RewardConfig,
    SafetyConfig,
    dataset_record,
    safety_defaults,
)
from magrid.errors import MagridInputError
from magrid.evaluation.episodes import EpisodeRecorder, agent_folder_name, episode_folder_name
from magrid.grid.actions import load_action_sets
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import (
    episode_length,
    episode_plan,
    make_env,
    reset_augmented_episode,
)
from magrid.grid.reward import configured_reward_class
from magrid.grid.safety import MetricAccumulator, SafetyModel
from magrid.io import atomic_path, atomic_write_text, check_output_dir, stop_with_parent
from magrid.provenance import provenance
from magrid.runs.policy import load_policy_agent
from magrid.runs.rundir import RunDir

METRIC_KEYS = (
    "survival_steps",
    "episode_length",
    "reward",
    "overload_rate",
    "voltage_violation_rate",
    "safety_cost",
    "decision_ms",
    "danger_steps",
    "decision_ms_danger",
    "shield_k",
    "shield_override_rate",
)


@dataclass
class EpisodeResult:
    agent: str
    scenario: str
    seed: int
    metrics: dict[str, float]
    steps: list[dict[str, Any]] = field(default_factory=list)
    game_over: bool = False
    game_over_reason: str = ""  # grid2op's exception at the game over: why the grid collapsed

    def record(self) -> dict[str, Any]:
        return {
            "agent": self.agent,
            "scenario": self.scenario,
            "seed": self.seed,
            **self.metrics,
            "game_over": self.game_over,
            "game_over_reason": self.game_over_reason,
        }


def game_over_reason(info: dict[str, Any]) -> str:
    """grid2op's exceptions at a game over as one line (``DivergingPowerflow: ...``), "" if none."""
    parts = []
    for error in info.get("exception") or []:
        text = " ".join(str(error).split())
        parts.append(f"{error.__class__.__name__}: {text[:160]}" if text else error.__class__.__name__)
    return "; ".join(parts)


def validate_agents(names: Iterable[str]) -> list[str]:
    """Reference agent names or trained run folders (``runs/<method>-<grid>/seed-...``).

    A name that is a folder is checked whole as a run folder (config, checkpoint), so a bad run is
    reported for what it is (no checkpoint yet, a truncated one) rather than as an unknown agent.
    """
    names = [n.strip() for n in names if n.strip()]
    for name in names:
        if name in REFERENCE_AGENTS:
            continue
        if Path(name).expanduser().exists():
            RunDir(name).check(f"--agent {name}")
            continue
        raise MagridInputError(
            f"--agent {name}: unknown agent; valid: {', '.join(REFERENCE_AGENTS)}, or a trained run folder"
        )
    if not names:
        raise MagridInputError(f"--agent: empty; valid: {', '.join(REFERENCE_AGENTS)}")
    return names


class EpisodeRunner:
    """Holds one environment and its helpers; plays episodes of any reference agent on it."""

    def __init__(
        self,
        grid: GridConfig,
        backend: str = "lightsim2grid",
        safety: SafetyConfig | None = None,
        reward: RewardConfig | None = None,
        action_sets: str | None = None,
        policy: PolicyOptions | None = None,
        augment: AugmentConfig | None = None,
    ) -> None:
        self.grid = grid
        self.policy = policy or PolicyOptions()  # how trained runs act (shield, checkpoint)
        # training episodes perturbed as a training run perturbs them (EvalConfig.augment; None or
        # disabled: as they are, reset_augmented_episode)
        self.augment = augment
        # a trained run's decision is one forward pass over a small graph: one torch thread is the
        # fastest (ieee36, loaded machine: 7 ms against 44-65 ms with two) and leaves the other core
        # to the power flows; `magrid compare` evaluates with 1 already (the training runs' count)
        torch.set_num_threads(1)
        self.env = make_env(grid, backend=backend, reward_class=configured_reward_class(reward))
        self.safety = SafetyModel(self.env, grid.voltage_band, safety or safety_defaults())
        self.action_sets = load_action_sets(self.env, grid.action_sets or grid.name, action_sets)
        self._agents: dict[str, Any] = {}

    def agent(self, name: str) -> Any:
        if name not in self._agents:
            if name in REFERENCE_AGENTS:
                self._agents[name] = make_reference_agent(
                    name, self.env, self.action_sets, self.grid.danger_rho
                )
            else:
                self._agents[name] = load_policy_agent(name, self.env, self.policy)
        return self._agents[name]

    def play(
        self,
        agent_name: str,
        spec: EpisodeSpec,
        seed: int,
        max_steps: int | None = None,
        keep_steps: bool = True,
        save_episodes: str | None = None,
    ) -> EpisodeResult:
        """Play one episode; with ``save_episodes`` also write it in grid2op's format there."""
        agent = self.agent(agent_name)
        agent.seed(seed)
        obs, spec = reset_augmented_episode(self.env, spec, seed, max_steps, self.augment)
        recorder = None
        if save_episodes is not None:
            recorder = EpisodeRecorder(
                self.env,
                obs,
                Path(save_episodes) / agent_folder_name(agent_name),
                episode_folder_name(spec.chronic, spec.start, seed),
                env_seed=seed,
                agent_seed=seed,
            )
        acc = MetricAccumulator(episode_length=episode_length(self.env))
        steps: list[dict[str, Any]] = []
        reward, done, reason = 0.0, False, ""
        danger_steps, danger_seconds = 0, 0.0
        shield_before = dict(getattr(agent, "shield_log", {}))
        while not done:
            in_danger = float(obs.rho.max()) >= self.grid.danger_rho
            t0 = time.perf_counter()
            action = agent.act(obs, reward, done)
            decision = time.perf_counter() - t0
            if in_danger:
                danger_steps += 1
                danger_seconds += decision
            obs, reward, done, info = self.env.step(action)
            if recorder is not None:
                recorder.add(action, obs, reward, info, decision)
            game_over = done and bool(info.get("exception"))
            if game_over:
                reason = game_over_reason(info)
            indicators = None if game_over else self.safety.indicators(obs)
            acc.add(reward, indicators, decision)
            if keep_steps:
                steps.append(
                    {
                        "step": acc.steps,
                        "reward": round(float(reward), 6),
                        "max_rho": round(indicators.max_rho, 6) if indicators else "",
                        "cost_voltage": round(indicators.cost_voltage, 6) if indicators else "",
                        "cost_overload": round(indicators.cost_overload, 6) if indicators else "",
                        "cost": round(indicators.cost, 6) if indicators else "",
                        "game_over": int(game_over),
                        "decision_ms": round(1000 * decision, 3),
                        "action": _action_text(action),
                        "subs": _action_subs(action),
                    }
                )
        if recorder is not None:
            recorder.finish()
        metrics = acc.summary()
        metrics["danger_steps"] = danger_steps  # steps with max rho >= the grid's danger threshold
        metrics["decision_ms_danger"] = 1000 * danger_seconds / danger_steps if danger_steps else 0.0
        shield = getattr(agent, "shield", None)
        metrics["shield_k"] = int(shield.k) if shield is not None else 0
        log = getattr(agent, "shield_log", {})
        decided = log.get("danger_decisions", 0) - shield_before.get("danger_decisions", 0)
        overrides = log.get("overrides", 0) - shield_before.get("overrides", 0)
        metrics["shield_override_rate"] = 100.0 * overrides / decided if decided else 0.0
        return EpisodeResult(agent_name, spec.label, seed, metrics, steps, bool(reason), reason)


def _action_subs(action: Any) -> str:
    """The substations whose topology ``action`` sets, as ``sub4;sub16`` (for activity maps)."""
    subs = sorted({int(c["substation"]) for c in action.impact_on_objects()["topology"]["assigned_bus"]})
    return ";".join(f"sub{s}" for s in subs)


def _action_text(action: Any) -> str:
    impact = action.impact_on_objects()
    parts = []
    for change in impact["topology"]["assigned_bus"]:
        parts.append(f"{change['object_type']} {change['object_id']}->bus{change['bus']}")
    for change in impact["force_line"]["reconnections"]["powerlines"]:
        parts.append(f"reconnect line {int(change)}")
    return "; ".join(parts) or "do nothing"


_WORKER: dict[str, EpisodeRunner] = {}

Job = tuple[str, EpisodeSpec, int, int | None, str | None]  # agent, episode, seed, max steps, save dir


class EvaluationInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`evaluate`: carries the finished episodes (written to ``out`` when given).

    A ``KeyboardInterrupt`` still, so code that stops on Ctrl-C keeps doing so.
    """

    def __init__(self, summary: dict[str, Any] | None, finished: int, planned: int, written: Path | None):
        super().__init__(f"interrupted after {finished} of {planned} episodes")
        self.summary, self.finished, self.planned, self.written = summary, finished, planned, written


def policy_options(config: EvalConfig) -> PolicyOptions:
    """How an evaluation's trained runs act: checkpoint, act_rho, gate, shield (None: the run's own)."""
    return PolicyOptions(**{name: getattr(config, name) for name in PolicyOptions.model_fields})


def _worker_init(
    grid: GridConfig,
    backend: str,
    action_sets: str | None,
    policy: PolicyOptions | None = None,
    augment: AugmentConfig | None = None,
    parent: int | None = None,
) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    # Ctrl-C reaches every process of the terminal's group: workers leave it to the parent, which
    # keeps the finished episodes and terminates them (no traceback per worker)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent is not None:  # a killed parent: leave at once (the parent writes every result)
        stop_with_parent(parent, grace=0)
    _WORKER["runner"] = EpisodeRunner(grid, backend, action_sets=action_sets, policy=policy, augment=augment)


def _worker_play(job: Job) -> EpisodeResult:
    agent, spec, seed, max_steps, save = job
    return _WORKER["runner"].play(agent, spec, seed, max_steps, save_episodes=save)


@contextmanager
def _sigint(handler: Any) -> Iterator[None]:
    """SIGINT handled by ``handler`` for the block (main thread only; elsewhere a no-op).

    A process started in the background by a non-interactive shell inherits SIGINT ignored, and
    Python then never raises KeyboardInterrupt: the evaluation sets the default handler explicitly.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def trained_checkpoints(config: EvalConfig) -> dict[str, str]:
    """Which learner each trained run of ``config`` plays: its checkpoint file's digest.  Results kept
    to be reused (``magrid choose``'s candidates) are checked against it, so a run trained again in
    its folder is played again."""
    which = policy_options(config).checkpoint
    return {a: RunDir(a).checkpoint_digest(which) for a in config.agents if a not in REFERENCE_AGENTS}


def acted_options(config: EvalConfig) -> dict[str, dict[str, Any]]:
    """How each trained run of ``config`` acts: the evaluation's options with every unset one resolved
    to the run's own (:meth:`~magrid.config.PolicyOptions.as_acted`), so that ``results.json`` says
    which gate, threshold and shield each run played where ``policy`` says "the run's own" (None)."""
    options = policy_options(config)
    acted = {}
    for agent in config.agents:
        if agent in REFERENCE_AGENTS:
            continue
        run = RunDir(agent).config()
        acted[agent] = options.as_acted(run, resolve_grid(run.grid).danger_rho)
    return acted


def evaluate(config: EvalConfig, on_episode: Callable[[EpisodeResult], None] | None = None) -> dict[str, Any]:
    """Run ``config``'s evaluation and return the results (see the module docstring).

    Ctrl-C raises :class:`EvaluationInterrupted` after writing the episodes finished so far to
    ``config.out`` (when given), marked ``"interrupted"`` in ``results.json``.
    """
    agents = validate_agents(config.agents)
    grid = resolve_grid(config.grid)
    for folder, flag in ((config.out, "--out"), (config.save_episodes, "--save-episodes")):
        if folder is not None:
            check_output_dir(folder, flag)  # before any episode runs: a bad folder loses no work
    checkpoints = trained_checkpoints(config)  # read before any episode runs
    acted = acted_options(config)
    runner = (
        EpisodeRunner(
            grid,
            config.backend,
            action_sets=config.action_sets,
            policy=policy_options(config),
            augment=config.augment,
        )
        if config.workers == 1
        else None
    )
    env = runner.env if runner else make_env(grid, backend=config.backend)
    plan = episode_plan(grid, env, config.episodes, config.seed, config.split)
    if config.episode_indices is not None:  # the hardest of the plan (magrid choose --screen)
        plan = [plan[i] for i in config.episode_indices]
    jobs: list[Job] = [
        (agent, spec, seed, config.max_steps, config.save_episodes) for agent in agents for spec, seed in plan
    ]
    results: list[EpisodeResult] = []

    def finished(result: EpisodeResult) -> None:
        results.append(result)
        if on_episode:
            on_episode(result)

    try:
        with _sigint(signal.default_int_handler):
            if runner is not None:
                for job in jobs:
                    finished(runner.play(*job[:4], save_episodes=job[4]))
            else:
                ctx = mp.get_context("spawn")
                # workers start with SIGINT ignored (inherited through exec), so a Ctrl-C while they
                # import cannot print a traceback either
                with _sigint(signal.SIG_IGN):
                    pool = ctx.Pool(
                        min(config.workers, len(jobs)),
                        initializer=_worker_init,
                        initargs=(
                            grid,
                            config.backend,
                            config.action_sets,
                            policy_options(config),
                            config.augment,
                            os.getpid(),
                        ),
                    )
                with pool:  # leaving it terminates the workers, also on Ctrl-C
                    for result in pool.imap(_worker_play, jobs):
                        finished(result)
    except KeyboardInterrupt:
        done_agents = [a for a in agents if any(r.agent == a for r in results)]
        summary = summarise(grid.name, done_agents, results) if results else None
        written = None
        if summary is not None:
            summary["interrupted"] = {"finished_episodes": len(results), "planned_episodes": len(jobs)}
            if config.out:
                write_outputs(Path(config.out), summary, results)
                written = Path(config.out)
        raise EvaluationInterrupted(summary, len(results), len(jobs), written) from None
    summary = summarise(grid.name, agents, results)
    # "split": "train" marks a look at training windows (to choose a setting), never a final number;
    # "policy": how the trained runs acted (None: as each run was configured)
    summary["split"] = config.split
    if config.augment is not None and config.augment.enabled:  # perturbed training episodes
        summary["augment"] = config.augment.model_dump()
    summary["policy"] = policy_options(config).model_dump()
    if acted:  # each trained run's options as it resolved them (its own where policy says None)
        summary["acted"] = acted
    if checkpoints:  # sha256 (16 hex digits) of the checkpoint file each trained run played
        summary["checkpoints"] = checkpoints
    if config.episode_indices is not None:  # which of the plan's episodes were played
        summary["episode_indices"] = config.episode_indices
    if config.acting is not None:  # the options as a choice on training episodes made them
        summary["acting_choice"] = config.acting
    record = dataset_record(grid)
    if record is not None:  # a dataset path: which data and which network were evaluated
        summary["dataset"] = record
    if config.out:
        write_outputs(Path(config.out), summary, results)
    return summary


def mean_metrics(episodes: list[dict[str, Any]]) -> dict[str, float]:
    return {k: float(np.mean([e[k] for e in episodes])) for k in METRIC_KEYS}


def std_metrics(episodes: list[dict[str, Any]]) -> dict[str, float]:
    return {k: float(np.std([e[k] for e in episodes])) for k in METRIC_KEYS}


def summarise(grid_name: str, agents: list[str], results: list[EpisodeResult]) -> dict[str, Any]:
    per_agent = {}
    for agent in agents:
        episodes = [
            {**r.record(), **{k: r.metrics[k] for k in METRIC_KEYS}} for r in results if r.agent == agent
        ]
        for e in episodes:
            e.pop("agent")
        per_agent[agent] = {
            "episodes": episodes,
            "mean": mean_metrics(episodes),
            "std": std_metrics(episodes),
        }
    summary: dict[str, Any] = {"grid": grid_name, "results": per_agent}
    if len(agents) == 1:
        summary["agent"] = agents[0]
        summary["episodes"] = per_agent[agents[0]]["episodes"]
        summary["mean"] = per_agent[agents[0]]["mean"]
    summary["provenance"] = provenance()
    return summary


def markdown_table(summary: dict[str, Any]) -> str:
    header = (
        "| agent | episode | seed | survival / length | reward | overload % | voltage % | SafetyCost "
        "| decision ms |\n|---|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    for agent, block in summary["results"].items():
        for e in block["episodes"]:
            rows.append(
                f"| {agent} | {e['scenario']} | {e['seed']} | {e['survival_steps']} / {e['episode_length']} "
                f"| {e['reward']:.1f} | {e['overload_rate']:.2f} | {e['voltage_violation_rate']:.2f} "
                f"| {e['safety_cost']:.3f} | {e['decision_ms']:.2f} |"
            )
        m = block["mean"]
        rows.append(
            f"| **{agent}** | **mean** | | {m['survival_steps']:.1f} / {m['episode_length']:.0f} "
            f"| {m['reward']:.1f} | {m['overload_rate']:.2f} | {m['voltage_violation_rate']:.2f} "
            f"| {m['safety_cost']:.3f} | {m['decision_ms']:.2f} |"
        )
    return f"# {summary['grid']}: evaluation\n\n" + header + "\n".join(rows) + "\n"


def write_outputs(out: Path, summary: dict[str, Any], results: list[EpisodeResult]) -> None:
    atomic_write_text(out / "results.json", json.dumps(summary, indent=2))
    atomic_write_text(out / "metrics.md", markdown_table(summary))
    fields = [
        "agent",
        "scenario",
        "seed",
        "step",
        "reward",
        "max_rho",
        "cost_voltage",
        "cost_overload",
        "cost",
        "game_over",
        "decision_ms",
        "action",
        "subs",
    ]
    with atomic_path(out / "steps.csv") as tmp, tmp.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for r in results:
            for step in r.steps:
                writer.writerow({"agent": r.agent, "scenario": r.scenario, "seed": r.seed, **step})
