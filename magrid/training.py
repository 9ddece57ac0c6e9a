"""One method, one seed: the training loop, logging, checkpoints and resume.

A run folder ``runs/<method>-<grid>/seed-<n>-<time>/`` holds ``config.yaml`` (enough to rerun it),
``progress.csv``, TensorBoard events in ``tb/`` and ``checkpoints/last.pt``.

``steps`` counts grid steps (the paper's interaction steps).  The environment skips safe grid steps on
its own (see :mod:`magrid.marl.parallel_env`), so the agents act at *decision steps*, where the grid
is in danger; a transition spans the grid steps until the next decision, its reward is their
discounted sum ``sum_t gamma^t r_t`` and its discount ``gamma^k``.  One gradient update follows each
decision step.  Before ``learning_starts`` decisions every agent proposes uniformly among its legal
actions and the coordinator's rule picks; afterwards agents sample from their policies and the
coordinator follows the critic.

Checkpoints hold the learner (encoder, heads, critics, targets, optimisers, temperatures,
multiplier), the replay buffer, the RNG states and the counters, written atomically.  The environment
cannot be pickled, so a checkpoint also holds the current episode's seed and the actions executed
since its reset: on resume the episode is replayed (Grid2Op is deterministic for a seed), which puts
the run in exactly the state it was in.  Ctrl-C writes a checkpoint before leaving.
"""

from __future__ import annotations

import csv
import signal
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from magrid.algos.replay import ReplayBuffer, Transition, discounted_sum
from magrid.algos.sac import Learner, MultiAgentModel
from magrid.config import TrainConfig, validated
from magrid.errors import MagridInputError
from magrid.grid.make import resolve_grid
from magrid.io import atomic_path
from magrid.marl.parallel_env import SubstationParallelEnv
from magrid.nn.heads import ActionLayout

CHECKPOINT = "checkpoints/last.pt"


def run_dir_for(config: TrainConfig, out: str | Path) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path(out) / f"{config.method}-{config.grid}" / f"seed-{config.seed}-{stamp}"


def load_run_config(run_dir: str | Path) -> TrainConfig:
    path = Path(run_dir) / "config.yaml"
    if not path.exists():
        raise MagridInputError(f"{run_dir}: not a magrid run folder (no config.yaml)")
    return validated(TrainConfig, yaml.safe_load(path.read_text()), f"{path}")


def atomic_torch_save(obj: Any, path: Path) -> None:
    with atomic_path(path) as tmp:
        torch.save(obj, tmp)


@dataclass
class Counters:
    step: int = 0  # grid steps
    decisions: int = 0
    episodes: int = 0
    episode_return: float = 0.0
    episode_cost: float = 0.0
    episode_grid_steps: int = 0
    episode_decisions: int = 0
    episode_overload_steps: int = 0
    episode_voltage_steps: int = 0
    episode_actions: list[dict[str, int]] = field(default_factory=list)
    recent: list[dict[str, float]] = field(default_factory=list)


def build(config: TrainConfig, split: str = "train") -> tuple[SubstationParallelEnv, Learner, ActionLayout]:
    """The environment and the learner of a configuration (fresh weights)."""
    torch.manual_seed(config.seed)
    grid = resolve_grid(config.grid)
    env = SubstationParallelEnv(
        grid,
        split=split,
        backend=config.backend,
        frame_stack=config.model.frame_stack,
        skip_safe_steps=config.skip_safe_steps,
        max_steps=config.max_episode_steps,
        danger_rho=config.danger_rho,
        safety=config.safety,
        reward=config.reward,
    )
    layout = ActionLayout.from_action_sets(env.action_sets)
    model = MultiAgentModel(
        layout,
        env.action_sets.sub_ids,
        env.graphs.node_dim,
        env.graphs.edge_dim,
        env.graphs.n_sub,
        env.graphs.edge_index,
        config,
    )
    return env, Learner(model, config), layout


