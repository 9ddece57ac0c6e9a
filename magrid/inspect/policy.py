"""Per-substation policy inspection of a trained run (``magrid inspect-policy``).

Plays evaluation episodes with the run's agents and records, at every decision (the grid in danger),
what each substation agent proposed, with what probability, what the coordinator ran, and the critic's
values.  It reports, per agent: how often it proposed a change and how often that change ran, its
action distribution and mean entropy, the critic's reward and safety values of its preferred
configurations (described in words); a PNG heat map of activity over the grid; and, for one chosen
decision state, every agent's proposal beside the coordinator's choice and, for a run trained with the
loading forecast (``sac.forecast``), the lines it expects most loaded if nothing is done.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from magrid.errors import MagridInputError
from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import episode_plan, reset_episode
from magrid.grid.render import draw_grid, save_figure
from magrid.runs.policy import PolicyAgent, load_learner
from magrid.runs.rundir import RunDir

FORECAST_LINES = 5  # lines shown of a state's forecast


@dataclass
class DecisionRecord:
    step: int
    max_rho: float
    proposals: dict[int, int]
    probabilities: dict[int, float]
    entropies: dict[int, float]
    values: dict[int, float]  # sub -> Q_r of its proposal
    safety_values: dict[int, float]
    executed: dict[int, int]
    # the forecast under keep: (line, forecast rho, rho now) of the most loaded lines (None: no forecast)
    keep_forecast: list[tuple[int, float, float]] | None = None


@dataclass
class Inspection:
    run: str
    grid: str
    decisions: list[DecisionRecord] = field(default_factory=list)


def _entropy(log_p: np.ndarray) -> float:
    p = np.exp(log_p[np.isfinite(log_p)])
    return float(-(p * np.log(np.maximum(p, 1e-12))).sum())


def collect(
    run_dir: str | Path,
    episodes: int = 1,
    seed: int = 0,
    max_steps: int | None = None,
    checkpoint: str = "last",
    progress: Any = None,
) -> tuple[Inspection, Any]:
    """Play ``episodes`` evaluation episodes with the run and record every decision.

    ``progress(episode, episodes, step, decisions)`` is called every 100 grid steps and at each
    episode's end: a long episode on a large grid takes minutes.
    """
    config = RunDir(run_dir).config()
    grid = resolve_grid(config.grid)
    runner = EpisodeRunner(grid)
    env = runner.env
    _, learner = load_learner(run_dir, env, checkpoint=checkpoint)
    agent = PolicyAgent(env, config, learner)
    layout = agent.layout
    inspection = Inspection(str(run_dir), grid.name)
    for number, (spec, episode_seed) in enumerate(episode_plan(grid, env, episodes, seed)):
        obs = reset_episode(env, spec, episode_seed, max_steps)
        done, step = False, 0
        while not done:
            if progress is not None and step % 100 == 0 and step:
                progress(number + 1, episodes, step, len(inspection.decisions))
            action = agent.act(obs, 0.0, False)
            if agent.last_proposals and agent.last_evaluation is not None:
                log_pi, q, qc = agent.last_evaluation  # what the decision read: nothing evaluated again
                record = DecisionRecord(
                    step, float(obs.rho.max()), dict(agent.last_proposals), {}, {}, {}, {}, {}
                )
                for i, (s, start, size) in enumerate(
                    zip(layout.sub_ids, layout.slot_offsets, layout.sizes, strict=True)
                ):
                    k = agent.last_proposals[s]
                    record.probabilities[s] = float(np.exp(log_pi[start + k]))
                    record.entropies[s] = _entropy(log_pi[start : start + size])
                    j = layout.joint_index(i, k)
                    record.values[s] = float(q[j])
                    record.safety_values[s] = float(qc[j])
                loading = learner.forecast_encoded(agent.last_encoded)
                if loading is not None:
                    record.keep_forecast = [
                        (int(line), float(loading[line]), float(obs.rho[line]))
                        for line in np.argsort(-loading)[:FORECAST_LINES]
                    ]
                _, subs_changed = action.get_topological_impact()
                for s in np.flatnonzero(subs_changed):
                    if int(s) in agent.last_proposals:
                        record.executed[int(s)] = agent.last_proposals[int(s)]
                inspection.decisions.append(record)
            obs, _, done, _ = env.step(action)
            step += 1
        if progress is not None:
            progress(number + 1, episodes, step, len(inspection.decisions))
    return inspection, agent


def summarise(inspection: Inspection, agent: PolicyAgent, top: int = 3) -> list[dict[str, Any]]:
    """Per-substation statistics over the recorded decisions."""
    rows = []
    n = max(len(inspection.decisions), 1)
    for s in agent.layout.sub_ids:
        proposals = Counter(d.proposals[s] for d in inspection.decisions)
        changes = sum(c for k, c in proposals.items() if k != 0)
        ran = sum(1 for d in inspection.decisions if s in d.executed)
        preferred = [k for k, _ in proposals.most_common() if k != 0][:top]
        values = {
            k: float(np.mean([d.values[s] for d in inspection.decisions if d.proposals[s] == k]))
            for k in preferred
        }
        safety = {
            k: float(np.mean([d.safety_values[s] for d in inspection.decisions if d.proposals[s] == k]))
            for k in preferred
        }
        rows.append(
            {
                "sub": s,
                "proposed_change": changes,
                "ran": ran,
                "decisions": len(inspection.decisions),
                "proposal_rate": changes / n,
                "mean_entropy": float(np.mean([d.entropies[s] for d in inspection.decisions]))
                if inspection.decisions
                else 0.0,
                "distribution": {str(k): c / n for k, c in sorted(proposals.items())},
                "preferred": [
                    {
                        "action": k,
                        "description": agent.action_sets.describe(s, k),
                        "share": proposals[k] / n,
                        "q_reward": values[k],
                        "q_safety": safety[k],
                    }
                    for k in preferred
                ],
            }
        )
    return rows


def write_report(
    inspection: Inspection, agent: PolicyAgent, out: Path, sub: int | None = None, state: int | None = None
) -> dict[str, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    rows = summarise(inspection, agent)
    runs = np.zeros(agent.action_sets.env_cls.n_sub)
    proposes = np.zeros_like(runs)
    for r in rows:
        runs[r["sub"]] = r["ran"]
        proposes[r["sub"]] = r["proposal_rate"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    cls, layout = agent.action_sets.env_cls, agent.grid_layout
    draw_grid(
        cls, layout, axes[0], proposes, node_label="share of decisions proposing a change", cmap="viridis"
    )
    axes[0].set_title("proposals per substation agent")
    draw_grid(cls, layout, axes[1], runs, node_label="changes executed", cmap="magma")
    axes[1].set_title("changes the coordinator ran")
    fig.suptitle(f"{inspection.grid}: {len(inspection.decisions)} decisions of {Path(inspection.run).name}")
    save_figure(fig, out / "activity.png")
    report: dict[str, Any] = {
        "run": inspection.run,
        "grid": inspection.grid,
        "decisions": len(inspection.decisions),
        "agents": rows,
    }
    if sub is not None:
        if sub not in agent.layout.sub_ids:
            raise MagridInputError(
                f"--sub {sub}: no agent there; valid: {', '.join(map(str, agent.layout.sub_ids))}"
            )
        row = next(r for r in rows if r["sub"] == sub)
        fig, ax = plt.subplots(figsize=(8, 3.5))
        keys = sorted(row["distribution"], key=int)
        ax.bar(keys, [row["distribution"][k] for k in keys])
        ax.set_xlabel("action index (0 = keep)")
        ax.set_ylabel("share of decisions")
        ax.set_title(f"sub {sub}: action distribution")
        save_figure(fig, out / f"sub_{sub}.png")
        report["sub"] = row
    if state is not None:
        if not inspection.decisions:
            raise MagridInputError(
                f"--state {state}: the episodes played had no decision in danger (play more of them: "
                "--episodes, --max-steps)"
            )
        if not 0 <= state < len(inspection.decisions):
            raise MagridInputError(
                f"--state {state}: out of range; valid: 0..{len(inspection.decisions) - 1}"
            )
        d = inspection.decisions[state]
        report["state"] = {
            "step": d.step,
            "max_rho": d.max_rho,
            "executed": {str(k): v for k, v in d.executed.items()},
            "proposals": [
                {
                    "sub": s,
                    "action": k,
                    "description": agent.action_sets.describe(s, k),
                    "probability": d.probabilities[s],
                    "q_reward": d.values[s],
                    "q_safety": d.safety_values[s],
                    "ran": s in d.executed,
                }
                for s, k in d.proposals.items()
            ],
        }
        if d.keep_forecast is not None:
            names = agent.action_sets.env_cls.name_line
            report["state"]["keep_forecast"] = [
                {"line": line, "name": str(names[line]), "rho_forecast": rho, "rho_now": now}
                for line, rho, now in d.keep_forecast
            ]
    (out / "policy.json").write_text(json.dumps(report, indent=2))
    return report
