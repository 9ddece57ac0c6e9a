"""Issue 17, as a new user finds it: no lost work, one-line errors, output that reads anywhere.

Real runs on ieee14 (short episodes); the CLI runs in a subprocess where its behaviour at the process
level matters (signals, pipes, tracebacks), in-process through ``magrid.cli.main`` elsewhere.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import grid2op
import pytest

from magrid.cli import main

MAGRID = [sys.executable, "-m", "magrid.cli"]


def cli(*args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    """The command line with stdout and stderr to pipes (not a terminal)."""
    return subprocess.run([*MAGRID, *args], capture_output=True, text=True, timeout=timeout)


def one_line_error(capsys: pytest.CaptureFixture, argv: list[str]) -> str:
    """Run ``magrid argv`` in-process; it must fail with exit 2 and one line on stderr."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real (tiny) trained run folder: config.yaml and checkpoints/last.pt."""
    out = tmp_path_factory.mktemp("runs")
    done = cli("train", "--env", "ieee14", "--method", "sac", "--steps", "40", "--danger-rho", "0.8",
               "--out", str(out))  # fmt: skip
    assert done.returncode == 0, done.stderr
    return next(out.glob("sac-ieee14/seed-0-*"))


@pytest.fixture
def truncated(run_dir: Path, tmp_path: Path) -> Path:
    bad = tmp_path / "truncated-run"
    shutil.copytree(run_dir, bad)
    checkpoint = bad / "checkpoints" / "last.pt"
    with checkpoint.open("r+b") as handle:
        handle.truncate(checkpoint.stat().st_size // 2)
    return bad


# -- one line and exit 2 for every bad run folder, checkpoint, config value and output path ------------
@pytest.mark.parametrize(
    "argv",
    [
        ["evaluate", "--env", "ieee14", "--agent", "{run}", "--episodes", "1"],
        ["train", "--resume", "{run}"],
        ["inspect-policy", "{run}"],
        ["export", "{run}", "{tmp}/submission"],
    ],
)
def test_a_truncated_checkpoint_is_one_line(capsys, truncated, tmp_path, argv):
    argv = [a.format(run=truncated, tmp=tmp_path) for a in argv]
    line = one_line_error(capsys, argv)
    assert "truncated or corrupt" in line and str(truncated / "checkpoints" / "last.pt") in line


def test_a_truncated_checkpoint_gives_no_traceback_from_the_shell(truncated):
    done = cli("evaluate", "--env", "ieee14", "--agent", str(truncated), "--episodes", "1")
    assert done.returncode == 2
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_bad_run_folders_say_what_is_wrong(capsys, run_dir, tmp_path):
    no_checkpoint = tmp_path / "no-checkpoint"
    shutil.copytree(run_dir, no_checkpoint)
    (no_checkpoint / "checkpoints" / "last.pt").unlink()
    line = one_line_error(capsys, ["evaluate", "--env", "ieee14", "--agent", str(no_checkpoint)])
    assert "no checkpoint" in line and "unknown agent" not in line

    corrupt = tmp_path / "corrupt-config"
    shutil.copytree(run_dir, corrupt)
    (corrupt / "config.yaml").write_text("method: [sac\n  steps: {")
    assert "not valid YAML" in one_line_error(capsys, ["train", "--resume", str(corrupt)])

    out_of_range = tmp_path / "out-of-range"
    shutil.copytree(run_dir, out_of_range)
    text = (out_of_range / "config.yaml").read_text()
    (out_of_range / "config.yaml").write_text(text.replace("danger_rho: 0.8", "danger_rho: 7.0"))
    assert "danger_rho = 7.0" in one_line_error(capsys, ["train", "--resume", str(out_of_range)])

    empty = tmp_path / "empty"
    empty.mkdir()
    assert "no config.yaml" in one_line_error(capsys, ["inspect-policy", str(empty)])

    # teach --policy: the run is checked before any episode is played
    teach = ["teach", "--env", "ieee14", "--episodes", "1", "--out", str(tmp_path / "teacher"), "--policy"]
    assert "no checkpoint" in one_line_error(capsys, [*teach, str(no_checkpoint)])
    assert "trained on ieee14" in one_line_error(capsys, [*teach[:2], "ieee36", *teach[3:], str(run_dir)])
    done = cli(*teach, str(run_dir), "--expert-share", "1.5")  # argparse's own check: exit 2, one line
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1 and "[0, 1]" in done.stderr
    assert "give --policy RUN" in one_line_error(capsys, [*teach[:-1], "--expert-share", "0.2"])
    assert "give --policy RUN" in one_line_error(capsys, [*teach[:-1], "--policy-act-rho", "0.9"])
    assert "--policy-gate-margin" in one_line_error(
        capsys, [*teach, str(run_dir), "--policy-gate-margin", "-1"]
    )  # the range magrid evaluate's gate_margin has
    assert not (tmp_path / "teacher").exists()


def test_a_roll_in_folder_resumes_however_its_run_is_spelled(run_dir, tmp_path, monkeypatch):
    from magrid.runs.teacher import load_card

    out = tmp_path / "teacher"
    teach = ["teach", "--env", "ieee14", "--max-episode-steps", "5", "--out", str(out), "--policy"]
    assert main([*teach, str(run_dir), "--episodes", "1"]) == 0
    monkeypatch.chdir(run_dir.parent)
    assert main([*teach, f"./{run_dir.name}/", "--episodes", "2"]) == 0  # the same run, typed otherwise
    card = load_card(out)
    assert card["episodes"] == 2 and card["roll_in"]["run"] == str(run_dir.resolve())


def test_several_teacher_folders_are_each_checked_and_recorded_as_given(capsys, tmp_path):
    """``train --teacher A B``: a bad folder among them is one line naming it, before any run folder;
    good ones are recorded as a list in config.yaml (one folder stays a string, as before)."""
    import yaml

    good = tmp_path / "teacher"
    assert main(["teach", "--env", "ieee14", "--max-episode-steps", "20", "--danger-rho", "0.6",
                 "--episodes", "1", "--out", str(good)]) == 0  # fmt: skip
    capsys.readouterr()  # teach's progress lines
    runs = tmp_path / "runs"
    train = ["train", "--env", "ieee14", "--method", "sac", "--danger-rho", "0.6", "--out", str(runs)]
    line = one_line_error(capsys, [*train, "--teacher", str(good), str(tmp_path / "missing")])
    assert f"--teacher {tmp_path / 'missing'}: no teacher data" in line and not runs.exists()
    assert main([*train, "--steps", "20", "--teacher", str(good), str(good)]) == 0
    assert main([*train, "--steps", "20", "--teacher", str(good), "--seed", "1"]) == 0
    recorded = {
        path.parent.name.split("-")[1]: yaml.safe_load(path.read_text())["teacher"]["path"]
        for path in runs.glob("sac-ieee14/seed-*/config.yaml")
    }
    assert recorded == {"0": [str(good), str(good)], "1": str(good)}


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "--env", "ieee14", "--danger-rho", "5"],
        ["train", "--env", "ieee14", "--danger-rho", "0"],
        ["train", "--env", "ieee14", "--r-thr", "3"],
        ["compare", "--env", "ieee14", "--danger-rho", "5", "--out", "{tmp}/experiment"],
    ],
)
def test_threshold_out_of_range_is_refused(capsys, tmp_path, argv):
    line = one_line_error(capsys, [a.format(tmp=tmp_path) for a in argv])
    assert "danger_rho" in line or "r_thr" in line
    assert not (tmp_path / "experiment").exists()  # refused before any folder is made


