"""Tables, curves and the report of an experiment folder (see :mod:`magrid.experiments.runner`).

* :func:`write_tables`: the paper's two tables (reward and survival; overload %, voltage %,
  SafetyCost) as markdown, mean +- std over seeds for trained methods (over episodes for the
  references, which have no training seed), with the episode length; ``curves.png``: training
  survival, overload rate and voltage-violation rate against grid step, one line per method (mean
  over seeds).
* :func:`write_ablation`: reward and survival against the ablated value, with error bars.
* :func:`write_report`: one self-contained markdown report with PNGs beside it: configuration,
  tables, curves, ablations, LLM statistics, per-substation activity maps, daily (and weekly, where
  the episodes are long enough) analysis against do-nothing, and a few refinement examples.
"""

from __future__ import annotations

import csv
import json
import re
import shutil
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from magrid.config import SHIELD_OPTIONS
from magrid.experiments.choose import RULES
from magrid.experiments.spec import (
    ablation_label,
    choice_folder,
    eval_folder,
    format_value,
    load_spec,
    results,
    run_folders,
    spec_file,
    steps_files,
    trained_labels,
)
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env
from magrid.grid.render import draw_grid, save_figure
from magrid.inspect.refinements import load_records, summary
from magrid.inspect.refinements import write_report as refinement_report
from magrid.io import atomic_write_text
from magrid.llm.audit import rows_markdown
from magrid.provenance import provenance
from magrid.runs.rundir import RunDir

STEPS_PER_DAY = 288  # 5-minute steps
STEPS_PER_WEEK = 7 * STEPS_PER_DAY


def _pm(entry: dict[str, Any], key: str, fmt: str = "{:.1f}") -> str:
    return f"{fmt.format(entry['mean'][key])} ± {fmt.format(entry['std'][key])}"


def _labels(spec: Any) -> list[str]:
    """An experiment's labels in reading order: references then methods, or the values in spec order."""
    if spec.kind == "compare":
        return [*spec.references, *(e for m in spec.methods for e in spec.eval_labels(m))]
    return [ablation_label(spec.methods[0], spec.param, v) for v in spec.values]


def _order(spec: Any, res: dict[str, Any]) -> list[str]:
    return [label for label in _labels(spec) if label in res]


def _gates(spec: Any, folder: Path) -> list[str]:
    """The gates the trained rows acted with: ``--gate``'s, else each run's own (its ``eval.gate``,
    which a variant or ``--set eval.gate=...`` may have set; reward where the run records none)."""
    if spec.gate is not None:
        return [spec.gate]
    labels = spec.methods if spec.kind == "compare" else _labels(spec)
    configs = [RunDir(run).raw_config() for label in labels for run in run_folders(folder, label)]
    return sorted({(c.get("eval") or {}).get("gate") or "reward" for c in configs})


def _runs(spec: Any, folder: Path) -> str:
    """'3 seeds x 10000 grid steps (mean ± std over seeds)': with one seed the spread is over episodes."""
    seeds = f"{spec.seeds} seed{'s' if spec.seeds > 1 else ''}"
    over = "seeds" if spec.seeds > 1 else "episodes"
    checkpoint = "" if spec.checkpoint == "last" else ", each evaluated with its best.pt"
    shield = [f"{name} {getattr(spec, name)}" for name in SHIELD_OPTIONS if getattr(spec, name) is not None]
    shielded = f", shielded with {', '.join(shield)}" if shield else ""
    acting = f", acting from max rho {spec.act_rho}" if spec.act_rho is not None else ""
    if spec.act_forecast is not None:
        acting += f", runs with a forecast acting where keep's forecast max rho reaches {spec.act_forecast}"
    gates = _gates(spec, folder)
    if len(gates) > 1:
        acting += f", proposals picked by each run's own gate ({', '.join(gates)})"
    elif gates and gates[0] != "reward":
        acting += f", proposals picked by the {gates[0]} gate"
    if spec.safe_reconnect is not None:  # None: each run as it trained (its safe_reconnect)
        acting += (
            ", reconnecting lines out of danger" if spec.safe_reconnect else ", no reconnection out of danger"
        )
    if spec.gate_margin:
        acting += f", a proposal running only where the gate values it more than {spec.gate_margin} over keep"
    return f"{seeds} x {spec.steps} grid steps{checkpoint}{acting}{shielded} (mean ± std over {over})"


