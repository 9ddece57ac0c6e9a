"""Set magrid's compare results beside the paper's Tables 2-5, with the episode lengths.

    python scripts/paper_tables.py --ieee36 docs/results/compare-ieee36 \
        --ieee118 docs/results/compare-ieee118 --out docs/results/paper_tables.md

Reads each folder's ``results.json`` (written by ``magrid compare``).  The paper's reward is the raw
sum of its own reward over an episode and its episodes are longer (36-bus: 864 steps stated, yet 1028
survival steps reported; 118-bus: 2,016 steps, where the shipped 118-bus data holds one 288-step
day), so only survival as a share of the episode and the three safety rates compare; the reward column
is magrid's normalised reward, shown for completeness.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from magrid.errors import run_script
from magrid.experiments.report import _pm  # the tables' own "mean ± std" cell

# Tables 2-5 of the paper: (survival steps, reward, overload %, voltage %, SafetyCost) per method.
PAPER = {
    "ieee36": {
        "title": "36-bus, Tables 2-3",
        "length": 864,
        "reward_unit": "x1e4",
        "rows": {
            "pgrl": (513.7, 1.570, 0.451, 3.986, 0.522),
            "sac": (518.3, 1.643, 2.486, 7.073, 2.578),
            "ace": (618.9, 1.914, 1.379, 2.463, 1.400),
            "ace-safety": (683.9, 2.162, 1.496, 3.666, 1.713),
            "ours": (1028.0, 3.088, 0.817, 1.441, 0.880),
        },
    },
    "ieee118": {
        "title": "118-bus, Tables 4-5",
        "length": 2016,
        "reward_unit": "x1e5",
        "rows": {
            "pgrl": (69.1, 0.8197, 0.942, 4.982, 1.024),
            "sac": (91.9, 1.1018, 1.033, 4.341, 1.364),
            "ace": (189.9, 2.2428, 0.845, 6.788, 0.964),
            "ace-safety": (271.1, 3.1684, 0.486, 3.108, 0.748),
            "ours": (357.4, 4.2898, 0.418, 1.731, 0.549),
        },
    },
}
NAMES = {"pgrl": "PGRL", "sac": "SAC", "ace": "ACE", "ace-safety": "ACE with Safety-SAC", "ours": "Ours"}


def grid_tables(grid: str, folder: Path) -> str:
    paper = PAPER[grid]
    res = json.loads((folder / "results.json").read_text())
    length = next(iter(res.values()))["mean"]["episode_length"]
    lines = [
        f"## {grid} (paper: {paper['title']})",
        "",
        f"Episode length: paper {paper['length']} steps; magrid {length:.0f} steps "
        f"({folder.name}; trained methods mean ± std over seeds, references over episodes).",
        "",
        "| method | survival, paper (of "
        f"{paper['length']}) | survival, magrid (of {length:.0f}) | share of episode, paper / magrid "
        f"| reward, paper ({paper['reward_unit']}, raw sum) | reward, magrid (normalised) |",
        "|---|---|---|---|---|---|",
    ]
    for label in ("do-nothing", "greedy"):
        if label in res:
            e = res[label]
            share = 100 * e["mean"]["survival_steps"] / length
            lines.append(
                f"| {label} | - | {_pm(e, 'survival_steps')} | - / {share:.0f} % | - | {_pm(e, 'reward')} |"
            )
    for label, (surv, reward, *_rest) in paper["rows"].items():
        e = res.get(label)
        ours = _pm(e, "survival_steps") if e else "not run"
        share = f"{100 * e['mean']['survival_steps'] / length:.0f} %" if e else "-"
        lines.append(
            f"| {NAMES[label]} | {surv:g} | {ours} | {100 * surv / paper['length']:.0f} % / {share} "
            f"| {reward:g} | {_pm(e, 'reward') if e else '-'} |"
        )
    lines += [
        "",
        "| method | overload %, paper / magrid | voltage %, paper / magrid | SafetyCost, paper / magrid |",
        "|---|---|---|---|",
    ]
    for label in ("do-nothing", "greedy"):
        if label in res:
            e = res[label]
            lines.append(
                f"| {label} | - / {_pm(e, 'overload_rate', '{:.2f}')} "
                f"| - / {_pm(e, 'voltage_violation_rate', '{:.2f}')} "
                f"| - / {_pm(e, 'safety_cost', '{:.3f}')} |"
            )
    for label, (_s, _r, overload, voltage, cost) in paper["rows"].items():
        e = res.get(label)
        cells = (
            [
                _pm(e, "overload_rate", "{:.2f}"),
                _pm(e, "voltage_violation_rate", "{:.2f}"),
                _pm(e, "safety_cost", "{:.3f}"),
            ]
            if e
            else ["not run"] * 3
        )
        lines.append(
            f"| {NAMES[label]} | {overload:g} / {cells[0]} | {voltage:g} / {cells[1]} "
            f"| {cost:g} / {cells[2]} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ieee36", type=Path, help="compare folder of the 36-bus grid")
    parser.add_argument("--ieee118", type=Path, help="compare folder of the 118-bus grid")
    parser.add_argument("--out", type=Path, default=Path("docs/results/paper_tables.md"))
    args = parser.parse_args()
    parts = [
        "# magrid beside the paper's Tables 2-5",
        "",
        "Written by `scripts/paper_tables.py`.  The paper's reward is a raw sum over longer episodes and "
        "magrid's is normalised per step: compare survival as a share of the episode and the safety rates.",
    ]
    for grid in ("ieee36", "ieee118"):
        folder = getattr(args, grid)
        if folder is not None:
            parts += ["", grid_tables(grid, folder)]
    text = "\n".join(parts) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    print(f"written: {args.out}")


if __name__ == "__main__":
    run_script(main)
