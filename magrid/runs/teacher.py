"""Teacher data: the fast greedy expert plays training episodes; its decisions teach a run.

``magrid teach --env G --episodes N --out DIR`` plays N training episodes (augmentation as the run's
configuration says) in the very environment a run trains in (the same decision steps, graph state,
frame stack and masks), with the fast greedy expert (``docs/agents.md``) deciding every danger step:
its best simulated configuration when that beats keep's simulation, else keep.  Each decision step is
stored as a replay transition, ``source = expert`` (also where a ``--policy`` roll-in, below, decided
it: the expert labelled it), beside what the expert saw: keep's simulated max loading and its chosen
candidate's.

``magrid train --teacher DIR`` (the same grid: its name, or any path of the same network, which the
card's fingerprint checks) then pre-fills the replay buffer with those transitions and runs
``teacher.pretrain_updates`` gradient updates on them before the first grid step: behaviour cloning of
the shared actor head (``sac.bc_weight``: the changed agent's configuration, keep for the others) and
the critics' regression on the expert's real outcomes (a warm start).  SAC / Safety-SAC and the
refiners then run as usual; the report counts the expert's transitions apart (``source``).  With
``teacher.imitate_rho`` the actor imitates the expert's changes only where keep's simulated max loading
reaches it (:func:`imitation_targets`); the critics still learn from what ran.

On disk (``DIR``)::

    card.yaml                     the dataset card: grid, network fingerprint when a path, danger
                                  threshold, frame stack, expert settings, episodes, transitions,
                                  decisions that changed the topology, wall time, magrid version,
                                  provenance (git commit, command line, library versions)
    episodes/episode-<i>.npz      episode i's transitions: the ReplayBuffer fields (x, edge_attr,
                                  slot_mask, proposals, joint, reward, cost, cost_sum, cost_voltage,
                                  cost_overload, grid_steps, next_x, next_edge_attr, next_slot_mask,
                                  terminated) plus keep_max_rho and expert_max_rho (simulated)
                                  and keep_rho, every line's simulated loading under keep (NaN
                                  where keep's simulation ends the game; data made before
                                  this field teaches no loading forecast, the rest as before),
                                  expert_joint (the expert's choice, 0 = keep; what the actor
                                  imitates; data made before it: joint) and policy_ran (the
                                  ``--policy`` run decided this step); with ``--all-candidates``
                                  also candidate_rho (decisions, joint actions): the simulated
                                  max loading of keep (first) and of every legal joint action in
                                  the critics' order, NaN where the masks refuse it, inf where it
                                  ends the game (what a critic can learn to rank every
                                  configuration from: docs/results/loading-critic/)

Episode ``i`` is the training split's episode ``i`` of the sequence seeded by ``--seed`` (the
environment's ``reset(options={"episode": i})``), so an interrupted ``teach`` resumes at the first
missing episode, and ``--workers W`` splits the episodes between processes with the same result.

``--policy RUN`` (DAgger, Ross et al. 2011: what binbinchen's junior / senior and CurriculumAgent do
with their experts' labels): the expert still labels every decision, but the run's pure policy decides
what runs at a share ``1 - expert_share`` of them (drawn per decision from the episode's seed), so the
data holds the states the policy's own mistakes lead to, each with the expert's answer.  The policy
acts as ``magrid evaluate --shield 0`` acts it: its deterministic proposals picked by the run's gate
(``--policy-gate``, default the run's own ``eval.gate``; data made before 2026-12-25 used the reward
critic's whatever the run's) with ``--policy-gate-margin`` over keep, keeping below
``--policy-act-rho`` where one is given (a decision the expert would take there, below the threshold
the policy is evaluated at, is then keep, as safe mode leaves it).  ``joint``,
``reward`` and the next state are then what ran (the critics learn from them), ``expert_joint`` what
the expert chose (the actor imitates it) and ``policy_ran`` who decided.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import shlex
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from magrid.agents.references import make_reference_agent
from magrid.algos.replay import ReplayBuffer, Transition, discounted_sum
from magrid.algos.sac import Learner, loading_targets
from magrid.config import Gate, TrainConfig, expert_defaults, known_grids
from magrid.errors import MagridInputError
from magrid.grid.datasets import named_fingerprints, with_dataset, with_safe_mode
from magrid.grid.screening import forecast_max, result_max_rho
from magrid.io import atomic_path, atomic_write_text, stop_with_parent
from magrid.marl.parallel_env import SubstationParallelEnv, training_augment
from magrid.nn.heads import ActionLayout
from magrid.provenance import provenance
from magrid.runs.policy import gate_by, load_learner, pure_policy_proposals, require_loading
from magrid.version import __version__

CARD = "card.yaml"
EPISODES = "episodes"
FORMAT = 1
FIELDS = (
    "x",
    "edge_attr",
    "slot_mask",
    "proposals",
    "joint",
    "reward",
    "cost",
    "cost_sum",
    "cost_voltage",
    "cost_overload",
    "grid_steps",
    "next_x",
    "next_edge_attr",
    "next_slot_mask",
    "terminated",
)
# beside the transition: what the expert saw and chose, and who decided
EXPERT_FIELDS = ("keep_max_rho", "expert_max_rho", "keep_rho", "expert_joint", "policy_ran")
# with --all-candidates: every legal joint action's simulated max loading
CANDIDATE_FIELD = "candidate_rho"


def episode_path(folder: Path, index: int) -> Path:
    return folder / EPISODES / f"episode-{index:05d}.npz"


@dataclass(frozen=True)
class RollIn:
    """``--policy``: a run's pure policy decides a share ``1 - expert_share`` of the decisions."""

    run: str  # resolved: the card records one spelling of the run, so a folder resumes however it is typed
    expert_share: float = 0.5
    checkpoint: str = "last"
    # how the policy acts (magrid evaluate --shield 0): the gate that picks its proposal (cards made
    # before these fields: the reward critic's), what it must add over keep, and the max loading it
    # acts from (None: every decision)
    gate: Gate = "reward"
    gate_margin: float = 0.0
    act_rho: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "run", str(Path(self.run).expanduser().resolve()))

    def record(self) -> dict[str, Any]:
        return {
            "run": self.run,
            "expert_share": self.expert_share,
            "checkpoint": self.checkpoint,
            "gate": self.gate,
            "gate_margin": self.gate_margin,
            "act_rho": self.act_rho,
        }