def tables_markdown(folder: Path) -> str:
    spec, res = load_spec(folder), results(folder)
    length = next(iter(res.values()))["mean"]["episode_length"] if res else 0
    head = (
        f"{spec.grid}: {spec.episodes} held-out episodes of {length:.0f} steps per run; trained methods "
        f"{_runs(spec, folder)}, references mean ± std over episodes."
    )
    t1 = [f"| method | survival (steps of {length:.0f}) | reward |", "|---|---|---|"]
    t2 = ["| method | overload rate % | voltage violation rate % | SafetyCost |", "|---|---|---|---|"]
    t3 = [
        "| method | shield K | shield overrode the policy, % of its danger decisions "
        "| danger steps per episode | decision ms on danger steps |",
        "|---|---|---|---|---|",
    ]
    for label in _order(spec, res):
        e = res[label]
        t1.append(f"| {label} | {_pm(e, 'survival_steps')} | {_pm(e, 'reward')} |")
        t2.append(
            f"| {label} | {_pm(e, 'overload_rate', '{:.2f}')} | {_pm(e, 'voltage_violation_rate', '{:.2f}')} "
            f"| {_pm(e, 'safety_cost', '{:.3f}')} |"
        )
        if "decision_ms_danger" in e["mean"]:  # results written before these metrics have none
            t3.append(
                f"| {label} | {e['mean']['shield_k']:.0f} | {_pm(e, 'shield_override_rate')} "
                f"| {_pm(e, 'danger_steps')} | {_pm(e, 'decision_ms_danger')} |"
            )
    decisions = (
        [
            "Decisions (danger: max rho at or above the grid's danger threshold; machine-dependent times)",
            "",
            *t3,
            "",
        ]
        if len(t3) > 2
        else []
    )
    head += _chosen_caption(spec, folder)
    return "\n".join(
        [head, "", "Reward and survival (paper Tables 2 and 4)", "", *t1, "",
         "Safety (paper Tables 3 and 5)", "", *t2, "", *decisions, *where_doing_nothing_fails(spec, res)]
    )  # fmt: skip


def _chosen_caption(spec: Any, folder: Path) -> str:
    """What each ``<label>+chosen`` row plays: the acting options its runs' training episodes chose
    (``choose/<label>/choice.md`` has every candidate)."""
    if not spec.choose:
        return ""
    tried = "; ".join(f"{k} in {', '.join(map(str, v))}" for k, v in spec.choose.items())
    picked = []
    for label in spec.methods:
        path = choice_folder(folder, label) / "choice.yaml"
        if path.is_file():
            choice = yaml.safe_load(path.read_text())
            picked.append(f"{label} {choice['chosen_label']}")
    augmented = ", perturbed as in training" if spec.choose_augment and spec.choose_augment.enabled else ""
    screened = f" (of {spec.choose_screen} where doing nothing survives least)" if spec.choose_screen else ""
    return (
        f"  `+chosen`: acting options chosen per method on {spec.choose_episodes} training episodes{screened}"
        f"{augmented} among every combination of {tried} ({RULES[spec.choose_rule]}; "
        f"choose/<method>/choice.md){': ' + ', '.join(picked) if picked else ''}."
    )


