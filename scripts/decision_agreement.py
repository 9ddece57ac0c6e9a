"""How a trained run's pure policy decides on the expert's own states: agreement, not survival.

    python scripts/decision_agreement.py --teacher DIR --run RUN [RUN ...] [--checkpoint best]
        [--out runs/agreement]

A teacher dataset (``magrid teach``) stores, at every danger step of the fast greedy expert's
episodes, the graph state, the masks and the expert's decision (keep, or one substation's
configuration).  Give it a dataset the runs did *not* learn from (another ``--seed``, or more
episodes than they used) to see how their decisions generalise; both are training windows, so what
this shows may choose a setting.  For each run and each way the pure policy can pick its action
(``gate``: the reward critic ``Q``, the Lagrangian ``Q - lambda Qc``, or the actors alone: the agent
whose most probable configuration is most probable relative to its keep) it prints:

* acts when the expert acts / when the expert keeps (% of those states);
* exact: the same decision as the expert (keep-keep included);
* the rank of the expert's configuration among every legal joint action, by the critics' value
  (what the shield's candidates are chosen by) and by the actors' log-probability: the share in the
  first 1 / 8 / 16.

Saves ``agreement.json``.  Nothing is simulated: a run's decisions on 600 states take seconds.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from magrid.errors import run_script
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env
from magrid.nn.heads import ActionLayout
from magrid.runs.policy import gate_values, load_learner, run_action_sets
from magrid.runs.rundir import RunDir
from magrid.runs.teacher import FIELDS, episode_path, load_card

GATES = ("reward", "lagrangian", "actor")
TOP = (1, 8, 16)


def teacher_rows(folder: Path) -> dict[str, np.ndarray]:
    """Every transition of a teacher dataset, the fields stacked."""
    card = load_card(folder)
    parts: dict[str, list[np.ndarray]] = {k: [] for k in (*FIELDS, "expert_joint")}
    for index in range(int(card["episodes"])):
        with np.load(episode_path(folder, index)) as data:
            for k in FIELDS:
                parts[k].append(data[k])
            # the expert's choice (with a --policy roll-in, what ran may be the policy's)
            parts["expert_joint"].append(
                data["expert_joint"] if "expert_joint" in data.files else data["joint"]
            )
    return {k: np.concatenate(v) for k, v in parts.items()}


def decide(log_pi: np.ndarray, values: np.ndarray, layout: ActionLayout, allowed: np.ndarray) -> int:
    """The pure policy's joint action: each agent's most probable slot, the best by ``values``
    (:func:`magrid.runs.policy.gate_values`) if it beats keep's, as
    :class:`magrid.runs.policy.PolicyAgent` and its coordinator decide."""
    best, best_score = 0, float(values[0])
    for agent, (start, size) in enumerate(zip(layout.slot_offsets, layout.sizes, strict=True)):
        index = int(np.argmax(log_pi[start : start + size]))
        if index == 0:  # keep is slot 0 of every agent
            continue
        joint = layout.joint_index(agent, index)
        if allowed[joint - 1] and float(values[joint]) > best_score:
            best, best_score = joint, float(values[joint])
    return best


def rank_of(target: int, scores: np.ndarray, allowed: np.ndarray) -> int:
    """1-based rank of joint action ``target`` (> 0) among the allowed non-keep ones by ``scores``."""
    legal = np.flatnonzero(allowed)
    order = legal[np.argsort(-scores[legal], kind="stable")]
    return int(np.flatnonzero(order == target - 1)[0]) + 1


def measure(run: Path, checkpoint: str, rows: dict[str, np.ndarray]) -> dict:
    config = RunDir(run).config()
    grid = resolve_grid(config.grid)
    env = make_env(grid)
    sets = run_action_sets(run, env, grid)
    _, learner = load_learner(run, env, sets, checkpoint)
    env.close()
    layout = ActionLayout.from_action_sets(sets)
    joint_slot = layout.joint_slot
    expert = rows["expert_joint"].astype(int)
    decided = {g: [] for g in GATES}
    ranks: dict[str, list[int]] = {"value": [], "actor": []}
    torch.set_num_threads(1)
    for i in range(len(expert)):
        mask = rows["slot_mask"][i].astype(bool)
        log_pi, q, qc = learner.evaluate_state(rows["x"][i], rows["edge_attr"][i], mask)
        allowed = mask[joint_slot]
        for gate in GATES:
            values = gate_values(gate, learner, layout, log_pi, q, qc)
            decided[gate].append(decide(log_pi, values, layout, allowed))
        if expert[i] > 0 and allowed[expert[i] - 1]:
            ranks["value"].append(rank_of(expert[i], learner.candidate_values(q, qc)[1:], allowed))
            ranks["actor"].append(rank_of(expert[i], log_pi[joint_slot], allowed))
    acts, keeps = expert > 0, expert == 0
    out: dict = {"run": str(run), "checkpoint": checkpoint, "states": len(expert)}
    out["expert_acts"] = int(acts.sum())

    def pct(hits: np.ndarray) -> float:
        return 100.0 * float(hits.mean()) if hits.size else 0.0

    for gate in GATES:
        d = np.asarray(decided[gate])
        out[gate] = {
            "acts_when_expert_acts_pct": pct(d[acts] > 0),
            "acts_when_expert_keeps_pct": pct(d[keeps] > 0),
            "exact_pct": pct(d == expert),
            "exact_when_expert_acts_pct": pct(d[acts] == expert[acts]),
        }
    for name, values in ranks.items():
        r = np.asarray(values)
        out[f"expert_rank_by_{name}"] = {f"top{k}_pct": 100.0 * float((r <= k).mean()) for k in TOP}
        out[f"expert_rank_by_{name}"]["median"] = float(np.median(r)) if r.size else float("nan")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--teacher", required=True, help="a teacher dataset the runs did not learn from")
    parser.add_argument("--run", nargs="+", required=True, help="run folders")
    parser.add_argument("--checkpoint", default="best", choices=["last", "best"])
    parser.add_argument("--out", default="runs/agreement")
    args = parser.parse_args()
    rows = teacher_rows(Path(args.teacher))
    results = []
    for run in args.run:
        result = measure(Path(run), args.checkpoint, rows)
        results.append(result)
        name = f"{Path(run).parent.name}/{Path(run).name}"
        print(f"{name}: {result['states']} states, the expert acts at {result['expert_acts']}")
        for gate in GATES:
            g = result[gate]
            print(
                f"  gate {gate:10s} acts when the expert acts {g['acts_when_expert_acts_pct']:5.1f} %, "
                f"when it keeps {g['acts_when_expert_keeps_pct']:5.1f} %; same decision "
                f"{g['exact_pct']:5.1f} % ({g['exact_when_expert_acts_pct']:5.1f} % of the expert's changes)"
            )
        for name in ("value", "actor"):
            r = result[f"expert_rank_by_{name}"]
            tops = ", ".join(f"top {k} {r[f'top{k}_pct']:.1f} %" for k in TOP)
            print(f"  the expert's change ranked by the {name:5s}: {tops}, median {r['median']:.0f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "agreement.json").write_text(json.dumps({"teacher": args.teacher, "runs": results}, indent=1))
    print(f"saved {out / 'agreement.json'}")


if __name__ == "__main__":
    run_script(main)