def roll_in_learner(roll_in: RollIn | None, env: SubstationParallelEnv) -> Learner | None:
    if roll_in is None:
        return None
    _, learner = load_learner(roll_in.run, env.env, env.action_sets, roll_in.checkpoint, flag="--policy")
    require_loading(learner, roll_in.gate, "--policy-gate")
    return learner


def play_episode(
    config: TrainConfig,
    index: int,
    seed: int,
    env: Any = None,
    roll_in: RollIn | None = None,
    learner: Learner | None = None,
    all_candidates: bool = False,
) -> dict[str, np.ndarray]:
    """Episode ``index`` of the training sequence seeded by ``seed``, labelled by the fast expert and
    played by it (or, with ``roll_in``, by it and ``learner``, the roll-in run's policy, loaded once
    by the caller: :func:`roll_in_learner`); ``all_candidates``: every legal configuration simulated
    too at each decision (:data:`CANDIDATE_FIELD`)."""
    if roll_in is not None and learner is None:
        raise ValueError("play_episode: a roll-in plays with its run's learner (roll_in_learner)")
    env = env or SubstationParallelEnv.from_config(config)
    layout = ActionLayout.from_action_sets(env.action_sets)
    agent_of = {s: i for i, s in enumerate(layout.sub_ids)}
    expert = make_reference_agent("greedy", env.env, env.action_sets, env.danger_rho)
    who = np.random.default_rng([seed, index])  # who decides each step: the same in any worker
    env.reset(seed=seed, options={"episode": index})
    rows: dict[str, list[Any]] = {k: [] for k in (*FIELDS, *EXPERT_FIELDS)}
    if all_candidates:
        rows[CANDIDATE_FIELD] = []
    while env.agents:
        obs, graph, slot_mask = env.obs, env.graph, env.slot_mask()
        if all_candidates:  # before the expert's own search: ForecastGrids share nothing, so it is the same
            rows[CANDIDATE_FIELD].append(candidate_loadings(expert, layout, obs))
        choice, chosen_rho, keep_lines = expert.topology_choice(obs)
        proposals = np.zeros(layout.n_agents, dtype=np.int64)
        expert_joint = 0
        if choice is not None:
            sub_id, action = choice
            proposals[agent_of[sub_id]] = action
            expert_joint = layout.joint_index(agent_of[sub_id], action)
            if not slot_mask[layout.joint_slot[expert_joint - 1]]:
                expert_joint = 0  # the coordinator refuses what the masks forbid: keep is the answer
        policy_runs = roll_in is not None and float(who.random()) >= roll_in.expert_share
        gate_by(env.coordinator, layout, None)  # the expert's choice runs as it is
        if policy_runs:  # the pure policy as magrid evaluate --shield 0 runs it (None: it keeps here)
            acted = pure_policy_proposals(
                learner, layout, env, roll_in.gate, roll_in.act_rho, gate_margin=roll_in.gate_margin
            )
            proposals = np.zeros(layout.n_agents, dtype=np.int64) if acted is None else acted
        env.step({f"sub_{s}": int(proposals[i]) for i, s in enumerate(layout.sub_ids)})
        step = env.last_step
        joint = layout.joint_of(*next(iter(step.executed.items()))) if step.executed else 0  # what ran
        steps = step.grid_steps
        values = {
            "x": graph.x,
            "edge_attr": graph.edge_attr,
            "slot_mask": slot_mask,
            "proposals": proposals,
            "joint": joint,
            "reward": discounted_sum(step.rewards, config.sac.gamma),
            "cost": step.cost_mean,
            "cost_sum": step.cost,
            "cost_voltage": step.cost_voltage_mean,
            "cost_overload": step.cost_overload_mean,
            "grid_steps": steps,
            "next_x": env.graph.x,
            "next_edge_attr": env.graph.edge_attr,
            "next_slot_mask": env.slot_mask(),
            "terminated": step.terminated,
            "keep_max_rho": forecast_max(keep_lines),
            "expert_max_rho": chosen_rho,
            "keep_rho": keep_lines,
            "expert_joint": expert_joint,
            "policy_ran": policy_runs,
        }
        for key, value in values.items():
            rows[key].append(value)
    out = {k: np.asarray(v) for k, v in rows.items()}
    for key in ("x", "edge_attr", "next_x", "next_edge_attr"):
        out[key] = out[key].astype(np.float16)  # as the replay buffer stores them
    out["survival"] = np.asarray(env.grid_steps)
    return out


