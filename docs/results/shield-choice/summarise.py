"""Tables and a chart for docs/results/shield-choice/ (run from the repository root after choose.sh or
neurips.sh): how the shield acts, on the training episodes that choose and held out.

    python docs/results/shield-choice/summarise.py ieee36 [ieee36-ours] [ieee36-neurips]
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

X = Path("experiments/shield-choice")
OUT = Path("docs/results/shield-choice")
# per grid: the training-episode folder, the held-out folder of each setting (the default's held-out
# run of ieee36 is ../dagger-ieee36/'s shield.sh, experiments/dagger-ieee36/aggregated-shield)
GRIDS = {  # name: (training folder, held-out folder pattern, held-out folders elsewhere, shielded label)
    "ieee36": (
        "ieee36-aug45",
        "ieee36-held-{}",
        {"0.85-loading": "experiments/dagger-ieee36/aggregated-shield"},
        "safety-sac+teacher+shield16",
    ),
    "ieee36-ours": ("ours-ieee36-aug45", "ours-ieee36-held-{}", {}, "ours+teacher+shield16"),
    "ieee36-neurips": ("neurips-train63", "neurips-held-{}", {}, "safety-sac+teacher+shield16"),
}
SETTINGS = ["0.85-loading", "0.85-safety", "0.95-loading", "0.95-safety", "1.0-loading", "1.0-safety"]


def training(folder: Path) -> dict[str, dict[str, list[float]]]:
    """Per agent or setting: each run's mean survival, SafetyCost and decision ms on danger steps."""
    rows = {}
    for path in sorted(folder.iterdir()):
        if not (path / "results.json").exists() or path.name.startswith("pure-"):  # pure.sh's: not the shield
            continue
        blocks = list(json.loads((path / "results.json").read_text())["results"].values())
        name = path.name.removeprefix("shield16-")
        rows[name] = {
            k: [b["mean"][k] for b in blocks] for k in ("survival_steps", "safety_cost", "decision_ms_danger")
        }
    return rows


def held_out(folder: Path) -> dict[str, dict[str, tuple[float, float]]]:
    """Per agent: (mean, std) of survival, SafetyCost, decision ms on danger steps, shield overrides."""
    results = json.loads((folder / "results.json").read_text())
    keys = ("survival_steps", "safety_cost", "decision_ms_danger", "shield_override_rate")
    return {
        agent: {k: (r["mean"][k], r["std"][k]) for k in keys}
        for agent, r in results.items()
        if agent != "provenance"
    }


def pm(values: list[float], digits: int = 1) -> str:
    return f"{np.mean(values):.{digits}f} ± {np.std(values):.{digits}f}"


def main(grids: list[str]) -> None:
    fig, axes = plt.subplots(len(grids), 2, figsize=(11, 3.6 * len(grids)), squeeze=False)
    for row, grid in enumerate(grids):
        train_folder, held_pattern, held_default, method = GRIDS[grid]
        train = training(X / train_folder)
        print(f"### {grid}: training episodes ({train_folder}; mean ± std over the 3 runs)\n")
        print("| setting (acts from - choice) | survival | SafetyCost | decision ms, danger steps |")
        print("|---|---|---|---|")
        for name, r in train.items():
            ms = pm(r["decision_ms_danger"]) if name not in ("do-nothing",) else "-"
            print(f"| {name} | {pm(r['survival_steps'])} | {pm(r['safety_cost'], 3)} | {ms} |")
        held = {}
        for setting in SETTINGS:
            folder = Path(held_default.get(setting, X / held_pattern.format(setting)))
            if (folder / "results.json").exists():
                held[setting] = held_out(folder)
        print(f"\n### {grid}: held out (mean ± std over seeds; references over episodes)\n")
        print("| setting | survival | SafetyCost | decision ms, danger steps | shield overrode, % |")
        print("|---|---|---|---|---|")
        refs = next(iter(held.values()), {})
        for agent in ("do-nothing", "greedy"):
            if agent in refs:
                r = refs[agent]
                survival, cost, ms = (
                    r[k][0] for k in ("survival_steps", "safety_cost", "decision_ms_danger")
                )
                print(f"| {agent} | {survival:.1f} | {cost:.3f} | {ms:.1f} | |")
        for setting, res in held.items():
            r = res[method]
            cells = " | ".join(
                f"{r[k][0]:.{d}f} ± {r[k][1]:.{d}f}"
                for k, d in (
                    ("survival_steps", 1),
                    ("safety_cost", 3),
                    ("decision_ms_danger", 1),
                    ("shield_override_rate", 1),
                )
            )
            print(f"| {setting} | {cells} |")
        print()
        for col, (title, data) in enumerate(
            (
                (
                    "training episodes",
                    {
                        k: (np.mean(v["safety_cost"]), np.std(v["safety_cost"]), np.mean(v["survival_steps"]))
                        for k, v in train.items()
                    },
                ),
                (
                    "held out",
                    {
                        **{
                            a: (refs[a]["safety_cost"][0], 0.0, refs[a]["survival_steps"][0])
                            for a in ("do-nothing", "greedy")
                            if a in refs
                        },
                        **{
                            s: (*res[method]["safety_cost"], res[method]["survival_steps"][0])
                            for s, res in held.items()
                        },
                    },
                ),
            )
        ):
            ax = axes[row][col]
            names = list(data)
            colours = ["#999999" if n in ("do-nothing", "greedy") else "#3b7dd8" for n in names]
            ax.barh(names, [data[n][0] for n in names], xerr=[data[n][1] for n in names], color=colours)
            for i, n in enumerate(names):
                ax.text(data[n][0] + data[n][1], i, f"  survival {data[n][2]:.1f}", va="center", fontsize=8)
            if "greedy" in data:
                ax.axvline(data["greedy"][0], color="#d62728", ls="--", lw=1, label="greedy's SafetyCost")
                ax.legend(loc="lower right", fontsize=8)
            ax.set_xlabel("SafetyCost (lower is safer)")
            ax.set_title(f"{grid}: {title}")
            ax.set_xlim(0, max(d[0] for d in data.values()) * 1.6)
            ax.invert_yaxis()
    fig.tight_layout()
    fig.savefig(OUT / "shield-choice.png", dpi=120)
    print(f"saved {OUT / 'shield-choice.png'}")


if __name__ == "__main__":
    main(sys.argv[1:] or ["ieee36"])
