"""Training curves of run folders (or their progress.csv files), one line per run.

    python scripts/plot_progress.py runs/sac-ieee36/seed-0-* runs/safety-sac-ieee36/seed-0-* --out curves.png

Plots, against grid steps: mean survival of the last 10 training episodes, their mean cost, the game-
over rate and the Lagrange multiplier.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from magrid.errors import run_script


def read(path: Path) -> dict[str, list[float]]:
    path = path / "progress.csv" if path.is_dir() else path
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    return {k: [float(r[k]) if r[k] not in ("", "nan") else float("nan") for r in rows] for k in rows[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--out", default="runs/progress.png")
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [
        ("Metrics/EpSurvival", "survival (grid steps)"),
        ("Metrics/EpCost", "mean cost C"),
        ("Metrics/GameOverRate", "game-over rate"),
        ("Metrics/LagrangeMultiplier", "lambda_c"),
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.2))
    for run in args.runs:
        data = read(Path(run))
        label = (
            Path(run).stem if Path(run).suffix == ".csv" else f"{Path(run).parent.name}/{Path(run).name[:6]}"
        )
        for ax, (key, title) in zip(axes, panels, strict=True):
            ax.plot(data["step"], data[key], label=label, lw=1)
            ax.set_title(title)
            ax.set_xlabel("grid step")
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"saved {args.out}")


if __name__ == "__main__":
    run_script(main)
