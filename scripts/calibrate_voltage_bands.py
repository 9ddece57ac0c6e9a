"""Calibrate a grid's voltage band against the do-nothing agent.

Plays do-nothing on every shipped episode of the grid (training and evaluation, a few seeds), records
each step's lowest and highest per-unit bus voltage, and proposes the band whose do-nothing
voltage-violation rate is ``--target`` percent: half of it from under-voltage steps, half from
over-voltage steps (quantiles of the per-step extremes, rounded outward to 0.001 pu).  It prints the
rate that the grid's current band gives and the rate of the proposal, and saves a histogram.

    python scripts/calibrate_voltage_bands.py --env ieee36 --target 3
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from magrid.config import VoltageBand
from magrid.errors import run_script
from magrid.grid.datasets import resolve_unbuilt, violation_rate
from magrid.grid.make import do_nothing_observations, grid_splits, make_env, sized
from magrid.grid.safety import SafetyModel


def collect(env_name: str, seeds: int) -> tuple[np.ndarray, np.ndarray]:
    grid = resolve_unbuilt(env_name)
    env = make_env(grid)
    model = SafetyModel(env, grid.voltage_band)
    splits = grid_splits(grid, env)
    v_min, v_max = [], []
    for spec in (sized(s, grid) for s in [*splits.train, *splits.eval]):
        for seed in range(seeds):
            for obs in do_nothing_observations(env, spec, seed):
                v_pu, _ = model.bus_voltages_pu(obs)
                v_min.append(v_pu.min())
                v_max.append(v_pu.max())
    return np.asarray(v_min), np.asarray(v_max)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--target", type=float, default=3.0, help="do-nothing violation rate, percent")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--out", default="runs/calibration")
    args = parser.parse_args()

    v_min, v_max = collect(args.env, args.seeds)
    half = args.target / 200.0
    low = math.floor(float(np.quantile(v_min, half)) * 1000) / 1000
    high = math.ceil(float(np.quantile(v_max, 1 - half)) * 1000) / 1000
    proposal = VoltageBand(low=low, high=high)
    current = resolve_unbuilt(args.env).voltage_band
    print(f"{args.env}: {v_min.size} do-nothing steps")
    print(
        f"  current band {current.low:.3f}-{current.high:.3f} pu: "
        f"{violation_rate(v_min, v_max, current):.2f}% of steps violate"
    )
    print(
        f"  proposed band {low:.3f}-{high:.3f} pu: "
        f"{violation_rate(v_min, v_max, proposal):.2f}% of steps violate"
    )

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.hist(v_min, bins=80, alpha=0.6, label="lowest bus voltage of a step")
    ax.hist(v_max, bins=80, alpha=0.6, label="highest bus voltage of a step")
    for x in (low, high):
        ax.axvline(x, color="k", ls="--")
    ax.set_xlabel("per-unit voltage")
    ax.set_ylabel("steps")
    ax.set_title(f"{args.env}: do-nothing voltages, proposed band {low:.3f}-{high:.3f} pu")
    ax.legend(fontsize=8)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out / f"voltage_band_{args.env}.png", dpi=120)
    print(f"  histogram: {out / f'voltage_band_{args.env}.png'}")


if __name__ == "__main__":
    run_script(main)