@pytest.mark.parametrize(
    "argv",
    [
        ["evaluate", "--env", "ieee14", "--agent", "do-nothing", "--out", "{file}"],
        ["evaluate", "--env", "ieee14", "--agent", "do-nothing", "--save-episodes", "{file}"],
        ["evaluate", "--env", "ieee14", "--agent", "do-nothing", "--out", "{file}/below"],
        ["train", "--env", "ieee14", "--steps", "10", "--out", "{file}"],
        ["export", "{run}", "{file}"],
        ["compare", "--env", "ieee14", "--seeds", "1", "--steps", "10", "--out", "{file}"],
        ["teach", "--env", "ieee14", "--episodes", "1", "--out", "{file}"],
        ["train", "--env", "ieee14", "--method", "sac+teacher", "--teacher", "{file}", "--out", "{file}.d"],
    ],
)
def test_a_file_where_a_folder_is_expected_is_refused_before_any_work(capsys, run_dir, tmp_path, argv):
    file = tmp_path / "results.txt"
    file.write_text("keep me")
    line = one_line_error(capsys, [a.format(file=file, run=run_dir) for a in argv])
    assert str(file) in line and "file" in line
    assert file.read_text() == "keep me"


# -- Ctrl-C keeps the finished episodes ------------------------------------------------------------
@pytest.mark.parametrize("workers", ["1", "2"])
def test_ctrl_c_during_evaluate_writes_the_finished_episodes(tmp_path, workers):
    out = tmp_path / "eval"
    process = subprocess.Popen(
        [*MAGRID, "evaluate", "--env", "ieee14", "--agent", "do-nothing", "--episodes", "60",
         "--max-steps", "60", "--out", str(out), "--workers", workers],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    seen = []
    for line in process.stderr:  # stderr is a pipe: one plain line per finished episode
        seen.append(line)
        if line.startswith("episode 1/60"):
            process.send_signal(signal.SIGINT)
            break
    stdout, rest = process.communicate(timeout=120)
    stderr = "".join(seen) + rest
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert "interrupted after" in stderr and str(out) in stderr
    summary = json.loads((out / "results.json").read_text())
    finished = summary["interrupted"]["finished_episodes"]
    assert 1 <= finished < 60 and summary["interrupted"]["planned_episodes"] == 60
    assert len(summary["episodes"]) == finished
    assert all(e["survival_steps"] == 60 for e in summary["episodes"])
    assert (out / "metrics.md").exists() and (out / "steps.csv").exists()
    assert "| do-nothing |" in stdout  # the finished episodes' table


# -- output that reads when stdout is not a terminal -------------------------------------------------
def _check_markdown(text: str) -> list[list[str]]:
    rows = [line for line in text.splitlines() if line.startswith("|")]
    assert rows, text
    widths = {line.count("|") for line in rows}
    assert len(widths) == 1, text  # no cell folded onto a line of its own
    assert "…" not in text
    return [[c.strip() for c in line.strip("|").split("|")] for line in rows]


def test_piped_evaluate_table_is_markdown_with_whole_cells():
    done = cli("evaluate", "--env", "ieee14", "--agent", "do-nothing,reconnect", "--episodes", "1",
               "--max-steps", "5")  # fmt: skip
    assert done.returncode == 0, done.stderr
    rows = _check_markdown(done.stdout)
    assert rows[0][:4] == ["agent", "episode", "seed", "survival/length"]
    assert {r[0] for r in rows[2:]} == {"do-nothing", "reconnect"}
    assert "episode 2/2: reconnect" in done.stderr  # the progress: one plain line per episode


def test_piped_envs_table_is_markdown_with_whole_cells():
    done = cli("envs")
    assert done.returncode == 0, done.stderr
    rows = _check_markdown(done.stdout)
    by_grid = {r[0]: r for r in rows[2:]}
    assert {"ieee14", "ieee36", "ieee118"} <= set(by_grid)
    assert by_grid["ieee36"][1] == "l2rpn_wcci_2020"


# -- run folders, saved episodes, provenance, game overs --------------------------------------------
def test_run_folder_is_named_after_the_grid_not_a_dataset_path(tmp_path):
    from magrid.config import train_config
    from magrid.runs.rundir import RunDir

    path = Path(grid2op.__file__).parent / "data" / "l2rpn_case14_sandbox"
    run = RunDir.new(train_config(grid=str(path), method="sac", steps=10), tmp_path).path
    assert run.parent.parent == tmp_path  # runs/<method>-<grid>/seed-..., no nested path
    assert os.sep not in run.parent.name and run.parent.name.startswith("sac-")


def test_saved_episodes_load_back_in_grid2op_and_results_carry_provenance(tmp_path):
    from grid2op.Episode import EpisodeData

    from magrid import __version__
    from magrid.config import EvalConfig
    from magrid.evaluation.runner import evaluate

    saved, out = tmp_path / "episodes", tmp_path / "eval"
    summary = evaluate(
        EvalConfig(grid="ieee118", agents=["do-nothing"], episodes=1, seed=0, out=str(out),
                   save_episodes=str(saved))
    )  # fmt: skip
    episode = summary["episodes"][0]
    assert episode["game_over"] and episode["game_over_reason"]  # do-nothing loses the 118-bus grid
    assert episode["survival_steps"] < episode["episode_length"]
    names = [p.name for p in (saved / "do-nothing").iterdir() if p.is_dir()]
    assert len(names) == 1
    loaded = EpisodeData.from_disk(str(saved / "do-nothing"), names[0])
    assert len(loaded.actions) == episode["survival_steps"]  # observations: one more, the first
    assert loaded.meta["nb_timestep_played"] == episode["survival_steps"]
    assert loaded.meta["env_seed"] == 0
    written = json.loads((out / "results.json").read_text())
    assert written["episodes"][0]["game_over_reason"] == episode["game_over_reason"]
    prov = written["provenance"]
    assert prov["magrid_version"] == __version__ and prov["grid2op_version"] == grid2op.__version__
    assert "command" in prov and "git_commit" in prov


def test_l2rpn_score_statistics_stay_in_magrids_cache(tmp_path, monkeypatch):
    from magrid.evaluation.scores import l2rpn_scores

    monkeypatch.setenv("MAGRID_CACHE", str(tmp_path / "cache"))
    package_data = Path(grid2op.__file__).parent / "data" / "l2rpn_case14_sandbox"
    before = sorted(p.name for p in package_data.iterdir())
    block = l2rpn_scores("ieee14", ["do-nothing"], 1, 0)["do-nothing"]
    assert sorted(p.name for p in package_data.iterdir()) == before  # nothing written into grid2op
    home = Path(block["statistics"])
    assert home.is_relative_to(tmp_path / "cache")
    assert any(p.name.startswith("_statistics") for p in home.iterdir())
    assert "not the evaluation episodes" in block["episodes"] and block["scenarios"] == ["0000"]


# -- the gymnasium view: one grid step per step by default -------------------------------------------
def test_gym_view_steps_one_grid_step_by_default_and_decisions_on_request():
    import magrid

    env = magrid.make_gym_env("ieee14", max_steps=40)
    env.reset(seed=0)
    for _ in range(3):
        *_, info = env.step(0)
        assert info["grid_steps"] == 1
    env.close()
    decisions = magrid.make_gym_env("ieee14", max_steps=40, decision_steps=True)
    decisions.reset(seed=0)
    _, _, terminated, truncated, info = decisions.step(0)
    assert info["grid_steps"] > 1 or terminated or truncated  # the safe stretch ran on its own
    decisions.close()


def test_an_interrupted_evaluation_is_not_taken_for_a_finished_experiment_job(tmp_path):
    from magrid.experiments.runner import EvalJob, run_eval_job

    out = tmp_path / "eval" / "do-nothing"
    out.mkdir(parents=True)
    (out / "results.json").write_text(json.dumps({"interrupted": {"finished_episodes": 1}, "results": {}}))
    job = EvalJob("do-nothing", "do-nothing", "ieee14", 1, 0, str(out), max_steps=5, reference=True)
    assert run_eval_job(job) == "evaluated"
    assert "interrupted" not in json.loads((out / "results.json").read_text())
    assert run_eval_job(job) == "cached"


def test_inspect_says_why_a_run_has_no_refinements(capsys, run_dir, tmp_path):
    # the sac run refines nothing by its method; the same folder as an ours run has had no round yet
    assert "sac does not refine transitions" in one_line_error(capsys, ["inspect", str(run_dir)])
    ours = tmp_path / "ours-run"
    shutil.copytree(run_dir, ours)
    config = (ours / "config.yaml").read_text().replace("method: sac", "method: ours")
    (ours / "config.yaml").write_text(config)
    line = one_line_error(capsys, ["inspect", str(ours)])
    assert "no refinement round yet" in line and "refines every" in line


@pytest.mark.parametrize(
    "script, args",
    [
        ("decision_agreement.py", ["--teacher", "{missing}", "--run", "{missing}"]),
        ("forecast_quality.py", ["--teacher", "{missing}", "--run", "{missing}"]),
        ("encoder_reuse.py", ["--run", "{missing}"]),
    ],
)
def test_scripts_answer_bad_input_with_one_line_and_exit_2(tmp_path, script, args):
    """The measuring scripts treat bad input as ``magrid`` does (magrid.errors.run_script)."""
    path = Path(__file__).resolve().parents[1] / "scripts" / script
    argv = [a.format(missing=tmp_path / "nothing-here") for a in args]
    done = subprocess.run([sys.executable, str(path), *argv], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{script}: error: ") and "nothing-here" in lines[0], lines


def _alive(pid: int) -> bool:
    """Running (a zombie no longer counts: a container's init may not reap it)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[1][0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process states from /proc")
def test_pool_workers_stop_when_their_parent_is_killed(tmp_path):
    # a killed compare's workers went on with the jobs queued to them, into the folders its rerun
    # wrote too: two writers of one run (seen on ieee36, 50k steps)
    import textwrap
    import time

    (tmp_path / "slow_jobs.py").write_text(
        textwrap.dedent(
            """
            import os, time
            from magrid.io import orphaned
            def job(path):  # as a training run: it asks between decision steps, and stops
                with open(path, "w") as handle:
                    handle.write(str(os.getpid()))
                end = time.monotonic() + 60
                while not orphaned() and time.monotonic() < end:
                    time.sleep(0.1)
                return "done"
            """
        )
    )
    (tmp_path / "parent.py").write_text(
        textwrap.dedent(
            f"""
            from slow_jobs import job
            from magrid.experiments.runner import execute
            if __name__ == "__main__":
                execute([{str(tmp_path)!r} + f"/job-{{i}}" for i in range(5)], job, 2, None)
            """
        )
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    parent = subprocess.Popen([sys.executable, str(tmp_path / "parent.py")], env=env)
    deadline = time.monotonic() + 120
    while len([p for p in tmp_path.glob("job-*") if p.read_text()]) < 2:
        assert time.monotonic() < deadline and parent.poll() is None, "the two first jobs never started"
        time.sleep(0.1)
    workers = [int(p.read_text()) for p in tmp_path.glob("job-*")]
    try:
        parent.kill()  # SIGKILL: the parent can clean nothing up
        parent.wait()
        deadline = time.monotonic() + 30
        while any(_alive(pid) for pid in workers):
            assert time.monotonic() < deadline, "the workers outlived their killed parent"
            time.sleep(0.2)
        assert sorted(p.name for p in tmp_path.glob("job-*")) == ["job-0", "job-1"]  # no queued job started
    finally:
        for pid in workers:
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
