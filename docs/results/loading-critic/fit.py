"""Fit a loading critic on ``collect.py``'s data: the shared encoder and a central critic head that
rank every joint action by its simulated max loading after one step, relative to keep's.

The head is magrid's ``CentralCritic`` (``phi([g ; h_i(j)]) . e_j + b_j``, keep from ``g``) on a
fresh ``GridEncoder`` (the runs' model, ``build_model``).  Target of joint action ``j``:
``d_j = clip(rho_j - rho_keep, -0.3, 0.5)`` (a game over counts as loading 2.0; NaN, a refused
action, is left out).  Loss: a listwise cross-entropy, the softmax of ``-d_hat / tau`` towards the
softmax of ``-d / tau`` over the state's legal actions (tau = 0.02: the ranking at the top is what a
decision uses), plus 0.1 x a smooth-L1 regression on ``d`` (the scale, which a margin reads).

The last ``--valid`` episodes are held apart and scored each ``--report`` epochs, at danger states
(keep's simulated max loading >= 0.95): the mean simulated max loading after the critic's first
choice, keep's, the expert's and the best simulated (the oracle), and, acting only where the
predicted gain over keep exceeds a margin, how often it acts and harms (one step, no closed loop).

    python docs/results/loading-critic/fit.py --data DIR --seed 0 --out model.pt
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from magrid.algos.sac import build_model
from magrid.config import train_config
from magrid.grid.datasets import with_dataset, with_safe_mode
from magrid.marl.parallel_env import SubstationParallelEnv
from magrid.nn.heads import ActionLayout, CentralCritic

GAME_OVER_RHO = 2.0
TAU = 0.02
MARGINS = (0.0, 0.02, 0.05, 0.1)


class LoadingCritic(torch.nn.Module):
    """Predicted change of the max loading after each joint action, keep's fixed at 0."""

    def __init__(self, grid: str) -> None:
        super().__init__()
        config = with_safe_mode(with_dataset(train_config(grid=grid)))
        env = SubstationParallelEnv.from_config(config)
        self.layout = ActionLayout.from_action_sets(env.action_sets)
        self.model = build_model(self.layout, env.graphs, config)
        m = config.model
        self.head = CentralCritic(self.layout, m.hidden, 2 * m.hidden, m.head_hidden, m.action_dim)

    def forward(self, x: torch.Tensor, edge_attr: torch.Tensor) -> torch.Tensor:
        h, g = self.model.encode(x, edge_attr)
        values = self.head(g, h)
        return values - values[:, :1]


def targets(rho: np.ndarray) -> np.ndarray:
    capped = np.minimum(np.nan_to_num(rho, nan=0.0, posinf=GAME_OVER_RHO), GAME_OVER_RHO)
    delta = np.clip(capped - capped[:, :1], -0.3, 0.5)
    delta[np.isnan(rho)] = np.nan
    delta[:, 0] = 0.0
    return delta.astype(np.float32)


def load(files: list[Path]) -> dict[str, np.ndarray]:
    """``collect.py``'s episodes, or a ``magrid teach --all-candidates`` folder's (``candidate_rho``)."""
    parts = [dict(np.load(f)) for f in files]
    for part in parts:
        part.setdefault("all_rho", part.get("candidate_rho"))
    keys = ("x", "edge_attr", "all_rho", "expert_joint", "expert_max_rho")
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def loss_of(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    legal = ~torch.isnan(target)
    far = torch.tensor(-1e9)
    wanted = torch.softmax(torch.where(legal, -target / TAU, far), 1)
    listwise = -(wanted * torch.log_softmax(torch.where(legal, -pred / TAU, far), 1)).sum(1).mean()
    return listwise + 0.1 * torch.nn.functional.smooth_l1_loss(pred[legal], target[legal], beta=0.02)


def report(critic: LoadingCritic, data: dict[str, np.ndarray], name: str) -> None:
    with torch.no_grad():
        x = torch.from_numpy(data["x"].astype(np.float32))
        pred = critic(x, torch.from_numpy(data["edge_attr"].astype(np.float32)))
    rho = np.minimum(np.nan_to_num(data["all_rho"], nan=np.inf, posinf=GAME_OVER_RHO), GAME_OVER_RHO)
    pred = np.where(np.isnan(data["all_rho"]), np.inf, pred.numpy())
    rows = np.arange(len(rho))
    first = pred.argmin(1)
    keep, chosen, oracle = rho[:, 0], rho[rows, first], rho.min(1)
    expert = np.minimum(np.nan_to_num(data["expert_max_rho"], posinf=GAME_OVER_RHO), GAME_OVER_RHO)
    danger = keep >= 0.95
    print(
        f"  {name}: {danger.sum()} danger states: keep {keep[danger].mean():.3f}, "
        f"expert {expert[danger].mean():.3f}, oracle {oracle[danger].mean():.3f}, "
        f"critic's first {chosen[danger].mean():.3f}"
    )
    for margin in MARGINS:
        acts = danger & (pred[rows, first] < -margin)
        after = np.where(acts, chosen, keep)
        harms = int(np.sum(acts & (chosen > keep + 1e-6)))
        after_mean = after[danger].mean()
        print(f"    margin {margin}: acts {acts.sum()}, harms {harms}, max loading after {after_mean:.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="collect.py's or teach --all-candidates' folder")
    parser.add_argument("--env", default="ieee36-neurips")
    parser.add_argument("--valid", type=int, default=8, help="last episodes held apart")
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--report", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    data = Path(args.data)
    files = sorted((data / "episodes" if (data / "episodes").is_dir() else data).glob("episode-*.npz"))
    fit, valid = load(files[: -args.valid]), load(files[-args.valid :])
    critic = LoadingCritic(args.env)
    x = torch.from_numpy(fit["x"].astype(np.float32))
    edge_attr = torch.from_numpy(fit["edge_attr"].astype(np.float32))
    target = torch.from_numpy(targets(fit["all_rho"]))
    optimiser = torch.optim.Adam(critic.parameters(), lr=1e-3)
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    for epoch in range(1, args.epochs + 1):
        order = rng.permutation(len(x))
        total = 0.0
        for start in range(0, len(order), 32):
            batch = order[start : start + 32]
            loss = loss_of(critic(x[batch], edge_attr[batch]), target[batch])
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += loss.item() * len(batch)
        if epoch % args.report == 0 or epoch == args.epochs:
            print(f"epoch {epoch}: loss {total / len(x):.4f} ({time.perf_counter() - t0:.0f} s)")
            report(critic, valid, f"{args.valid} held-apart episodes")
    torch.save({"grid": args.env, "state": critic.state_dict()}, args.out)
    print(f"saved {args.out}")


if __name__ == "__main__":
    main()
