"""Training throughput on this machine: environment steps/s and gradient updates/s, per preset.

    python scripts/bench_train.py [--envs ieee36,ieee118] [--presets cpu,paper] [--decisions 60]
        [--updates 30] [--device cpu|cuda] [--out runs/bench]

For each grid and preset it builds the real trainer, plays ``--decisions`` decision steps with random
proposals (timing the environment: grid steps/s and decision steps/s, safe steps skipped as in
training), then times ``--updates`` gradient updates at batch 32 and the policy's decision (one
forward pass, also as a ratio to the grid2op do-nothing step measured in the same run).  From these
it estimates the wall time of a 10,000-grid-step run: the environment's share plus one update and one
decision per decision step.  Prints a table, and saves
``train_throughput.json`` and ``train_throughput.png``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from magrid.config import train_config
from magrid.errors import run_script
from magrid.runs.trainer import Trainer


def measure(grid: str, preset: str, decisions: int, updates: int, device: str) -> dict[str, float]:
    config = train_config(grid=grid, method="safety-sac", steps=10_000, seed=0, preset=preset, device=device)
    config = config.model_copy(update={"sac": config.sac.model_copy(update={"learning_starts": 10**9})})
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(config, Path(tmp) / "run")
        t0 = time.perf_counter()
        for _ in range(decisions):
            trainer.step_once()
        env_seconds = time.perf_counter() - t0
        grid_steps = trainer.counters.step
        batch_rng = np.random.default_rng(0)
        trainer.learner.update(trainer.buffer.sample(config.sac.batch_size, batch_rng))  # warm-up
        t0 = time.perf_counter()
        for _ in range(updates):
            trainer.learner.update(trainer.buffer.sample(config.sac.batch_size, batch_rng))
        update_seconds = (time.perf_counter() - t0) / updates
        env = trainer.env.env
        env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(100):
            _, _, done, _ = env.step(env.action_space({}))
            if done:
                env.reset(seed=1)
        do_nothing_step = (time.perf_counter() - t0) / 100
        trainer.env.reset(seed=0)
        graph = trainer.env.graph
        mask = trainer.env.slot_mask()
        t0 = time.perf_counter()
        for _ in range(20):
            trainer.learner.act(graph.x, graph.edge_attr, mask, batch_rng)
        act_seconds = (time.perf_counter() - t0) / 20
        trainer.env.close()
    decisions_per_grid_step = decisions / max(grid_steps, 1)
    per_10k = 10_000 * (
        env_seconds / max(grid_steps, 1) + decisions_per_grid_step * (update_seconds + act_seconds)
    )
    return {
        "grid": grid,
        "preset": preset,
        "device": device,
        "grid_steps_per_s": grid_steps / env_seconds,
        "decisions_per_s": decisions / env_seconds,
        "decision_share": decisions_per_grid_step,
        "updates_per_s": 1.0 / update_seconds,
        "policy_decision_ms": 1000 * act_seconds,
        "policy_decision_over_do_nothing_step": act_seconds / do_nothing_step,
        "estimated_minutes_per_10k_steps": per_10k / 60.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="ieee36,ieee118")
    parser.add_argument("--presets", default="cpu,paper")
    parser.add_argument("--decisions", type=int, default=60)
    parser.add_argument("--updates", type=int, default=30)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--out", default="runs/bench")
    args = parser.parse_args()
    rows = [
        measure(g, p, args.decisions, args.updates, args.device)
        for g in args.envs.split(",")
        for p in args.presets.split(",")
    ]
    print(
        f"{'grid':8s} {'preset':8s} {'grid st/s':>10s} {'decisions/s':>12s} {'share':>6s} {'updates/s':>10s} "
        f"{'act ms':>8s} {'min / 10k steps':>16s}"
    )
    for r in rows:
        print(
            f"{r['grid']:8s} {r['preset']:8s} {r['grid_steps_per_s']:10.0f} {r['decisions_per_s']:12.1f} "
            f"{r['decision_share']:6.2f} {r['updates_per_s']:10.2f} {r['policy_decision_ms']:8.1f} "
            f"{r['policy_decision_over_do_nothing_step']:9.1f} "
            f"{r['estimated_minutes_per_10k_steps']:16.1f}"
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "train_throughput.json").write_text(json.dumps(rows, indent=2))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    labels = [f"{r['grid']}\n{r['preset']}" for r in rows]
    ax.bar(labels, [r["estimated_minutes_per_10k_steps"] for r in rows], color="#3a7")
    for target, style in ((15, "--"), (60, ":")):
        ax.axhline(target, color="k", ls=style, lw=0.8)
    ax.set_ylabel("minutes per 10,000 grid steps")
    ax.set_title(f"training throughput on {args.device} (targets: 15 min cpu, 60 min paper)")
    fig.tight_layout()
    fig.savefig(out / "train_throughput.png", dpi=120)
    print(f"saved {out / 'train_throughput.png'}")


if __name__ == "__main__":
    run_script(main)
