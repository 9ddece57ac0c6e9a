"""The choice and the tables of docs/results/shield-ieee118/ (run from the repository root; choose.sh
calls both):

    python docs/results/shield-ieee118/summarise.py choose experiments/shield-ieee118/train18
        # one line per method: METHOD GATE ACT COST, what the training episodes choose
    python docs/results/shield-ieee118/summarise.py tables experiments/shield-ieee118/train18 \
        > docs/results/shield-ieee118/tables-summary.md   # and shield-ieee118.png
    python docs/results/shield-ieee118/summarise.py same-learners
        # exit 0 where every seed's ours+teacher learner equals safety-sac+teacher's, tensor for tensor

The rule is choose.sh's: the longest mean survival over the 3 runs, then the lower SafetyCost.
"""

import functools
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

E = Path("experiments/shield-ieee118")
OUT = Path("docs/results/shield-ieee118")
METHODS = {"safety": "safety-sac+teacher", "ours": "ours+teacher"}
GATES = ("actor", "reward")
SHIELDS = tuple((act, cost) for act in ("0.99", "1.0") for cost in ("paper", "metric", "paper-then-metric"))
KEYS = ("survival_steps", "safety_cost", "overload_rate", "voltage_violation_rate", "decision_ms_danger")
DIGITS = (1, 3, 2, 2, 1)
HEADER = (
    "| {} | survival of 288 | SafetyCost | overload % | voltage % | decision ms, danger steps |\n"
    "|---|---|---|---|---|---|"
)


@functools.cache
def same_learners() -> bool:
    """Whether each seed's ours+teacher learner (last.pt) equals safety-sac+teacher's: then the refiner
    changed nothing and ours acts exactly as safety-sac does."""
    import torch

    def equal(a, b) -> bool:
        if isinstance(a, dict):
            return isinstance(b, dict) and a.keys() == b.keys() and all(equal(a[k], b[k]) for k in a)
        if isinstance(a, list | tuple):
            return type(a) is type(b) and len(a) == len(b) and all(map(equal, a, b))
        if torch.is_tensor(a):
            return torch.is_tensor(b) and torch.equal(a, b)
        return bool(a == b)

    for seed in range(3):
        learners = [
            torch.load(E / f"compare/runs/{m}/seed-{seed}/checkpoints/last.pt", weights_only=False)["learner"]
            for m in METHODS.values()
        ]
        if not equal(*learners):
            return False
    return True


def evaluated() -> dict[str, str]:
    """The methods choose.sh evaluated: safety alone where ours' learners are the same."""
    return {"safety": METHODS["safety"]} if same_learners() else METHODS


def per_run(folder: Path) -> dict[str, list[float]]:
    """A training-episode evaluation: each run's (or the reference's) mean of every key."""
    blocks = json.loads((folder / "results.json").read_text())["results"].values()
    return {k: [b["mean"][k] for b in blocks] for k in KEYS}


def rank_key(runs: dict[str, list[float]]) -> tuple[float, float]:
    return float(np.mean(runs["survival_steps"])), -float(np.mean(runs["safety_cost"]))


def choices(train: Path) -> dict[str, tuple[str, tuple[str, str]]]:
    """Per method: the pure gate and the shield's (act, cost) the training episodes choose."""
    chosen = {}
    for method in evaluated():
        gate = max(GATES, key=lambda g: rank_key(per_run(train / f"{method}-pure-{g}")))
        shield = max(SHIELDS, key=lambda s: rank_key(per_run(train / f"{method}-shield16-{s[0]}-{s[1]}")))
        chosen[method] = (gate, shield)
    return chosen


def held_out(method: str, setting: str) -> tuple[dict, dict]:
    """The held-out compare of one setting: the agent's result and the references'."""
    if setting in ("pure-actor", "shield16-0.99-paper"):
        folder = E / "compare"  # train.sh's compare
    else:
        folder = E / f"held-{method}-{setting}"
    results = json.loads((folder / "results.json").read_text())
    agent = METHODS[method] + ("+shield16" if setting.startswith("shield16") else "")
    return results[agent], {a: results[a] for a in ("do-nothing", "greedy")}


def cells(means: dict[str, float], stds: dict[str, float] | None) -> str:
    if stds is None:
        return " | ".join(f"{means[k]:.{d}f}" for k, d in zip(KEYS, DIGITS, strict=True))
    return " | ".join(f"{means[k]:.{d}f} ± {stds[k]:.{d}f}" for k, d in zip(KEYS, DIGITS, strict=True))


def longer_where_nothing_fails(agent: dict, do_nothing: dict, length: int = 288) -> str:
    """Of the held-out (seed, episode) pairs doing nothing loses, how many the agent survives longer."""
    nothing = [e["survival_steps"] for e in do_nothing["episodes"]]
    steps = [e["survival_steps"] for e in agent["episodes"]]
    lost = [(s, nothing[i % len(nothing)]) for i, s in enumerate(steps) if nothing[i % len(nothing)] < length]
    longer = sum(s > n for s, n in lost)
    return f"{longer} of {len(lost)} ({100 * longer / max(len(lost), 1):.0f} %)"


