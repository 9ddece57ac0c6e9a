"""What the LLM refinement costs and how often it helps (issue 5's performance figures).

1. Trains ``safety-sac`` and ``ours`` (Safety-SAC + Safety-LLM, embedded model) for the same steps
   and seed, one after the other on this machine, and reports ``ours``'s wall time as a ratio of
   ``safety-sac``'s (the paper: 7x).
2. From ``ours``'s ``refinements.jsonl``: latency per LLM call, tokens/s, time per refinement round,
   parse rate, share of proposals that map to agents, share that improve the reward.
3. Parse rate with and without constrained decoding, asking the embedded model the recorded
   prompts again with free generation.

    python scripts/bench_refine.py --env ieee36 --steps 10000 --danger-rho 0.85 --out docs/results/refine

Writes ``bench_refine.json``, ``bench_refine.md`` and ``bench_refine.png`` in ``--out``.  The
response cache is bypassed (``MAGRID_RESPONSE_CACHE`` set to an empty folder) so every call is real.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import magrid  # noqa: F401  (quiet grid2op import first)
from magrid.errors import run_script


def train_timed(method: str, args: argparse.Namespace, out: Path) -> tuple[float, Path]:
    from magrid.config import train_config
    from magrid.runs.rundir import RunDir
    from magrid.runs.trainer import Trainer

    config = train_config(
        grid=args.env, method=method, steps=args.steps, seed=args.seed, danger_rho=args.danger_rho
    )
    run_dir = RunDir.new(config, out).path
    t0 = time.perf_counter()
    trainer = Trainer(config, run_dir)
    trainer.run()
    trainer.env.close()
    return time.perf_counter() - t0, run_dir


def refinement_stats(run_dir: Path) -> dict[str, float]:
    from magrid.inspect.refinements import summary

    records = [json.loads(x) for x in (run_dir / "refinements.jsonl").read_text().splitlines()]
    calls = [r for r in records if "latency_s" in r and not r.get("cached")]
    parsed = [r for r in records if r["verdict"] != "failed"]
    accepted = [r for r in records if r["verdict"] == "accepted"]
    rounds: dict[int, float] = {}
    for r in records:
        rounds[r["round"]] = rounds.get(r["round"], 0.0) + r["seconds"]
    tokens = sum(r["new_tokens"] for r in calls)
    latency = sum(r["latency_s"] for r in calls)
    return {
        "tries": len(records),
        "transitions": len({r["serial"] for r in records}),
        "llm_calls": len(calls),
        "latency_mean_s": statistics.mean(r["latency_s"] for r in calls) if calls else float("nan"),
        "prompt_tokens_mean": statistics.mean(r["prompt_tokens"] for r in calls) if calls else float("nan"),
        "new_tokens_mean": statistics.mean(r["new_tokens"] for r in calls) if calls else float("nan"),
        "tokens_per_s": tokens / latency if latency else float("nan"),
        "rounds": len(rounds),
        "round_mean_s": statistics.mean(rounds.values()) if rounds else float("nan"),
        "parse_rate": len(parsed) / max(len(records), 1),
        "map_rate": summary(records)["mapped"] / max(len(records), 1),
        "accept_rate_tries": len(accepted) / max(len(records), 1),
        "accept_rate_transitions": len(accepted) / max(len({r["serial"] for r in records}), 1),
        "refinement_seconds": sum(rounds.values()),
    }


def unconstrained_parse_rate(run_dir: Path, n: int) -> dict[str, float]:
    from magrid.llm.backends import EmbeddedBackend, Request
    from magrid.llm.parse import parse_answer

    records = [json.loads(x) for x in (run_dir / "refinements.jsonl").read_text().splitlines()]
    prompts = list(dict.fromkeys(r["prompt"] for r in records))[:n]
    free = EmbeddedBackend(constrained=False, max_new_tokens=192)
    ok, seconds = 0, []
    n_line = max(len(r["rho_state"]) for r in records)
    for prompt in prompts:
        completion = free.complete(Request(prompt, ()))
        seconds.append(completion.latency_s)
        ok += parse_answer(completion.text, n_line).parsed
    return {
        "prompts": len(prompts),
        "parse_rate": ok / max(len(prompts), 1),
        "latency_mean_s": statistics.mean(seconds),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="ieee36")
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--danger-rho", type=float, default=0.85)
    parser.add_argument("--free-prompts", type=int, default=20, help="prompts asked again unconstrained")
    parser.add_argument("--out", default="docs/results/refine")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    os.environ["MAGRID_RESPONSE_CACHE"] = tempfile.mkdtemp(prefix="magrid-responses-")
    runs = Path(tempfile.mkdtemp(prefix="magrid-bench-refine-"))
    base_s, _ = train_timed("safety-sac", args, runs)
    ours_s, ours_dir = train_timed("ours", args, runs)
    stats = refinement_stats(ours_dir)
    free = unconstrained_parse_rate(ours_dir, args.free_prompts)
    result = {
        "env": args.env,
        "steps": args.steps,
        "seed": args.seed,
        "danger_rho": args.danger_rho,
        "safety_sac_s": base_s,
        "ours_s": ours_s,
        "ratio": ours_s / base_s,
        "refinement": stats,
        "unconstrained": free,
        "ours_run": str(ours_dir),
    }
    (out / "bench_refine.json").write_text(json.dumps(result, indent=2))
    lines = [
        f"# Refinement cost, {args.env}, {args.steps} grid steps, seed {args.seed}, "
        f"danger rho {args.danger_rho}",
        "",
        "| | value |",
        "|---|---|",
        f"| safety-sac wall time | {base_s:.0f} s (= 1) |",
        f"| ours wall time | {ours_s:.0f} s (x{ours_s / base_s:.2f}) |",
        f"| refinement rounds | {stats['rounds']} (mean {stats['round_mean_s']:.1f} s) |",
        f"| transitions examined / tries | {stats['transitions']} / {stats['tries']} |",
        f"| LLM latency per call | {stats['latency_mean_s']:.2f} s "
        f"({stats['prompt_tokens_mean']:.0f} prompt tokens,"
        f" {stats['new_tokens_mean']:.1f} new) |",
        f"| generated tokens/s (incl. prompt processing) | {stats['tokens_per_s']:.1f} |",
        f"| parse rate, constrained | {100 * stats['parse_rate']:.0f} % |",
        f"| parse rate, unconstrained ({free['prompts']} prompts, 192 tokens) | "
        f"{100 * free['parse_rate']:.0f} %"
        f" ({free['latency_mean_s']:.1f} s per call) |",
        f"| proposals that map to agents | {100 * stats['map_rate']:.0f} % of tries |",
        f"| proposals that improve (accepted) | {100 * stats['accept_rate_tries']:.0f} % of tries,"
        f" {100 * stats['accept_rate_transitions']:.0f} % of transitions |",
    ]
    (out / "bench_refine.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    refine = stats["refinement_seconds"]
    axes[0].barh(["safety-sac", "ours"], [base_s, ours_s - refine], color="tab:blue", label="RL + grid")
    axes[0].barh(["ours"], [refine], left=[ours_s - refine], color="tab:orange", label="refinement")
    axes[0].set_xlabel("wall time (s)")
    axes[0].set_title(f"{args.env}, {args.steps} steps: x{ours_s / base_s:.2f}")
    axes[0].legend()
    rates = [stats["parse_rate"], free["parse_rate"], stats["map_rate"], stats["accept_rate_tries"]]
    axes[1].bar(["parse\nconstrained", "parse\nfree", "map to\nagents", "improve"], [100 * r for r in rates])
    axes[1].set_ylabel("% of tries")
    fig.tight_layout()
    fig.savefig(out / "bench_refine.png", dpi=120)


if __name__ == "__main__":
    run_script(main)