class Trainer:
    def __init__(self, config: TrainConfig, run_dir: str | Path, resume: bool = False) -> None:
        torch.set_num_threads(config.threads)
        self.config = config
        self.run_dir = Path(run_dir)
        self.env, self.learner, self.layout = build(config)
        g = self.env.graphs
        self.buffer = ReplayBuffer(
            config.sac.buffer_size,
            g.n_sub,
            g.node_dim,
            2 * g.n_line,
            g.edge_dim,
            self.layout.n_slots,
            self.layout.n_agents,
        )
        self.rng = np.random.default_rng(config.seed)
        self.counters = Counters()
        self.last_losses: dict[str, float] = {}
        self._last_q: np.ndarray | None = None
        self._agent_index = {s: i for i, s in enumerate(self.layout.sub_ids)}
        self.run_dir.mkdir(parents=True, exist_ok=True)
        from magrid.llm.refiner import make_refiner

        self.refiner = make_refiner(config, self.env, self.layout, self.run_dir)
        # called with (transitions done, transitions in the round) during a refinement round
        self.refine_progress: Callable[[int, int], None] | None = None
        if resume:
            self._load_checkpoint()
        else:
            (self.run_dir / "config.yaml").write_text(
                yaml.safe_dump(config.model_dump(mode="json"), sort_keys=False)
            )
            self.env.reset(seed=config.seed)
        self._writer: Any = None

    # -- acting ------------------------------------------------------------------------------------
    def _critic_scorer(self, obs: Any, proposals: list[tuple[int, int]]) -> np.ndarray:
        q = self._last_q
        return np.array([q[self.layout.joint_index(self._agent_index[s], i)] for s, i in proposals])

    def _propose(self, slot_mask: np.ndarray) -> np.ndarray:
        if self.counters.decisions < self.config.sac.learning_starts:
            self._last_q = None
            proposals = np.zeros(self.layout.n_agents, dtype=np.int64)
            for i, (start, size) in enumerate(zip(self.layout.slot_offsets, self.layout.sizes, strict=True)):
                proposals[i] = int(self.rng.choice(np.flatnonzero(slot_mask[start : start + size])))
            return proposals
        graph = self.env.graph
        proposals, self._last_q = self.learner.act(graph.x, graph.edge_attr, slot_mask, self.rng)
        return proposals

    # -- the loop ----------------------------------------------------------------------------------
    def step_once(self) -> dict[str, float] | None:
        """One decision step, its transition, and the gradient updates due; episode stats at its end."""
        c, env = self.counters, self.env
        slot_mask = env.slot_mask()
        graph = env.graph
        proposals = self._propose(slot_mask)
        learned = self._last_q is not None
        env.coordinator.scorer = self._critic_scorer if learned else None
        env.coordinator.keep_scorer = (lambda _obs: float(self._last_q[0])) if learned else None
        actions = {f"sub_{s}": int(proposals[i]) for i, s in enumerate(self.layout.sub_ids)}
        refiner = self.refiner if self.refiner is not None and self.refiner.active else None
        twin = env.fork() if refiner is not None else None  # s_t, kept if the transition turns out poor
        grid_step = env.grid_steps
        _, rewards, terms, truncs, infos = env.step(actions)
        info = next(iter(infos.values()))
        executed = info["joint_executed"]
        joint = 0
        if executed:
            sub_id, index = next(iter(executed.items()))
            joint = self.layout.joint_index(self._agent_index[sub_id], index)
        reward = discounted_sum(info["step_rewards"], self.config.sac.gamma)
        terminated = bool(next(iter(terms.values())))
        truncated = bool(next(iter(truncs.values())))
        next_graph = env.graph
        next_mask = env.slot_mask()
        grid_steps = int(info["grid_steps"])
        serial = self.buffer.added
        row = self.buffer.add(
            Transition(
                x=graph.x,
                edge_attr=graph.edge_attr,
                slot_mask=slot_mask,
                proposals=proposals,
                joint=joint,
                reward=reward,
                cost=info["cost"] / grid_steps,
                cost_sum=info["cost"],
                cost_voltage=info["cost_voltage"] / grid_steps,
                cost_overload=info["cost_overload"] / grid_steps,
                grid_steps=grid_steps,
                next_x=next_graph.x,
                next_edge_attr=next_graph.edge_attr,
                next_slot_mask=next_mask,
                terminated=terminated,
                episode=c.episodes,
                step=c.episode_decisions,
            )
        )
        if refiner is not None:
            refiner.observe(
                twin, row, serial, executed, info, terminated, env, c.episodes, c.episode_decisions, grid_step
            )
        c.episode_actions.append({f"sub_{s}": i for s, i in executed.items()})
        c.step += grid_steps
        c.decisions += 1
        c.episode_return += float(next(iter(rewards.values())))
        c.episode_cost += info["cost"]
        c.episode_grid_steps += grid_steps
        c.episode_decisions += 1
        c.episode_overload_steps += int(info["overload_steps"])
        c.episode_voltage_steps += int(info["voltage_steps"])
        if c.decisions > self.config.sac.learning_starts and len(self.buffer) >= self.config.sac.batch_size:
            for _ in range(self.config.sac.updates_per_step):
                self.last_losses = self.learner.update(
                    self.buffer.sample(self.config.sac.batch_size, self.rng)
                )
        if self.refiner is not None and c.decisions % self.config.refine.every == 0:
            self.refiner.run_round(self.buffer, progress=self.refine_progress)
        if terminated or truncated:
            stats = {
                "survival": c.episode_grid_steps,
                "return": c.episode_return,
                "ep_cost": c.episode_cost / max(c.episode_grid_steps, 1),
                "game_over": float(terminated),
                "decisions": c.episode_decisions,
                "overload_rate": 100 * c.episode_overload_steps / max(c.episode_grid_steps, 1),
                "voltage_rate": 100 * c.episode_voltage_steps / max(c.episode_grid_steps, 1),
            }
            c.recent = [*c.recent[-9:], stats]
            c.episodes += 1
            c.episode_return = c.episode_cost = 0.0
            c.episode_grid_steps = c.episode_decisions = 0
            c.episode_overload_steps = c.episode_voltage_steps = 0
            c.episode_actions = []
            env.reset()
            return stats
        return None

    def run(self, progress: Callable[[dict[str, float]], None] | None = None) -> dict[str, float]:
        cfg, c = self.config, self.counters
        from torch.utils.tensorboard import SummaryWriter

        self._writer = SummaryWriter(str(self.run_dir / "tb"), purge_step=c.step)
        csv_path = self.run_dir / "progress.csv"
        new_csv = not csv_path.exists()
        t0, s0 = time.time(), c.step
        rate = deque(maxlen=20)
        interrupted = False
        # Ctrl-C and a kill both checkpoint first.  SIGINT is set explicitly because a process started in
        # the background by a non-interactive shell inherits it ignored, and Python then never raises.
        previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
        for sig in previous:
            signal.signal(sig, signal.default_int_handler)
        try:
            with csv_path.open("a", newline="") as handle:
                writer: csv.DictWriter | None = None
                while c.step < cfg.steps:
                    before = c.step
                    episode = self.step_once()
                    if episode is not None:
                        for k, v in episode.items():
                            self._writer.add_scalar(
                                f"Metrics/Ep{k.capitalize()}" if k != "ep_cost" else "Metrics/EpCost",
                                v,
                                c.step,
                            )
                    if c.step // cfg.log_every > before // cfg.log_every or c.step >= cfg.steps:
                        rate.append((time.time(), c.step))
                        row = self._row(t0, s0)
                        if writer is None:
                            writer = csv.DictWriter(handle, fieldnames=list(row))
                            if new_csv:
                                writer.writeheader()
                        writer.writerow(row)
                        handle.flush()
                        for k, v in row.items():
                            if "/" in k:
                                self._writer.add_scalar(k, v, c.step)
                        if progress:
                            progress(row)
                    if c.step // cfg.checkpoint_every > before // cfg.checkpoint_every:
                        self.save_checkpoint()
        except KeyboardInterrupt:
            interrupted = True
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            self.save_checkpoint()
            self._writer.close()
        if interrupted:
            raise KeyboardInterrupt
        return self._row(t0, s0)

    def _row(self, t0: float, s0: int) -> dict[str, float]:
        c = self.counters
        recent = c.recent or [
            {"survival": 0, "return": 0.0, "ep_cost": 0.0, "game_over": 0.0, "decisions": 0}
        ]
        rates = [r for r in recent if "overload_rate" in r] or [{"overload_rate": 0.0, "voltage_rate": 0.0}]
        elapsed = max(time.time() - t0, 1e-9)
        row = {
            "step": c.step,
            "decisions": c.decisions,
            "episodes": c.episodes,
            "steps_per_s": (c.step - s0) / elapsed,
            "Metrics/EpSurvival": float(np.mean([r["survival"] for r in recent])),
            "Metrics/EpReturn": float(np.mean([r["return"] for r in recent])),
            "Metrics/EpCost": float(np.mean([r["ep_cost"] for r in recent])),
            "Metrics/GameOverRate": float(np.mean([r["game_over"] for r in recent])),
            "Metrics/EpOverloadRate": float(np.mean([r["overload_rate"] for r in rates])),
            "Metrics/EpVoltageRate": float(np.mean([r["voltage_rate"] for r in rates])),
            "Metrics/LagrangeMultiplier": self.learner.multiplier.value,
            "alpha/mean": float(self.learner.alpha.mean()),
        }
        keys = (
            "loss/reward_critic",
            "loss/safety_critic",
            "loss/encoder",
            "loss/actor",
            "loss/actor_safety",
            "loss/alpha",
            "q/reward",
            "q/safety",
            "entropy/mean",
        )
        row.update({k: self.last_losses.get(k, float("nan")) for k in keys})
        if self.refiner is not None:
            st = self.refiner.stats
            row.update(
                {
                    "refine/rounds": st["rounds"],
                    "refine/tries": st["tries"],
                    "refine/accepted": st["accepted"],
                    "refine/parse_rate": st["parsed"] / max(st["tries"], 1),
                    "refine/llm_seconds": self.refiner.stats_latency,
                }
            )
        return row

    # -- checkpoints -------------------------------------------------------------------------------
    def save_checkpoint(self, path: Path | None = None) -> Path:
        c = self.counters
        env = self.env
        state = {
            "learner": self.learner.state_dict(),
            "buffer": self.buffer.state_dict(),
            "rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
            "counters": {k: v for k, v in vars(c).items()},
            "env": {"base_seed": env._base_seed, "episode": env._episode, "actions": list(c.episode_actions)},
            "last_losses": self.last_losses,
            "refiner": self.refiner.state_dict() if self.refiner is not None else None,
        }
        path = path or self.run_dir / CHECKPOINT
        atomic_torch_save(state, path)
        return path

    def _load_checkpoint(self) -> None:
        path = self.run_dir / CHECKPOINT
        if not path.exists():
            raise MagridInputError(f"--resume {self.run_dir}: no checkpoint at {path}")
        state = torch.load(path, map_location="cpu", weights_only=False)
        self.learner.load_state_dict(state["learner"])
        self.buffer.load_state_dict(state["buffer"])
        self.rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        for k, v in state["counters"].items():
            setattr(self.counters, k, v)
        self.last_losses = state["last_losses"]
        if self.refiner is not None and state.get("refiner"):
            # the stored states pending refinement are not in the checkpoint (a Grid2Op environment does
            # not pickle); refinement goes on with the transitions that come after the resume
            self.refiner.load_state_dict(state["refiner"])
        # replay the current episode: same seed, same executed actions -> the same grid state
        env_state = state["env"]
        self.env._base_seed = env_state["base_seed"]
        self.env._episode = env_state["episode"] - 1
        self.env.reset()
        for actions in env_state["actions"]:
            self.env.step(actions)


def train(
    config: TrainConfig,
    out: str | Path = "runs",
    run_dir: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[dict[str, float]], None] | None = None,
) -> Path:
    """Train ``config`` (or resume ``run_dir``); returns the run folder."""
    run_dir = Path(run_dir) if run_dir else run_dir_for(config, out)
    trainer = Trainer(config, run_dir, resume=resume)
    trainer.run(progress)
    trainer.env.close()
    return run_dir
