"""The training-series choice tables of choose-shield.sh, choose-margin.sh and choose-reconnect.sh.

    python docs/results/unseen-idf2023/summarise_choice.py \
        experiments/unseen/choose-pure/{do-nothing,greedy} experiments/unseen/choose-shield \
        [--png docs/results/unseen-idf2023/choose-shield.png] > docs/results/unseen-idf2023/choose-shield.md

Each argument is one `magrid evaluate` folder (with its `results.json`) or a folder of them; a row
gives each agent's mean over the episodes and the mean over the agents (a method's runs).  The chosen
setting per method and shield K (pure: 0) is the longest mean survival, then the lowest SafetyCost
(the rule of docs/results/shield-choice/).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

METRICS = ("survival_steps", "safety_cost", "voltage_violation_rate", "decision_ms_danger")


def rows(folders: list[Path]) -> list[dict]:
    """One row per evaluation; ``method`` is the runs' method folder (``.../runs/<method>/seed-N``)."""
    out = []
    for folder in folders:
        found = (
            [folder / "results.json"]
            if (folder / "results.json").is_file()
            else sorted(folder.glob("*/results.json"))
        )
        for path in found:
            data = json.loads(path.read_text())
            runs = data["results"]
            means = {m: [float(r["mean"].get(m, np.nan)) for r in runs.values()] for m in METRICS}
            agent = Path(next(iter(runs)))
            method = agent.parent.name if agent.parent.name else str(agent)
            shield = (data.get("policy") or {}).get("shield") or 0
            out.append(
                {
                    "setting": path.parent.name,
                    "method": method,
                    "shield": shield,
                    "split": data.get("split"),
                    **means,
                }
            )
    return out


def plot(table: list[dict], path: Path) -> None:
    """Mean survival per setting (bars, std over the runs), the references as vertical lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    learned = [r for r in table if len(r["survival_steps"]) > 1]
    references = [r for r in table if len(r["survival_steps"]) == 1]
    fig, ax = plt.subplots(figsize=(8, 0.35 * len(learned) + 1.5))
    means = [float(np.mean(r["survival_steps"])) for r in learned]
    stds = [float(np.std(r["survival_steps"])) for r in learned]
    colours = ["tab:blue" if r["shield"] else "tab:orange" for r in learned]
    ax.barh(range(len(learned)), means, xerr=stds, color=colours)
    ax.set_yticks(range(len(learned)), [r["setting"] for r in learned], fontsize=7)
    ax.invert_yaxis()
    for ref, style in zip(references, ("--", ":", "-."), strict=False):
        ax.axvline(ref["survival_steps"][0], color="black", linestyle=style, label=ref["setting"])
    ax.set_xlabel("mean survival on the training series (orange: pure, blue: shielded)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(folders: list[str]) -> None:
    png = None
    if "--png" in folders:
        at = folders.index("--png")
        png, folders = Path(folders[at + 1]), folders[:at] + folders[at + 2 :]
    table = rows([Path(f) for f in folders])
    if any(row["split"] != "train" for row in table):
        raise SystemExit(
            "summarise_choice.py: every evaluation must be of the training split (--set split=train)"
        )
    print("# Chosen on the training series only (`--set split=train`)\n")
    print("Per run: the mean over its episodes; `mean`: over the runs.\n")
    print(
        "| setting | survival of 575 per run | mean ± std | SafetyCost per run | mean "
        "| voltage % | decision ms, danger steps |"
    )
    print("|---|---|---|---|---|---|---|")
    for row in table:
        s, c = np.asarray(row["survival_steps"]), np.asarray(row["safety_cost"])
        print(
            f"| {row['setting']} | {' / '.join(f'{v:.1f}' for v in s)} | {s.mean():.1f} ± {s.std():.1f} "
            f"| {' / '.join(f'{v:.3f}' for v in c)} | {c.mean():.3f} "
            f"| {np.mean(row['voltage_violation_rate']):.1f} "
            f"| {np.nanmean(row['decision_ms_danger']):.1f} |"
        )
    print()
    for method, shield in sorted({(r["method"], r["shield"]) for r in table if len(r["survival_steps"]) > 1}):
        mine = [r for r in table if (r["method"], r["shield"]) == (method, shield)]
        best = max(
            mine,
            key=lambda r: (round(float(np.mean(r["survival_steps"])), 1), -float(np.mean(r["safety_cost"]))),
        )
        print(
            f"- {method}, K = {shield}: chosen `{best['setting']}` (the longest mean survival, "
            "then the lowest SafetyCost)"
        )
    if png is not None:
        plot(table, png)


if __name__ == "__main__":
    main(sys.argv[1:])