def candidate_loadings(expert: Any, layout: ActionLayout, obs: Any) -> np.ndarray:
    """Keep's and every legal joint action's simulated max loading, in the critics' joint order (NaN:
    refused by the masks; inf: ends the game), each on keep's forecast network."""
    forecast = expert.forecast(obs)
    loadings = np.full(layout.n_joint, np.nan, np.float32)
    loadings[0] = result_max_rho(forecast.keep)
    for sub_id, index, rho in expert.simulated(obs, expert.candidates(obs), forecast):
        loadings[layout.joint_of(sub_id, index)] = rho
    return loadings


def _save_episode(folder: Path, index: int, data: dict[str, np.ndarray]) -> None:
    with atomic_path(episode_path(folder, index)) as tmp:
        np.savez_compressed(tmp, **data)


_WORKER: dict[str, Any] = {}


def _worker_init(config: TrainConfig, roll_in: RollIn | None, parent: int, all_candidates: bool) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the pool; no traceback per worker
    stop_with_parent(parent, grace=0)  # a killed parent: leave at once (each episode is written whole)
    env = SubstationParallelEnv.from_config(config)
    learner = roll_in_learner(roll_in, env)
    _WORKER.update(env=env, config=config, roll_in=roll_in, learner=learner, all_candidates=all_candidates)


