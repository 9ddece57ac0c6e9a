"""How good is a run's learned loading forecast (``sac.forecast``)?  Measured on teacher data.

    python scripts/forecast_quality.py --run RUN --teacher DIR [--threshold 1.0] [--out DIR]

Teacher data (``magrid teach``) records, at every decision state, every line's loading one step after
doing nothing, simulated (``keep_rho``).  This script compares the run's forecast of it with that
simulation and with persistence (the loading now), on teacher data the run did not learn from (give
it a dataset made with another ``--seed``), and asks what acting on the forecast
(``act_forecast = threshold``) would decide against what the simulation says: keep's max loading at
or above the threshold.  Prints the per-line mean absolute errors and the trigger's confusion table,
and saves ``forecast_quality.json`` and a scatter plot of forecast against simulated max loading.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from magrid.errors import run_script
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env
from magrid.runs.policy import load_learner
from magrid.runs.rundir import RunDir
from magrid.runs.teacher import episode_path, load_card


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="run folder trained with sac.forecast")
    parser.add_argument("--teacher", required=True, help="teacher data of the run's grid (another seed)")
    parser.add_argument("--threshold", type=float, default=1.0, help="act_forecast's loading")
    parser.add_argument("--checkpoint", default="last", choices=["last", "best"])
    parser.add_argument("--out", default="runs/forecast_quality")
    args = parser.parse_args()
    config = RunDir(args.run).config()
    if not config.sac.forecast:
        parser.error(f"--run {args.run}: trained without a loading forecast (sac.forecast)")
    env = make_env(resolve_grid(config.grid))
    _, learner = load_learner(args.run, env, checkpoint=args.checkpoint)
    card = load_card(args.teacher)
    n_line = int(env.n_line)
    forecast, simulated, now = [], [], []
    for index in range(int(card["episodes"])):
        with np.load(episode_path(Path(args.teacher), index)) as data:
            if "keep_rho" not in data.files:
                parser.error(
                    f"--teacher {args.teacher}: made before keep_rho was recorded (rerun magrid teach)"
                )
            for x, edge_attr, keep in zip(data["x"], data["edge_attr"], data["keep_rho"], strict=True):
                if not np.isfinite(keep).all():
                    continue  # keep's simulation ended the game: no loadings
                forecast.append(learner.forecast_loading(x.astype(np.float32), edge_attr.astype(np.float32)))
                simulated.append(keep)
                now.append(edge_attr[:n_line, learner.model.forecast.rho_column].astype(np.float32))
    f, s, p = np.stack(forecast), np.stack(simulated), np.stack(now)
    unsafe, triggered = s.max(1) >= args.threshold, f.max(1) >= args.threshold
    report = {
        "run": args.run,
        "teacher": args.teacher,
        "states": len(f),
        "mae_forecast": float(np.abs(f - s).mean()),
        "mae_persistence": float(np.abs(p - s).mean()),
        "mae_max_forecast": float(np.abs(f.max(1) - s.max(1)).mean()),
        "mae_max_persistence": float(np.abs(p.max(1) - s.max(1)).mean()),
        "threshold": args.threshold,
        "keep_unsafe": int(unsafe.sum()),
        "triggered_and_unsafe": int((triggered & unsafe).sum()),
        "triggered_but_safe": int((triggered & ~unsafe).sum()),
        "missed_unsafe": int((~triggered & unsafe).sum()),
        "persistence_triggered_and_unsafe": int((p.max(1) >= args.threshold)[unsafe].sum()),
        "persistence_triggered_but_safe": int((p.max(1) >= args.threshold)[~unsafe].sum()),
    }
    r = report
    print(f"{config.grid}: {r['states']} decision states of {args.teacher}")
    print(f"  per-line MAE: forecast {r['mae_forecast']:.4f}, persistence {r['mae_persistence']:.4f}")
    print(
        f"  max-loading MAE: forecast {r['mae_max_forecast']:.4f}, persistence {r['mae_max_persistence']:.4f}"
    )
    print(
        f"  keep's max >= {args.threshold}: {r['keep_unsafe']} states; the forecast triggers on "
        f"{r['triggered_and_unsafe']} of them and on {r['triggered_but_safe']} safe ones "
        f"(persistence: {r['persistence_triggered_and_unsafe']} and {r['persistence_triggered_but_safe']})"
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "forecast_quality.json").write_text(json.dumps(report, indent=2))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4.5))
    ax.scatter(s.max(1), p.max(1), s=6, c="#bbb", label="persistence (max rho now)")
    ax.scatter(s.max(1), f.max(1), s=6, c="#36c", label="the run's forecast")
    lo, hi = float(min(s.max(1).min(), f.max(1).min())), float(max(s.max(1).max(), f.max(1).max()))
    ax.plot([lo, hi], [lo, hi], c="k", lw=0.8)
    ax.axvline(args.threshold, c="#c33", lw=0.8, ls="--")
    ax.axhline(args.threshold, c="#c33", lw=0.8, ls="--")
    ax.set_xlabel("keep's simulated max loading, one step ahead")
    ax.set_ylabel("predicted")
    ax.set_title(f"{config.grid}: the loading forecast on {report['states']} states")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "forecast_quality.png", dpi=120)
    print(f"written: {out}/forecast_quality.json, forecast_quality.png")


if __name__ == "__main__":
    run_script(main)
