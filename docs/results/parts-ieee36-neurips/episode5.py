"""Where the shielded runs leave greedy on held-out episode 5 of ieee36-neurips (README: "Where
the shield leaves greedy on episode 5").

Every shielded run plays greedy's moves on that episode up to step 776 and parts from it at step
777 (`steps.csv` of the shielded and reference evaluations).  This replays greedy to that state and
prints, for the DC screen's first candidates (the 32 greedy simulates), the simulated max loading,
the paper's safety cost C and the metric's share, and whether the shield's default rule (not raise C
over keep's) admits it.
Run from the repository root (about 20 s):

    python docs/results/parts-ieee36-neurips/episode5.py
"""

from __future__ import annotations

from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import episode_plan, reset_augmented_episode
from magrid.marl.shield import Shield

EPISODE, PARTS_AT = 5, 777


def main() -> None:
    grid = resolve_grid("ieee36-neurips")
    runner = EpisodeRunner(grid)
    env = runner.env
    spec, seed = episode_plan(grid, env, 9, 0, "eval")[EPISODE]  # the compare's held-out plan
    greedy = runner.agent("greedy")
    greedy.seed(seed)
    obs, _ = reset_augmented_episode(env, spec, seed, None, None)
    reward, done = 0.0, False
    for _ in range(PARTS_AT - 1):
        obs, reward, done, _ = env.step(greedy.act(obs, reward, done))
    shield = Shield(runner.action_sets, runner.safety, 16, act_rho=0.95, choice="loading", cost="paper")
    keep = shield.outcome(obs, env.action_space({}))
    print(f"episode {EPISODE}, the decision of step {PARTS_AT}: max rho now {float(obs.rho.max()):.4f}")
    print(f"keep: simulated max rho {keep.max_rho:.4f}, C {keep.cost:.4f}, metric {keep.metric_cost:.3f}")
    print("| DC rank | substation | configuration | simulated max rho | C | metric share | shield admits |")
    print("|---|---|---|---|---|---|---|")
    ranked = greedy.screen.rank(obs, greedy.candidates(obs))
    for position, (sub_id, index, _) in enumerate(ranked[: greedy.config.top]):
        outcome = shield.outcome(obs, runner.action_sets.to_action(env.action_space, sub_id, index, obs))
        admitted = "yes" if Shield.admits(outcome, keep, "paper") else "no"
        print(
            f"| {position} | {sub_id} | {index} | {outcome.max_rho:.4f} | {outcome.cost:.4f} | "
            f"{outcome.metric_cost:.3f} | {admitted} |"
        )


if __name__ == "__main__":
    main()