def _worker_play(job: tuple[int, int, str]) -> int:
    index, seed, folder = job
    w = _WORKER
    data = play_episode(w["config"], index, seed, w["env"], w["roll_in"], w["learner"], w["all_candidates"])
    _save_episode(Path(folder), index, data)
    return index


def teach(
    config: TrainConfig,
    out: str | Path,
    episodes: int,
    seed: int,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    roll_in: RollIn | None = None,
    all_candidates: bool = False,
) -> Path:
    """Write (or complete) a teacher dataset in ``out``; returns the folder.  Resumable.  ``roll_in``:
    a run's policy decides part of the steps; ``all_candidates``: every legal configuration's
    simulated outcome recorded too (module docstring)."""
    config = with_safe_mode(with_dataset(config))  # the card records the data, network and safe mode
    # the strict masks whatever the run's noop_configs: a row then never holds a slot the coordinator
    # maps to keep (which the learner would need told: Transition.kept_mask), so any run can use it
    config = config.model_copy(update={"noop_configs": "mask"})
    folder = Path(out)
    card_path = folder / CARD
    if card_path.exists():
        card = load_card(folder)
        mine = {
            "grid": config.grid,
            "seed": seed,
            "frame_stack": config.model.frame_stack,
            "danger_rho": config.danger_rho,
            "safe_reconnect": config.safe_reconnect,
            "max_episode_steps": config.max_episode_steps,
            "augment": _augment_record(config),
            "roll_in": None if roll_in is None else roll_in.record(),
            "all_candidates": all_candidates,
        }
        if card.get("roll_in"):  # the card counts the policy's decisions too: not a setting
            recorded = RollIn(**{k: v for k, v in card["roll_in"].items() if k != "decisions"})
            card = {**card, "roll_in": recorded.record()}  # older cards hold the run as typed: resolved
        card = {**card, "all_candidates": bool(card.get("all_candidates", False))}  # older cards: no
        other = {k: card.get(k) for k in mine if card.get(k) != mine[k]}
        network = _recorded_fingerprint(card)
        if network and config.dataset is not None and network != config.dataset.fingerprint:
            other["network"] = network  # the path now holds another network
        if other:
            raise MagridInputError(
                f"--out {folder}: holds teacher data made with other settings ({other}); give another folder"
            )
        if episodes < int(card["episodes"]):  # a card counting fewer hides its last episodes from --teacher
            raise MagridInputError(
                f"--episodes {episodes}: {folder} holds {card['episodes']} episodes already; give at least "
                f"{card['episodes']} (a resume adds episodes, never drops them)"
            )
    env = learner = None
    if roll_in is not None:  # a run that does not load: one line here, before any folder or worker
        env = SubstationParallelEnv.from_config(config)
        learner = roll_in_learner(roll_in, env)
    folder.mkdir(parents=True, exist_ok=True)
    todo = [i for i in range(episodes) if not episode_path(folder, i).exists()]
    t0 = time.perf_counter()
    done = episodes - len(todo)
    if progress:
        progress(done, episodes)
    if workers == 1 or len(todo) <= 1:
        for index in todo:
            if env is None:
                env = SubstationParallelEnv.from_config(config)
                learner = roll_in_learner(roll_in, env)
            data = play_episode(config, index, seed, env, roll_in, learner, all_candidates)
            _save_episode(folder, index, data)
            done += 1
            if progress:
                progress(done, episodes)
    else:
        ctx = mp.get_context("spawn")
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # workers start deaf to Ctrl-C: no tracebacks
        try:
            pool = ctx.Pool(
                min(workers, len(todo)),
                initializer=_worker_init,
                initargs=(config, roll_in, os.getpid(), all_candidates),
            )
        finally:
            signal.signal(signal.SIGINT, previous)
        with pool:
            for _ in pool.imap_unordered(_worker_play, [(i, seed, str(folder)) for i in todo]):
                done += 1
                if progress:
                    progress(done, episodes)
    write_card(folder, config, episodes, seed, time.perf_counter() - t0, roll_in, bool(todo), all_candidates)
    return folder


