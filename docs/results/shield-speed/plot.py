"""Decision time in danger, one bench per grid and reserve setting, as fractions of the exhaustive
greedy's in the same process: ``decision-times.md`` and ``decision-times.png`` in this folder.

    python docs/results/shield-speed/plot.py      # from the repository root, after run.sh / neurips.sh
"""

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = Path(__file__).parent
ieee36, neurips = "experiments/shield-fc-ieee36", "experiments/shield-fc-ieee36-neurips"
benches = {
    "ieee36, no reserve": f"{ieee36}/bench-unsafe0/step_costs_ieee36.json",
    "ieee36, reserve 128": f"{ieee36}/bench-unsafe128/step_costs_ieee36.json",
    "ieee36, no reserve, before (0adcf34)": f"{ieee36}/bench-before-unsafe0/step_costs_ieee36.json",
    "ieee36-neurips, no reserve": f"{neurips}-unsafe0/bench/step_costs_ieee36-neurips.json",
    "ieee36-neurips, reserve 128": f"{neurips}-unsafe128/bench/step_costs_ieee36-neurips.json",
}
agents = {
    "greedy decision (in danger)": "fast greedy",
    "safety-sac+teacher/seed-0 (K=16) decision (in danger)": "shield16",
    "safety-sac+teacher+forecast/seed-0 (K=16) decision (in danger)": "shield16, +forecast run",
}
lines = [
    "| bench | exhaustive greedy ms | "
    + " | ".join(f"{a} ms (x exhaustive, x fast greedy)" for a in list(agents.values())[1:])
    + " | fast greedy ms (x exhaustive) |",
    "|---|---|---|---|---|",
]
fig, ax = plt.subplots(figsize=(8, 3.8))
width = 0.27
for row, (name, path) in enumerate(benches.items()):
    if not Path(path).exists():
        continue
    found = {r["what"]: r for r in json.loads(Path(path).read_text())["rows"]}
    exhaustive = found["greedy-exhaustive decision (in danger)"]["ms"]
    greedy = found["greedy decision (in danger)"]["ms"]
    cells = []
    for offset, (key, label) in enumerate(agents.items()):
        ms = found[key]["ms"]
        ax.barh(
            row + (offset - 1) * width,
            exhaustive / ms,
            width,
            label=label if row == 0 else None,
            color=f"C{offset}",
        )
        if label != "fast greedy":
            cells.append(f"{ms:.1f} (1/{exhaustive / ms:.1f}, {ms / greedy:.2f}x)")
    lines.append(
        f"| {name} | {exhaustive:.0f} | "
        + " | ".join(cells)
        + f" | {greedy:.1f} (1/{exhaustive / greedy:.1f}) |"
    )
ax.axvline(20, color="k", ls="--", lw=1, label="the bar: 1/20 of the exhaustive")
ax.set_yticks(range(len(benches)), list(benches))
ax.invert_yaxis()
ax.set_xlabel("exhaustive greedy's decision time / this decision time (higher: faster)")
ax.set_title("Decision time on 24 danger states, one process (2 shared cores)")
ax.legend(fontsize=8, loc="upper right")
fig.tight_layout()
fig.savefig(here / "decision-times.png", dpi=120)
(here / "decision-times.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
