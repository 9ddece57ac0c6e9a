"""The command line: one-line errors with exit code 2, JSON output, the grid list."""

import json
import subprocess
import sys
from pathlib import Path

import pytest


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "magrid.cli", *args], capture_output=True, text=True, timeout=600
    )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["evaluate", "--env", "ieee999", "--agent", "greedy"], "--env ieee999: unknown grid; valid: ieee14"),
        (["evaluate", "--env", "/", "--agent", "greedy"], "not a Grid2Op dataset"),
        (
            ["evaluate", "--env", "ieee14", "--agent", "greedy", "--episodes", "0"],
            "--episodes 0: must be a positive",
        ),
        (["evaluate", "--env", "ieee14", "--agent", "greedy", "--episodes", "-3"], "must be a positive"),
        (
            ["evaluate", "--env", "ieee14", "--agent", "greedy", "--seed", "1.5"],
            "--seed '1.5': not an integer",
        ),
        (
            ["evaluate", "--env", "ieee14", "--agent", "sarsa"],
            "--agent sarsa: unknown agent; valid: do-nothing",
        ),
        (["frobnicate"], "invalid choice"),
        (
            ["train", "--env", "ieee14", "--llm-model", "/no/such/model"],
            "--llm-model /no/such/model: not a model",
        ),
        (["train", "--env", "ieee14", "--llm", "openai"], "needs url and model"),
        (
            ["train", "--env", "ieee14", "--llm", "openai", "--llm-url", "ftp://x", "--llm-model", "m"],
            "http://",
        ),
        (["inspect", "/"], "not a magrid run folder"),
        (["train", "--env", "ieee14", "--method", "sarsa"], "--method sarsa: unknown method; valid: sac"),
        (["train", "--env", "ieee14", "--method", "sac+nope"], "--method sac+nope: unknown variant 'nope'"),
        (["train", "--env", "ieee14", "--method", "safety-sac+teacher"], "needs teacher data (--teacher DIR"),
        # the acting flags, generated from ActingOptions (magrid/cli/flags.py)
        (
            ["compare", "--env", "ieee14", "--safe-reconnect", "maybe"],
            "--safe-reconnect 'maybe': give true or",
        ),
        (["compare", "--env", "ieee14", "--gate-margin", "-1"], "gate_margin"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_2(args, needle):
    result = run(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert needle in lines[0]
    assert "Traceback" not in result.stderr


def test_corrupt_action_set_file_is_reported_in_one_line(tmp_path):
    bad = tmp_path / "actions.npz"
    bad.write_text("garbage")
    args = ("evaluate", "--env", "ieee14", "--agent", "greedy", "--episodes", "1", "--action-sets", str(bad))
    result = run(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and "corrupt" in lines[0]
    assert "Traceback" not in result.stderr


def test_evaluate_json_to_stdout():
    result = run(
        "evaluate",
        "--env",
        "ieee14",
        "--agent",
        "do-nothing",
        "--episodes",
        "1",
        "--seed",
        "4",
        "--max-steps",
        "12",
        "--json",
    )
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert set(data) >= {"episodes", "mean"}
    assert data["episodes"][0]["seed"] == 4 and data["episodes"][0]["survival_steps"] == 12


def test_envs_lists_the_named_grids():
    result = run("envs", "--json")
    assert result.returncode == 0, result.stderr
    rows = {r["grid"]: r for r in json.loads(result.stdout)}
    assert rows["ieee36"]["substations"] == 36 and rows["ieee36"]["lines"] == 59
    assert rows["ieee36"]["all_configurations"] == 66810
    assert rows["ieee118"]["substations"] == 118 and rows["ieee118"]["all_configurations"] == 72957
    assert rows["ieee118"]["actions"] < 5000


def test_docs_cli_page_matches_the_parser():
    script = Path(__file__).resolve().parents[1] / "scripts" / "cli_docs.py"
    result = subprocess.run(
        [sys.executable, str(script), "--check"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr


def test_inspect_walks_through_a_pgrl_run(tmp_path):
    result = run(
        "train", "--env", "ieee14", "--method", "pgrl", "--steps", "300", "--danger-rho", "0.8",
        "--refine-every", "20", "--refine-per-round", "2", "--out", str(tmp_path),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    run_dir = next(tmp_path.glob("pgrl-ieee14/seed-0-*"))
    shown = run("inspect", str(run_dir))
    assert shown.returncode == 0, shown.stderr
    assert "tries" in shown.stdout and (run_dir / "inspect" / "refinements.md").exists()
    assert list((run_dir / "inspect").glob("refinement_*.png"))
    assert "…" not in shown.stdout and "| try |" in shown.stdout  # piped: a markdown table, whole cells
    as_json = json.loads(run("inspect", str(run_dir), "--json").stdout)
    assert as_json["summary"]["tries"] == len(as_json["tries"]) > 0
    one = run("inspect", str(run_dir), "--try", "0")
    assert one.returncode == 0 and "verdict" in one.stdout
    missing = run("inspect", str(run_dir), "--try", "9999")
    assert missing.returncode == 2 and "no such try" in missing.stderr