def _augment_record(config: TrainConfig) -> dict[str, Any] | None:
    """How the episodes were perturbed (None: as they are), as the card records it."""
    augment = training_augment(config)
    return augment.model_dump() if augment.enabled else None


def write_card(
    folder: Path,
    config: TrainConfig,
    episodes: int,
    seed: int,
    seconds: float,
    roll_in: RollIn | None = None,
    played: bool = True,
    all_candidates: bool = False,
) -> None:
    """The dataset card; ``played``: whether this call played episodes (a rerun that played none keeps
    the provenance of the code that did)."""
    lengths, changes, survival, policy_steps = [], [], [], []
    for index in range(episodes):
        with np.load(episode_path(folder, index)) as data:
            lengths.append(len(data["joint"]))
            changes.append(int((data["joint"] > 0).sum()))
            survival.append(int(data["survival"]))
            policy_steps.append(int(data["policy_ran"].sum()) if "policy_ran" in data.files else 0)
    previous = load_card(folder) if (folder / CARD).exists() else {}
    card = {
        "format": FORMAT,
        "grid": config.grid,
        "dataset": config.dataset.model_dump() if config.dataset else None,
        "seed": seed,
        "episodes": episodes,
        "transitions": int(sum(lengths)),
        "topology_changes": int(sum(changes)),
        "mean_survival": float(np.mean(survival)),
        "danger_rho": config.danger_rho,
        "safe_reconnect": config.safe_reconnect,
        "frame_stack": config.model.frame_stack,
        "max_episode_steps": config.max_episode_steps,
        "augment": _augment_record(config),
        "expert": {"name": "greedy", **expert_defaults().model_dump()},
        # DAgger: the run whose policy decided part of the steps (None: the expert decided every one)
        "roll_in": None if roll_in is None else {**roll_in.record(), "decisions": int(sum(policy_steps))},
        # every legal configuration's simulated max loading at each decision (candidate_rho)
        "all_candidates": all_candidates,
        "wall_seconds": round(float(previous.get("wall_seconds", 0.0)) + seconds, 1),
        "magrid": __version__,
        # the code that played the episodes: the same command on other code may give other data
        "provenance": provenance() if played or "provenance" not in previous else previous["provenance"],
    }
    atomic_write_text(folder / CARD, yaml.safe_dump(card, sort_keys=False))


def load_card(folder: str | Path) -> dict[str, Any]:
    path = Path(folder) / CARD
    try:
        card = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise MagridInputError(
            f"--teacher {folder}: no teacher data ({CARD} missing; make it with magrid teach)"
        ) from None
    except NotADirectoryError:
        raise MagridInputError(
            f"--teacher {folder}: a file, not a teacher data folder (one made by magrid teach --out)"
        ) from None
    except yaml.YAMLError:
        raise MagridInputError(f"--teacher {folder}: {CARD} is corrupt (rerun magrid teach)") from None
    if not isinstance(card, dict) or card.get("format") != FORMAT:
        raise MagridInputError(f"--teacher {folder}: {CARD} is not a magrid teacher card (format {FORMAT})")
    card.setdefault("safe_reconnect", True)  # a card from before the option: its safe mode reconnected
    return card


def _recorded_fingerprint(card: dict[str, Any]) -> str | None:
    """The network fingerprint a card records (None: a named grid's card, or one made before cards
    recorded the network)."""
    return (card.get("dataset") or {}).get("fingerprint")


def same_network(card: dict[str, Any], config: TrainConfig) -> bool:
    """Whether teacher data fits the run's grid: the same name or path, or else the same network by
    fingerprint (its transitions index the same action sets): another copy of the data, or a path and
    the named grid whose network it has.  Two different named grids never match."""
    named = known_grids()
    recorded = _recorded_fingerprint(card)
    if card["grid"] == config.grid and (config.grid in named or recorded is None):
        return True  # the same named grid, or a path whose card predates the network's record
    if card["grid"] in named and config.grid in named:
        return False
    taught = recorded or named_fingerprints().get(card["grid"])
    if taught is None:  # a path's card made before cards recorded the network
        return False
    run = with_dataset(config).dataset
    return taught == (run.fingerprint if run is not None else named_fingerprints().get(config.grid))