def where_doing_nothing_fails(spec: Any, res: dict[str, Any]) -> list[str]:
    """A table of the episodes doing nothing loses: each method's survival on them and the share of
    them it survives longer than doing nothing (every seed's run plays the same episodes).  Mean
    survival can hide a method that loses good episodes and saves bad ones; this cannot."""
    baseline = res.get("do-nothing")
    if baseline is None:
        return []
    lost = {
        (e["scenario"], e["seed"]): e["survival_steps"]
        for e in baseline["episodes"]
        if e["survival_steps"] < e["episode_length"]
    }
    if not lost:
        return []
    rows = ["| method | survival on them | survives longer than doing nothing |", "|---|---|---|"]
    for label in _order(spec, res):
        if label == "do-nothing":
            continue
        on_lost = [e for e in res[label]["episodes"] if (e["scenario"], e["seed"]) in lost]
        if not on_lost:
            continue
        longer = sum(e["survival_steps"] > lost[(e["scenario"], e["seed"])] for e in on_lost)
        survival = np.mean([e["survival_steps"] for e in on_lost])
        rows.append(
            f"| {label} | {survival:.1f} | {longer} of {len(on_lost)} ({100 * longer / len(on_lost):.0f} %) |"
        )
    doing_nothing = np.mean(list(lost.values()))
    return [
        f"Where doing nothing fails ({len(lost)} of its {len(baseline['episodes'])} episodes, where it "
        f"survives {doing_nothing:.1f} steps on average)",
        "",
        *rows,
        "",
    ]


def read_progress(run_dir: Path) -> dict[str, np.ndarray]:
    path = RunDir(run_dir).progress_file
    if not path.exists():
        return {}
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    out: dict[str, np.ndarray] = {}
    for key in rows[0] if rows else []:
        try:
            out[key] = np.array([float(r[key]) if r[key] not in ("", None) else np.nan for r in rows])
        except ValueError:
            continue
    return out


CURVES = (
    ("Metrics/EpSurvival", "training-episode survival (grid steps)"),
    ("Metrics/EpOverloadRate", "overload rate %"),
    ("Metrics/EpVoltageRate", "voltage-violation rate %"),
)


def plot_curves(folder: Path, labels: list[str], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CURVES), figsize=(5 * len(CURVES), 3.6))
    for label in labels:
        runs = run_folders(folder, label)
        logs = [p for p in (read_progress(r) for r in runs) if p and "step" in p]
        if not logs:
            continue
        grid = np.linspace(0, min(p["step"].max() for p in logs), 60)
        for ax, (key, title) in zip(axes, CURVES, strict=True):
            curves = [np.interp(grid, p["step"], p[key]) for p in logs if key in p]
            if not curves:
                continue
            mean = np.mean(curves, axis=0)
            ax.plot(grid, mean, label=label)
            if len(curves) > 1:
                std = np.std(curves, axis=0)
                ax.fill_between(grid, mean - std, mean + std, alpha=0.15)
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("grid step")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_tables(folder: str | Path) -> Path:
    folder = Path(folder)
    spec = load_spec(folder)
    atomic_write_text(folder / "tables.md", tables_markdown(folder))
    # provenance last: readers that take the first entry as a label (scripts/paper_tables.py) still do
    summary = {**results(folder), "provenance": provenance()}
    atomic_write_text(folder / "results.json", json.dumps(summary, indent=2))
    plot_curves(folder, spec.methods, folder / "curves.png")
    return folder / "tables.md"


def write_ablation(folder: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    spec, res = load_spec(folder), results(folder)
    method = spec.methods[0]
    rows = [(v, res.get(label)) for v, label in zip(spec.values, _labels(spec), strict=True)]
    rows = [(v, e) for v, e in rows if e]
    lines = [
        f"Ablation of {spec.param} for {method} on {spec.grid}: "
        f"{_runs(spec, folder)}, {spec.episodes} held-out episodes",
        "",
        f"| {spec.param} | survival | reward | overload % | voltage % | SafetyCost |",
        "|---|---|---|---|---|---|",
    ]
    for v, e in rows:
        lines.append(
            f"| {format_value(v)} | {_pm(e, 'survival_steps')} | {_pm(e, 'reward')} "
            f"| {_pm(e, 'overload_rate', '{:.2f}')} "
            f"| {_pm(e, 'voltage_violation_rate', '{:.2f}')} | {_pm(e, 'safety_cost', '{:.3f}')} |"
        )
    path = folder / f"ablation_{spec.param}.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, key, title in zip(
        axes, ("reward", "survival_steps"), ("reward", "survival (steps)"), strict=True
    ):
        xs = [v for v, _ in rows]
        ax.errorbar(xs, [e["mean"][key] for _, e in rows], yerr=[e["std"][key] for _, e in rows], marker="o")
        if xs and min(xs) > 0 and max(xs) / min(xs) >= 8:  # f = 50 ... 800: even spacing on a log axis
            ax.set_xscale("log")
            ax.set_xticks(xs, [format_value(v) for v in xs])
            ax.minorticks_off()
        ax.set_xlabel(spec.param)
        ax.set_title(title, fontsize=9)
    fig.suptitle(f"{method} on {spec.grid}: ablation of {spec.param}", fontsize=10)
    fig.tight_layout()
    fig.savefig(folder / f"ablation_{spec.param}.png", dpi=120)
    plt.close(fig)
    return path


