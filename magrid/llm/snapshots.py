"""Stored low-reward transitions of a grid without a training run, for benchmarks and tests.

:func:`collect` plays a grid as an untrained agent does early in training (in danger, one random
agent proposes a random legal configuration, else the agents keep the topology), stores each poor
transition in a replay buffer with the environment twin forked before its action ran, exactly as the
trainer hands them to :class:`~magrid.llm.refiner.Refiner` (``observe``), and returns them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from magrid.algos.replay import ReplayBuffer, Transition, discounted_sum
from magrid.llm.refiner import Snapshot
from magrid.marl.parallel_env import SubstationParallelEnv
from magrid.nn.heads import ActionLayout


@dataclass
class Collected:
    env: SubstationParallelEnv
    layout: ActionLayout
    buffer: ReplayBuffer
    snapshots: list[Snapshot] = field(default_factory=list)


def collect(
    grid: str = "ieee36",
    n: int = 8,
    seed: int = 0,
    danger_rho: float = 0.85,
    r_thr: float = 0.3,
    keep: float = 0.3,
    max_decisions: int = 400,
    gamma: float = 0.99,
    split: str = "train",
    per_episode: int = 2,
) -> Collected:
    """``n`` transitions with mean reward per grid step below ``r_thr`` (fewer if ``max_decisions``
    decisions do not give them), at most ``per_episode`` from each of the episodes seeded ``seed``,
    ``seed + 1``, ... (a crisis gives several poor transitions in a row, nearly the same state)."""
    env = SubstationParallelEnv(grid, split=split, danger_rho=danger_rho)
    layout = ActionLayout.from_action_sets(env.action_sets)
    g = env.graphs
    capacity = max(32 * n, 256)  # room for the refined transitions of many refiner runs
    buffer = ReplayBuffer(
        capacity, g.n_sub, g.node_dim, 2 * g.n_line, g.edge_dim, layout.n_slots, layout.n_agents
    )
    out = Collected(env, layout, buffer)
    rng = np.random.default_rng(seed)
    episode = 0
    env.reset(seed=seed)
    decisions = 0
    while len(out.snapshots) < n and decisions < max_decisions:
        if not env.agents or sum(s.episode == episode for s in out.snapshots) >= per_episode:
            episode += 1
            env.reset(seed=seed + episode)
            continue
        twin = env.fork()
        x, edge, mask, kept = env.graph.x.copy(), env.graph.edge_attr.copy(), env.slot_mask(), env.kept_mask()
        grid_step = int(env.grid_steps)
        actions: dict[str, int] = {}
        if rng.random() >= keep:
            masks = env.action_masks()
            agent = env.agents[int(rng.integers(len(env.agents)))]
            legal = np.flatnonzero(masks[agent])
            legal = legal[legal != 0]
            if legal.size:
                actions = {agent: int(rng.choice(legal))}
        env.step(actions)
        decisions += 1
        step = env.last_step
        assert step is not None
        if not step.rewards or float(np.mean(step.rewards)) >= r_thr:
            continue
        proposals = np.zeros(layout.n_agents, dtype=np.int64)
        joint = 0
        for sub_id, index in step.executed.items():
            slot = layout.sub_ids.index(sub_id)
            proposals[slot] = index
            joint = layout.joint_index(slot, index)
        row = buffer.add(
            Transition(
                x=x,
                edge_attr=edge,
                slot_mask=mask,
                proposals=proposals,
                joint=joint,
                reward=discounted_sum(step.rewards, gamma),
                cost=step.cost_mean,
                cost_sum=step.cost,
                cost_voltage=step.cost_voltage_mean,
                cost_overload=step.cost_overload_mean,
                grid_steps=step.grid_steps,
                next_x=env.graph.x.copy(),
                next_edge_attr=env.graph.edge_attr.copy(),
                next_slot_mask=env.slot_mask(),
                terminated=step.terminated,
                episode=episode,
                step=decisions,
                kept_mask=kept,
                next_kept_mask=env.kept_mask(),
            )
        )
        out.snapshots.append(
            Snapshot.of(twin, env, step, row, len(out.snapshots), episode, decisions, grid_step)
        )
    return out