def check_teacher(folder: str | Path, config: TrainConfig) -> dict[str, Any]:
    """The card of teacher data that fits ``config``'s grid and model, else a one-line input error."""
    card = load_card(folder)
    network = same_network(card, config)
    recorded = _recorded_fingerprint(card)
    if not network and card["grid"] == config.grid and recorded:  # the path now holds another network
        now = with_dataset(config).dataset
        raise MagridInputError(
            f"--teacher {folder}: made for the network {recorded} at {card['grid']}, which now holds "
            f"{now.fingerprint if now is not None else 'another'}; make teacher data for it (magrid teach)"
        )
    if not network or card["frame_stack"] != config.model.frame_stack:
        unrecorded = not network and card["grid"] not in known_grids() and not card.get("dataset")
        raise MagridInputError(
            f"--teacher {folder}: made for {card['grid']} with frame stack {card['frame_stack']}, "
            f"not {config.grid} with {config.model.frame_stack}"
            + (_record_hint(folder, card) if unrecorded else "")
        )
    played = card["safe_reconnect"]
    wanted = with_safe_mode(config).safe_reconnect
    if played != wanted:  # its decisions were made in grids that another safe mode leads elsewhere
        mode = {True: "reconnecting lines", False: "leaving cut lines out"}
        raise MagridInputError(
            f"--teacher {folder}: played with safe mode {mode[played]}, this run's {mode[bool(wanted)]} "
            f"(its safe_reconnect, else its grid's); make teacher data for it (magrid teach) or train with "
            f"--set safe_reconnect={str(played).lower()}"
        )
    return card


def _record_hint(folder: str | Path, card: dict[str, Any]) -> str:
    """How to add the network's record to a card made before cards held it: ``magrid teach`` on the
    same folder with the card's own settings (any other setting is refused, fewer episodes too), which
    plays nothing new and rewrites the card."""
    command = (
        f"magrid teach --env {shlex.quote(str(card['grid']))} --episodes {card['episodes']} "
        f"--seed {card['seed']} --out {shlex.quote(str(folder))}"
    )
    for flag, key in (("--danger-rho", "danger_rho"), ("--max-episode-steps", "max_episode_steps")):
        if card.get(key) is not None:
            command += f" {flag} {card[key]}"
    if card.get("frame_stack", 1) != 1:
        command += f" --set model.frame_stack={card['frame_stack']}"
    extra = " and its augmentation or policy roll-in" if card.get("augment") or card.get("roll_in") else ""
    return f" (its card predates the network's record: {command}{extra} adds it)"


def imitation_targets(keep_max_rho: np.ndarray | float, imitate_rho: float | None) -> np.ndarray:
    """What expert rows teach the actor (``Transition.imitation``): -1, the expert's own action; 0,
    keep, where keep's simulated max loading stays under ``imitate_rho`` (None: -1 everywhere).

    The greedy expert changes the topology wherever a change lowers the simulated max loading, at
    most danger steps; an imitator that gets half of those changes wrong ends episodes that doing
    nothing survives.  Imitating the changes only where doing nothing would overload (or end the
    game) teaches the shield's rule instead: act when keep is unsafe.
    """
    keep = np.atleast_1d(np.asarray(keep_max_rho, dtype=np.float64))
    if imitate_rho is None:
        return np.full(keep.shape, -1, np.int64)
    return np.where(keep < imitate_rho, 0, -1).astype(np.int64)


def read_episode(
    folder: str | Path, index: int, keys: tuple[str, ...], optional: tuple[str, ...] = ()
) -> dict[str, np.ndarray]:
    """Episode ``index`` of a teacher folder: the arrays ``keys``, and those of ``optional`` it holds
    (data made before a field has none); a one-line input error where it cannot be read."""
    try:
        with np.load(episode_path(Path(folder), index)) as data:
            return {k: data[k] for k in (*keys, *(k for k in optional if k in data.files))}
    except (OSError, KeyError, ValueError, EOFError) as error:
        raise MagridInputError(
            f"--teacher {folder}: episode {index} unreadable ({type(error).__name__}); rerun magrid teach"
        ) from None