# -- the report ------------------------------------------------------------------------------------
def llm_statistics(folder: Path, labels: list[str]) -> list[str]:
    lines = [
        "| method | transitions | tries | LLM calls (cached answers) | parse rate | maps to agents "
        "| accepted (of tries) | latency per call |",
        "|---|---|---|---|---|---|---|---|",
    ]
    proposers: list[tuple[str, list[str]]] = []
    for label in labels:
        records: list[dict[str, Any]] = []
        for run in run_folders(folder, label):
            if RunDir(run).refinements_file.exists():
                records += load_records(run)
        if not records:
            continue
        s = summary(records)
        latency = f"{s['mean_latency_s']:.2f} s" if s["llm_calls"] else "-"  # every answer was cached
        lines.append(
            f"| {label} | {s['transitions']} | {s['tries']} | {s['llm_calls']} ({s['cached']}) "
            f"| {100 * s['parse_rate']:.0f} % "
            f"| {100 * s['mapped'] / s['tries']:.0f} % | {100 * s['accepted'] / s['tries']:.0f} % "
            f"| {latency} |"
        )
        proposers.append((label, rows_markdown(s["proposers"])))
    if len(lines) == 2:
        return ["(no method of this experiment refines transitions)"]
    for label, table in proposers:  # the run's own proposer, and its shadows on the same transitions
        lines += ["", f"Proposers of {label} (refine.shadow tries the same transitions, never appended):", ""]
        lines += table
    return lines


