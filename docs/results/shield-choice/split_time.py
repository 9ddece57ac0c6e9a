"""How often an evaluation split a substation, and where its voltage violations fell (run from the
repository root; reads an evaluation folder's steps.csv): the figures behind README.md's "three times
as often as greedy".

    python docs/results/shield-choice/split_time.py \
        experiments/shield-choice/ieee36-aug45/{greedy,shield16-0.85-loading}

A step counts as split while some substation's last topology action put an element on bus 2 (a
revert puts every element back on bus 1); per run (an evaluation of several runs is divided by them).
"""

import sys

import pandas as pd


def split_time(folder: str) -> dict[str, float]:
    steps = pd.read_csv(f"{folder}/steps.csv")
    runs = steps.agent.nunique()
    splits = reverts = split_steps = split_violations = other_violations = 0
    for _, episode in steps.groupby(["agent", "scenario", "seed"], sort=False):
        split: dict[str, bool] = {}
        for action, subs, voltage in zip(
            episode.action, episode.subs.fillna(""), episode.cost_voltage, strict=True
        ):
            if action != "do nothing" and not action.startswith("reconnect"):
                split[str(subs)] = "bus2" in action
                splits, reverts = splits + ("bus2" in action), reverts + ("bus2" not in action)
            is_split = any(split.values())
            split_steps += is_split
            split_violations += is_split and voltage > 0
            other_violations += not is_split and voltage > 0
    episodes = len(steps.groupby(["agent", "scenario", "seed"])) / runs
    return {
        "splits a run": splits / runs,
        "reverts a run": reverts / runs,
        "actions an episode": (splits + reverts) / runs / episodes,
        "split steps a run": split_steps / runs,
        "share of voltage violations while split": split_violations
        / max(split_violations + other_violations, 1),
    }


if __name__ == "__main__":
    for folder in sys.argv[1:]:
        print(folder, {k: round(v, 2) for k, v in split_time(folder).items()})