def load_into_buffer(
    folder: str | Path, buffer: ReplayBuffer, config: TrainConfig, first_episode: int = 0
) -> tuple[int, int]:
    """Append a teacher dataset's transitions (``source = expert``) to ``buffer``; returns how many
    transitions and how many episodes it held (the next folder's ``first_episode`` offset).

    Its episode ``i`` is stored as episode ``-1 - (first_episode + i)``: negative, never a training
    episode, and apart from the episodes of the folders pooled before it (``first_episode``)."""
    folder = Path(folder)
    card = check_teacher(folder, config)
    added = 0
    for index in range(int(card["episodes"])):
        arrays = read_episode(folder, index, (*FIELDS, "keep_max_rho"), optional=("keep_rho", "expert_joint"))
        keep_rho, keep_lines = arrays["keep_max_rho"], arrays.get("keep_rho")
        # what the expert chose; data made before the roll-in: what ran, which the expert chose
        expert_joint = arrays.get("expert_joint", arrays["joint"])
        if (
            arrays["x"].shape[1:] != buffer.data["x"].shape[1:]
            or arrays["slot_mask"].shape[1] != buffer.data["slot_mask"].shape[1]
        ):
            raise MagridInputError(f"--teacher {folder}: its states do not fit this run's grid and model")
        imitation = imitation_targets(keep_rho, config.teacher.imitate_rho)
        imitation = np.where(imitation < 0, expert_joint, imitation)  # the expert's choice, not what ran
        for row in range(len(arrays["joint"])):
            buffer.add(
                Transition(
                    **{k: arrays[k][row] for k in FIELDS},
                    source="expert",
                    episode=-1 - (first_episode + index),  # not a training episode: never re-simulated
                    step=row,
                    imitation=int(imitation[row]),
                    keep_rho=None if keep_lines is None else keep_lines[row],
                )
            )
            added += 1
    return added, int(card["episodes"])


@dataclass(frozen=True)
class CandidateStates:
    """Teacher states with every legal joint action's simulated outcome (``--all-candidates``): what
    the loading critic learns from (``sac.loading_critic``), held beside the replay buffer."""

    x: np.ndarray  # (D, n_nodes, node_dim)
    edge_attr: np.ndarray  # (D, n_edges, edge_dim)
    target: np.ndarray  # (D, n_joint): loading_targets of candidate_rho

    def __len__(self) -> int:
        return len(self.x)


def load_candidates(folders: list[str], config: TrainConfig, n_joint: int) -> CandidateStates:
    """The decision states of teacher folders made with ``magrid teach --all-candidates``, with the
    loading critic's targets; a one-line input error for a folder made without it."""
    xs, edges, targets = [], [], []
    for folder in folders:
        card = check_teacher(folder, config)
        if not card.get("all_candidates"):
            raise MagridInputError(
                f"--teacher {folder}: made without --all-candidates, so it holds no candidate_rho, which "
                "sac.loading_critic learns from (make it with magrid teach --all-candidates)"
            )
        for index in range(int(card["episodes"])):
            arrays = read_episode(folder, index, ("x", "edge_attr", CANDIDATE_FIELD))
            x, edge_attr, rho = arrays["x"], arrays["edge_attr"], arrays[CANDIDATE_FIELD]
            if rho.shape[1:] != (n_joint,):
                raise MagridInputError(
                    f"--teacher {folder}: its candidates do not fit this run's action sets"
                )
            xs.append(x.astype(np.float32))
            edges.append(edge_attr.astype(np.float32))
            targets.append(loading_targets(rho))
    return CandidateStates(np.concatenate(xs), np.concatenate(edges), np.concatenate(targets))


def card_line(folder: str | Path) -> str:
    card = load_card(folder)
    return json.dumps({k: card[k] for k in ("grid", "episodes", "transitions", "topology_changes")})