def read_steps(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def period_analysis(folder: Path, labels: list[str], period: int, name: str) -> list[str]:
    """Per day (or week) of the episodes: steps survived, overload %, voltage %, per label."""
    lines = [f"| {name} | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    table: dict[int, dict[str, str]] = {}
    for label in labels:
        per: dict[int, list[tuple[int, int, int]]] = {}
        episodes_seen: set[tuple[str, str, str]] = set()
        for path in steps_files(folder, label):
            for row in read_steps(path):
                episodes_seen.add((str(path), row["scenario"], row["seed"]))
                over = row["cost_overload"] not in ("", "0.0") and float(row["cost_overload"]) > 0
                volt = row["cost_voltage"] not in ("", "0.0") and float(row["cost_voltage"]) > 0
                per.setdefault((int(row["step"]) - 1) // period, []).append((1, int(over), int(volt)))
        episodes = max(len(episodes_seen), 1)
        for index, rows in per.items():
            arr = np.array(rows)
            table.setdefault(index, {})[label] = (
                f"{arr[:, 0].sum() / episodes:.0f} st, "
                f"{100 * arr[:, 1].mean():.1f} / {100 * arr[:, 2].mean():.1f} %"
            )
    for index in sorted(table):
        lines.append(
            f"| {index + 1} | " + " | ".join(table[index].get(label, "-") for label in labels) + " |"
        )
    return lines


def activity_counts(folder: Path, label: str) -> Counter[int]:
    """Executed topology changes per substation in a label's evaluation episodes."""
    counts: Counter[int] = Counter()
    for steps in steps_files(folder, label):
        for row in read_steps(steps):
            counts.update({int(s) for s in re.findall(r"sub(\d+)", row.get("subs", "") or "")})
    return counts


def activity_map(folder: Path, label: str, path: Path, high: float | None = None) -> Path | None:
    """Executed topology changes per substation in a label's evaluation episodes, on the grid.

    ``high``: the top of the colour scale, shared by every map of a report so that they compare.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    counts = activity_counts(folder, label)
    if not counts:
        return None
    env = make_env(resolve_grid(load_spec(folder).grid))
    values = np.array([counts.get(s, 0) for s in range(type(env).n_sub)], dtype=float)
    fig, ax = plt.subplots(figsize=(6, 4.6))
    draw_grid(
        type(env),
        env.grid_layout,
        ax,
        values,
        node_label="topology changes executed",
        cmap="magma",
        value_range=(0.0, high if high is not None else float(values.max())),
    )
    ax.set_title(f"{label}: where the agents act (evaluation)", fontsize=9)
    env.close()
    return save_figure(fig, path)


def write_report(folder: str | Path) -> Path:
    """``report/report.md`` with its PNGs, self-contained (copy the folder anywhere)."""
    folder = Path(folder)
    spec = load_spec(folder)
    out = folder / "report"
    shutil.rmtree(out, ignore_errors=True)  # all of it is generated: no pictures left from an older report
    out.mkdir()
    lines = [f"# magrid experiment: {folder.name}", "", "## Configuration", "", "```yaml"]
    lines += [spec_file(folder).read_text().rstrip(), "```", ""]
    if spec.kind == "compare":
        write_tables(folder)
        shutil.copy(folder / "curves.png", out / "curves.png")
        lines += [
            "## Results",
            "",
            (folder / "tables.md").read_text(),
            "## Training curves",
            "",
            "![curves](curves.png)",
            "",
        ]
    for ablation in sorted(folder.glob("ablation_*.md")):
        shutil.copy(ablation.with_suffix(".png"), out / ablation.with_suffix(".png").name)
        lines += [
            f"## {ablation.stem.replace('_', ' ')}",
            "",
            ablation.read_text(),
            "",
            f"![]({ablation.stem}.png)",
            "",
        ]
    labels = _labels(spec)
    trained = trained_labels(folder, labels)
    lines += ["## LLM refinement", "", *llm_statistics(folder, trained), ""]
    evaluated = [label for label in labels if eval_folder(folder, label).exists()]
    lines += [
        "## Daily analysis", "",
        "Per day of the evaluation episodes (day 1 = the episode's first 288 steps): "
        "steps survived per episode, "
        "overload % / voltage %.", "",
        *period_analysis(folder, evaluated, STEPS_PER_DAY, "day"), "",
    ]  # fmt: skip
    longest = max((int(r["step"]) for lab in evaluated for p in steps_files(folder, lab)
                   for r in read_steps(p)), default=0)  # fmt: skip
    if longest > STEPS_PER_WEEK:
        lines += ["## Weekly analysis", "", *period_analysis(folder, evaluated, STEPS_PER_WEEK, "week"), ""]
    else:
        lines += [
            f"(Episodes of {longest} steps hold no full week: no weekly analysis; a full dataset path has.)",
            "",
        ]
    lines += ["## Where the agents act", ""]
    acting = [lab for lab in evaluated if lab in trained or lab not in ("do-nothing", "reconnect")]
    high = max((max(activity_counts(folder, lab).values(), default=0) for lab in acting), default=0)
    if acting:
        lines += [f"One colour scale for every map: 0 to {high} executed changes at a substation.", ""]
    for label in acting:
        picture = activity_map(folder, label, out / f"activity_{label}.png", float(high))
        if picture:
            lines.append(f"![{label}]({picture.name})")
    lines.append("")
    refining = [
        lab for lab in trained if any(RunDir(r).refinements_file.exists() for r in run_folders(folder, lab))
    ]
    if refining:
        best = "ours" if "ours" in refining else refining[0]
        # the first seed that refined: a run whose decisions never reached a round has no audit
        run = next(r for r in run_folders(folder, best) if RunDir(r).refinements_file.exists())
        sub = refinement_report(run, out / "refinements", examples=3)
        lines += [
            "## Refinement examples",
            "",
            f"{best}, {run.name}: [refinements/{sub.name}](refinements/{sub.name})",
            "",
        ]
    path = out / "report.md"
    atomic_write_text(path, "\n".join(lines))
    return path
