"""Reuse a trained GNN encoder for another grid task: forecasting each line's loading.

    python scripts/encoder_reuse.py --run runs/safety-sac-ieee36/seed-0-<time> [--env ieee36]
        [--horizon 6] [--epochs 30] [--valid-share 0.2] [--models raw,frozen,fine-tuned]
        [--out runs/encoder_reuse]

Task: from the grid graph at step t, predict every line's loading rho at step t + horizon (30
minutes ahead at 5-minute steps; the head forecasts the change over persistence), on do-nothing
trajectories: the training episodes of the grid to fit, its evaluation episodes to score.  Three
models with the same edge head ``MLP([h_or ; h_ex ; edge features])``, trained the same way:

* raw: the head on the raw node features (no encoder);
* frozen: the run's encoder, frozen, under the head;
* fine-tuned: the run's encoder trained together with the head.

Each is fitted with early stopping, as a probe of a representation is: the last ``--valid-share`` of
the training episodes (whole episodes: neighbouring steps are nearly the same state) are held apart,
and the epoch with the lowest error on them is the one scored on the evaluation episodes.
``--valid-share 0`` fits every training state for every epoch and scores the last (the protocol of
the figures before 2026-12-18: a head on embeddings that let it memorise the training windows then
scored worse than persistence).

Prints the test mean absolute error of each and of the persistence forecast (rho(t + h) = rho(t)),
and saves ``encoder_reuse.json`` and a bar chart.  ``--env`` may name another grid than the run's:
the encoder is graph-size agnostic.
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

from magrid.errors import MagridInputError, run_script
from magrid.grid.datasets import resolve_grid
from magrid.grid.graph import GraphBuilder
from magrid.grid.make import grid_splits, make_env, reset_episode
from magrid.grid.safety import SafetyModel
from magrid.nn import GridEncoder
from magrid.nn.heads import LineLoadingHead
from magrid.runs.rundir import RunDir, load_encoder


def trajectories(grid_name: str, split: str, horizon: int, max_steps: int) -> dict[str, np.ndarray]:
    """Graphs at t and line loadings at t + horizon, from do-nothing episodes of a split."""
    grid = resolve_grid(grid_name)
    env = make_env(grid)
    builder = GraphBuilder(env, SafetyModel(env, grid.voltage_band))
    splits = grid_splits(grid, env)
    xs, es, now, future, episode = [], [], [], [], []
    for number, spec in enumerate(splits.train if split == "train" else splits.eval):
        spec = spec.model_copy(
            update={"length": min(spec.length or grid.episode_length or max_steps, max_steps)}
        )
        obs = reset_episode(env, spec, seed=0)
        frames, rhos, done = [], [], False
        while not done:
            frames.append(builder.frame(obs))
            rhos.append(np.asarray(obs.rho, dtype=np.float32))
            obs, _, done, info = env.step(env.action_space({}))
            if info.get("exception"):
                break
        for t in range(len(frames) - horizon):
            xs.append(frames[t][0])
            es.append(frames[t][1])
            now.append(rhos[t])
            future.append(rhos[t + horizon])
            episode.append(number)
    return {
        "x": np.stack(xs),
        "e": np.stack(es),
        "now": np.stack(now),
        "y": np.stack(future),
        "episode": np.asarray(episode),
        "edge_index": builder.edge_index,
        "n_line": builder.n_line,
    }


def embed(
    encoder: GridEncoder | None, x: torch.Tensor, e: torch.Tensor, edge_index: torch.Tensor
) -> torch.Tensor:
    if encoder is None:
        return x
    b, n, _ = x.shape
    offsets = (torch.arange(b) * n).view(b, 1, 1)
    index = (edge_index.unsqueeze(0) + offsets).permute(1, 0, 2).reshape(2, -1)
    h, _ = encoder(
        x.reshape(b * n, -1), index, e.reshape(-1, e.shape[-1]), torch.arange(b).repeat_interleave(n)
    )
    return h.view(b, n, -1)


def held_apart(data: dict, share: float) -> tuple[dict, dict | None]:
    """The training states without the last ``share`` of their episodes, and those episodes' states
    (None: ``share`` 0, nothing held apart)."""
    episodes = np.unique(data["episode"])
    n_valid = round(share * len(episodes))
    if n_valid == 0:
        return data, None
    if n_valid >= len(episodes):
        raise MagridInputError(f"--valid-share {share}: leaves no training episode of {len(episodes)}")
    valid = np.isin(data["episode"], episodes[-n_valid:])
    per_state = ("x", "e", "now", "y", "episode")

    def pick(rows: np.ndarray) -> dict:
        return {**data, **{k: data[k][rows] for k in per_state}}

    return pick(~valid), pick(valid)


def mae(head: nn.Module, encoder: GridEncoder | None, data: dict, edge_index: torch.Tensor) -> float:
    with torch.no_grad():
        x, e, y = (torch.as_tensor(data[k]) for k in ("x", "e", "y"))
        if encoder is not None:
            encoder.eval()
        return float((head(embed(encoder, x, e, edge_index), e) - y).abs().mean())


def fit(
    name: str,
    encoder: GridEncoder | None,
    train_encoder: bool,
    data: dict,
    valid: dict | None,
    test: dict,
    epochs: int,
    seed: int,
) -> dict[str, float]:
    torch.manual_seed(seed)
    edge_index = torch.as_tensor(data["edge_index"])
    node_dim = encoder.out_dim if encoder is not None else data["x"].shape[-1]
    head = LineLoadingHead(node_dim, data["e"].shape[-1], data["edge_index"])  # rho: edge column 0
    params = list(head.parameters()) + (
        list(encoder.parameters()) if encoder is not None and train_encoder else []
    )
    if encoder is not None:
        encoder.train(train_encoder)
        for p in encoder.parameters():
            p.requires_grad_(train_encoder)
    opt = torch.optim.Adam(params, lr=1e-3)
    x, e, y = (torch.as_tensor(data[k]) for k in ("x", "e", "y"))
    rng = np.random.default_rng(seed)
    t0 = time.time()
    best = (float("inf"), -1, None)  # (validation MAE, epoch, the head's and encoder's weights)
    for epoch in range(epochs):
        if encoder is not None:
            encoder.train(train_encoder)
        for batch in np.array_split(rng.permutation(len(x)), max(1, len(x) // 64)):
            pred = head(embed(encoder, x[batch], e[batch], edge_index), e[batch])  # change over persistence
            loss = nn.functional.mse_loss(pred, y[batch])
            opt.zero_grad()
            loss.backward()
            opt.step()
        if valid is not None:
            error = mae(head, encoder, valid, edge_index)
            if error < best[0]:
                weights = (head.state_dict(), None if encoder is None else encoder.state_dict())
                best = (error, epoch, copy.deepcopy(weights))
    row = {"model": name}
    if best[2] is not None:
        head.load_state_dict(best[2][0])
        if encoder is not None:
            encoder.load_state_dict(best[2][1])
        row.update(valid_mae=best[0], best_epoch=best[1] + 1)
    return {**row, "test_mae": mae(head, encoder, test, edge_index), "train_seconds": time.time() - t0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="run folder whose encoder is reused")
    parser.add_argument("--env", default=None, help="grid of the task (default: the run's)")
    parser.add_argument("--horizon", type=int, default=6)
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--max-steps", type=int, default=864)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--models", default="raw,frozen,fine-tuned", help="which to fit, comma-separated (persistence always)"
    )
    parser.add_argument(
        "--valid-share",
        type=float,
        default=0.2,
        help="share of the training episodes held apart to choose each model's epoch (0: the last epoch)",
    )
    parser.add_argument("--out", default="runs/encoder_reuse")
    args = parser.parse_args()
    torch.set_num_threads(2)
    if not 0 <= args.valid_share < 1:
        raise MagridInputError(f"--valid-share {args.valid_share}: give a share in [0, 1)")
    grid = args.env or RunDir(args.run).config().grid
    train, valid = held_apart(trajectories(grid, "train", args.horizon, args.max_steps), args.valid_share)
    test = trajectories(grid, "eval", args.horizon, args.max_steps)
    encoder = load_encoder(args.run)
    rows = [
        {
            "model": "persistence",
            **({} if valid is None else {"valid_mae": float(np.abs(valid["now"] - valid["y"]).mean())}),
            "test_mae": float(np.abs(test["now"] - test["y"]).mean()),
            "train_seconds": 0.0,
        },
    ]
    models = {
        "raw": ("raw features", False),
        "frozen": ("frozen encoder", False),
        "fine-tuned": ("fine-tuned encoder", True),
    }
    for model in (m.strip() for m in args.models.split(",")):
        if model not in models:
            raise MagridInputError(f"--models {args.models}: unknown {model!r}; valid: {', '.join(models)}")
        name, train_encoder = models[model]
        reused = None if model == "raw" else copy.deepcopy(encoder)
        rows.append(fit(name, reused, train_encoder, train, valid, test, args.epochs, args.seed))
    n_valid = 0 if valid is None else len(valid["x"])
    print(
        f"{grid}: line loading {args.horizon} steps ahead, "
        f"{len(train['x'])} train / {n_valid} validation / {len(test['x'])} test states"
    )
    for r in rows:
        chosen = (
            f", epoch {r['best_epoch']} by validation MAE {r['valid_mae']:.4f}" if "best_epoch" in r else ""
        )
        print(f"  {r['model']:20s} test MAE {r['test_mae']:.4f}   ({r['train_seconds']:.0f} s{chosen})")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "encoder_reuse.json").write_text(
        json.dumps(
            {
                "grid": grid,
                "run": args.run,
                "horizon": args.horizon,
                "epochs": args.epochs,
                "valid_share": args.valid_share,
                "rows": rows,
            },
            indent=2,
        )
    )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    colours = {
        "persistence": "#888",
        "raw features": "#c84",
        "frozen encoder": "#48c",
        "fine-tuned encoder": "#3a7",
    }
    ax.bar(
        [r["model"] for r in rows], [r["test_mae"] for r in rows], color=[colours[r["model"]] for r in rows]
    )
    ax.set_ylabel("test MAE of rho")
    ax.set_title(f"{grid}: line loading {args.horizon} steps ahead")
    fig.tight_layout()
    fig.savefig(out / "encoder_reuse.png", dpi=120)
    print(f"saved {out / 'encoder_reuse.png'}")


if __name__ == "__main__":
    run_script(main)