def tables(train: Path) -> None:
    chosen = choices(train)
    refs = {a: per_run(train / a) for a in ("do-nothing", "greedy")}
    gaps: dict[str, list[tuple[str, float, float, float]]] = {}
    if len(evaluated()) == 1:
        print("ours+teacher's learners equal safety-sac+teacher's on every seed (its refiner accepted no")
        print("answer), so ours acts exactly as safety-sac: its rows are safety-sac's.\n")
    for method, name in evaluated().items():
        gate, shield = chosen[method]
        settings = [f"pure-{g}" for g in GATES] + [f"shield16-{a}-{c}" for a, c in SHIELDS]
        print(f"### {name}: training episodes ({train.name}; mean ± std over the 3 runs)\n")
        print(HEADER.format("setting"))
        for a, r in refs.items():
            print(f"| {a} | {cells({k: v[0] for k, v in r.items()}, None)} |")
        training = {setting: per_run(train / f"{method}-{setting}") for setting in settings}
        for setting, r in training.items():
            means = {k: float(np.mean(v)) for k, v in r.items()}
            stds = {k: float(np.std(v)) for k, v in r.items()}
            print(f"| {setting} | {cells(means, stds)} |")
        picked = (f"pure-{gate}", f"shield16-{shield[0]}-{shield[1]}")
        print(f"\nchosen on the training episodes: {picked[0]}, {picked[1]}\n")
        print(f"### {name}: held out (9 episodes; mean ± std over seeds, references over episodes)\n")
        print(HEADER.format("setting"))
        rows = [(setting, *held_out(method, setting)) for setting in settings]
        for a in ("do-nothing", "greedy"):
            print(f"| {a} | {cells(rows[0][2][a]['mean'], None)} |")
        for setting, agent, _ref in rows:
            mark = " (chosen)" if setting in picked else ""
            print(f"| {setting}{mark} | {cells(agent['mean'], agent['std'])} |")
        print(
            "\nsurvival held out, per seed, and where doing nothing fails (the greedy expert's for scale)\n"
        )
        print("| setting | per seed | where doing nothing fails: longer |\n|---|---|---|")
        greedy, nothing = rows[0][2]["greedy"], rows[0][2]["do-nothing"]
        print(f"| greedy | | {longer_where_nothing_fails(greedy, nothing)} |")
        for setting, agent, _ref in rows:
            per_seed = ", ".join(f"{s['survival_steps']:.1f}" for s in agent["per_seed"])
            print(f"| {setting} | {per_seed} | {longer_where_nothing_fails(agent, nothing)} |")
        print()
        gaps[name] = [
            (
                setting,
                float(np.mean(training[setting]["survival_steps"])) - refs["greedy"]["survival_steps"][0],
                agent["mean"]["survival_steps"] - ref["greedy"]["mean"]["survival_steps"],
                agent["mean"]["safety_cost"] - ref["greedy"]["mean"]["safety_cost"],
            )
            for setting, agent, ref in rows
        ]
    for bench in sorted(OUT.glob("bench-*.txt")):
        print(f"### {bench.name}: decision on danger states, one process\n")
        print("```\n" + bench.read_text().strip() + "\n```\n")
    titles = (
        "survival - greedy's, training episodes",
        "survival - greedy's, held out",
        "SafetyCost - greedy's, held out (below 0: safer)",
    )
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
    for panel, (ax, title) in enumerate(zip(axes, titles, strict=True)):
        for offset, (name, rows) in zip((-0.2, 0.2), gaps.items(), strict=False):
            x = np.arange(len(rows))
            ax.bar(x + offset, [r[1 + panel] for r in rows], 0.38, label=name)
            ax.set_xticks(x, [r[0] for r in rows], rotation=35, ha="right", fontsize=7)
        ax.axhline(0.0, color="black", lw=0.8)
        ax.set_title(title, fontsize=9)
    axes[2].legend(fontsize=8)
    fig.suptitle("ieee118: how the +teacher runs act, gaps to the greedy expert", fontsize=10)
    fig.tight_layout()
    fig.savefig(OUT / "shield-ieee118.png", dpi=120)
    print(f"saved {OUT / 'shield-ieee118.png'}", file=sys.stderr)


def main() -> None:
    mode = sys.argv[1]
    if mode == "same-learners":
        sys.exit(0 if same_learners() else 1)
    train = Path(sys.argv[2])
    if mode == "choose":
        for method, (gate, (act, cost)) in choices(train).items():
            print(method, gate, act, cost)
    else:
        tables(train)


if __name__ == "__main__":
    main()
