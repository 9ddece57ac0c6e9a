"""The tables of README.md from closed.py's JSON: each margin over the three critics (mean +- pop. std
of the per-critic means), SafetyCost, and episode by episode against doing nothing and reconnect.

    python docs/results/loading-critic/summarise.py experiments/loading-critic/choice-train.json \\
        experiments/loading-critic/held-out.json [--reconnect experiments/loading-critic/never-eval.json]
"""

from __future__ import annotations

import argparse
import json
import re
from collections import defaultdict
from pathlib import Path

import numpy as np


def table(path: str, reconnect: list[int] | None) -> None:
    results = json.loads(Path(path).read_text())["results"]
    base = results["do-nothing"]["survival"]
    reconnect = results.get("reconnect", {}).get("survival", reconnect)
    lengths = results["do-nothing"]["episode_length"]
    lost = [i for i, (s, n) in enumerate(zip(base, lengths, strict=True)) if s < n]
    rows: dict[str, list[dict]] = defaultdict(list)
    for name, r in results.items():
        margin = re.search(r"margin (\S+)", name)
        rows[f"critic, margin {margin.group(1)}" if margin else name].append(r)
    print(f"\n{path}: {len(base)} episodes; doing nothing loses {len(lost)}")
    head = "| agent | survival (per critic) | SafetyCost | longer than doing nothing where it fails |"
    if reconnect:
        head += " longer / shorter than reconnect |"
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    for name, group in rows.items():
        means = [r["mean"] for r in group]
        per = ", ".join(f"{m:.1f}" for m in means) if len(group) > 1 else ""
        spread = f"{np.mean(means):.1f} ± {np.std(means):.1f} ({per})" if per else f"{means[0]:.1f}"
        longer = sum(r["survival"][i] > base[i] for r in group for i in lost)
        cell = f"{longer} of {len(lost) * len(group)}"
        line = f"| {name} | {spread} | {np.mean([r['safety_cost'] for r in group]):.3f} | {cell} |"
        if reconnect:
            more = sum(a > b for r in group for a, b in zip(r["survival"], reconnect, strict=True))
            less = sum(a < b for r in group for a, b in zip(r["survival"], reconnect, strict=True))
            line += f" {more} / {less} of {len(reconnect) * len(group)} |"
        print(line)


def plot(paths: list[str], out: str) -> None:
    """One panel per results file: each agent's mean survival, the critics' per-critic means as dots."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(paths), figsize=(5.5 * len(paths), 3.8), squeeze=False)
    for ax, path in zip(axes[0], paths, strict=True):
        data = json.loads(Path(path).read_text())
        groups: dict[str, list[float]] = defaultdict(list)
        for name, r in data["results"].items():
            margin = re.search(r"margin (\S+)", name)
            groups[f"critic {margin.group(1)}" if margin else name].append(r["mean"])
        names = list(groups)
        colours = ["#2a5a9a" if n.startswith("critic") else "#888" for n in names]
        ax.bar(names, [np.mean(groups[n]) for n in names], color=colours)
        for i, n in enumerate(names):
            if len(groups[n]) > 1:
                ax.plot([i] * len(groups[n]), groups[n], "k.", ms=5)
        critics = Path(data["args"]["model"][0]).stem.rsplit("-seed", 1)[0]  # which data taught them
        ax.set_title(f"{critics} critics, {data['args']['split']} ({data['args']['episodes']} episodes)")
        ax.set_ylabel("mean survival (steps)")
        ax.tick_params(axis="x", rotation=35, labelsize=8)
    fig.suptitle("loading critic as the pure policy, by margin (dots: the three critics)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"saved {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+")
    parser.add_argument("--reconnect", nargs="*", default=[], help="never-*.json, in the order of results")
    parser.add_argument("--plot", help="a PNG: each results file's survival per agent")
    args = parser.parse_args()
    if args.plot:
        plot(args.results, args.plot)
    for i, path in enumerate(args.results):
        reconnect = None
        if i < len(args.reconnect):
            reconnect = json.loads(Path(args.reconnect[i]).read_text())["results"]["reconnect"]["survival"]
        table(path, reconnect)


if __name__ == "__main__":
    main()
