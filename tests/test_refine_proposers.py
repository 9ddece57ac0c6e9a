"""The random control proposer, shadow proposers, best-of-N and forbid_repeat, on real ieee36 / ieee14
states, the real re-simulation and verdict, and the real embedded model (llama.cpp).

``ScriptedSamples`` replays fixed proposals where the exact proposal is the point (which of several
re-simulated answers best-of-N keeps), as ``ScriptedProposer`` does in test_refine.py.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_refine import one_snapshot

from magrid.algos.replay import SOURCES
from magrid.config import RefineConfig, train_config
from magrid.errors import MagridInputError
from magrid.llm.audit import main_records, proposer_markdown, proposer_rows
from magrid.llm.prompt import PromptBuilder
from magrid.llm.refiner import (
    LLMProposer,
    Proposal,
    RandomProposer,
    Refiner,
    make_refiner,
    resimulate,
)
from magrid.runs.trainer import Trainer


def read(path):
    return [json.loads(line) for line in (path / "refinements.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def collected():
    from magrid.llm.snapshots import collect

    out = collect("ieee36", n=4, seed=0)
    yield out
    out.env.close()


def builder_of(collected, **kw):
    env = collected.env
    return PromptBuilder(env.action_sets, env.safety, overload_threshold=env.danger_rho, **kw)


# -- the random control -----------------------------------------------------------------------------
def test_random_proposer_goes_through_the_whole_pipeline(tmp_path, collected):
    sets = collected.env.action_sets
    builder = builder_of(collected)

    def run(folder):
        refiner = Refiner(
            RefineConfig(tries=3), RandomProposer(builder, 4, seed=0), collected.layout, 0.99, folder
        )
        rows = [refiner.refine(snap, collected.buffer, 1) for snap in collected.snapshots]
        return refiner, rows, read(folder)

    refiner, _, records = run(tmp_path / "a")
    assert records and {r["source"] for r in records} == {"random"}
    assert all(r["verdict"] in ("accepted", "rejected") for r in records)  # parse rate 100 %
    snaps = {s.serial: s for s in collected.snapshots}
    for r in records:
        obs, focus = snaps[r["serial"]].env.obs, set(r["crucial_subs"])
        changes = {int(k): v for k, v in r["changes"].items()}
        assert 1 <= len(changes) <= 4 and changes != {int(k): v for k, v in r["original_changes"].items()}
        ends = [sets.line_end(line, focus) for line in changes]
        assert len({sub for sub, _ in ends}) == 1 and {sub for sub, _ in ends} <= focus  # one crucial sub
        assert all(
            int(obs.topo_vect[pos]) - 1 != changes[line] for line, (_, pos) in zip(changes, ends, strict=True)
        )
        assert "agents" in r and "dropped" in r  # mapped to the agents by from_changes
    for r in records:
        if r["verdict"] == "accepted":  # appended as any refinement, with its own source
            added = collected.buffer.row(r["appended_row"])
            assert added["source"] == "random" and added["parent"] == r["row"]
    assert refiner.stats["tries"] == len(records) and refiner.stats["parsed"] == len(records)
    row = proposer_rows(records)[0]
    assert row["proposer"] == "random" and row["parse_rate"] == 1.0 and row["tries"] == len(records)
    _, _, again = run(tmp_path / "b")  # seeded: the same draws, the same verdicts
    assert [(r["changes"], r["verdict"]) for r in again] == [(r["changes"], r["verdict"]) for r in records]


# -- shadows ----------------------------------------------------------------------------------------
def pgrl_config(**refine):
    return train_config(
        grid="ieee14",
        method="pgrl",
        steps=400,
        seed=0,
        danger_rho=0.8,
        refine={"every": 25, "per_round": 2, "tries": 2, **refine},
    )


def test_shadow_proposers_measure_without_changing_the_run(tmp_path):
    plain = Trainer(pgrl_config(), tmp_path / "plain")
    plain.run()
    shadowed = Trainer(pgrl_config(shadow="random"), tmp_path / "shadowed")
    shadowed.run()
    n = len(plain.buffer)
    assert len(shadowed.buffer) == n
    for key in ("reward", "cost", "source", "joint", "parent", "x"):
        np.testing.assert_array_equal(plain.buffer.data[key][:n], shadowed.buffer.data[key][:n])

    def same(r):
        return {k: v for k, v in r.items() if k not in ("seconds", "latency_s")}

    records = read(tmp_path / "shadowed")
    assert [same(r) for r in main_records(records)] == [same(r) for r in read(tmp_path / "plain")]
    shadow = [r for r in records if r.get("shadow")]
    assert shadow and {r["source"] for r in shadow} == {"random"}
    assert not any("appended_row" in r for r in shadow)
    # every transition the run refined was tried by the shadow too
    assert {(r["round"], r["serial"]) for r in shadow} == {
        (r["round"], r["serial"]) for r in main_records(records)
    }
    assert shadowed.refiner.shadow_stats["random"]["tries"] == len(shadow)
    assert [row["proposer"] for row in proposer_rows(records)] == ["pgrl", "random"]
    table = proposer_markdown(records)
    assert len(table) == 4 and "random (shadow)" in table[3]
    from magrid.inspect.refinements import summary

    s = summary(records)  # magrid inspect's and magrid report's numbers: the run's own tries
    assert s["tries"] == len(main_records(records)) and [p["proposer"] for p in s["proposers"]] == [
        "pgrl",
        "random",
    ]


def test_make_refiner_builds_the_proposers(collected):
    env, layout = collected.env, collected.layout
    ours = train_config(grid="ieee36", method="ours", refine={"shadow": "random,pgrl"})
    refiner = make_refiner(ours, env, layout)
    assert refiner.proposer.source == "llm" and [s.source for s in refiner.shadows] == ["random", "pgrl"]
    control = train_config(grid="ieee36", method="ours", refine={"proposer": "random", "shadow": ["llm"]})
    refiner = make_refiner(control, env, layout)
    assert refiner.proposer.source == "random" and refiner.shadows[0].source == "llm"
    with pytest.raises(MagridInputError, match="already refines"):
        make_refiner(train_config(grid="ieee36", method="pgrl", refine={"shadow": ["pgrl"]}), env, layout)
    with pytest.raises(ValueError, match="repeat"):
        RefineConfig(shadow=["random", "random"])
    assert "random" in SOURCES  # a random run's refinements are stored under their own source


# -- best-of-N --------------------------------------------------------------------------------------
class ScriptedSamples:
    """A try's N answers, fixed."""

    source = "llm"

    def __init__(self, proposals):
        self.proposals = proposals

    def propose(self, snap, failures, attempt):
        return self.proposals[0]

    def propose_all(self, snap, failures, attempt):
        return list(self.proposals)


def test_best_of_n_keeps_the_best_resimulated_answer(tmp_path):
    from magrid.agents.references import PGRLAgent

    env, layout, buffer, snap = one_snapshot()
    ranked = PGRLAgent(snap.env.env.action_space, env.action_sets).ranked_topologies(snap.env.obs)
    better = []
    for sub_id, index, _ in ranked:
        out = resimulate(snap.env, {sub_id: index})
        if out.mean_reward > snap.mean_reward and out.cost <= snap.cost and not out.terminated:
            better.append(((sub_id, index), out.mean_reward))
        if len({round(r, 9) for _, r in better}) >= 2:
            break
    better.sort(key=lambda b: b[1])
    (worse, _), (best, best_reward) = better[0], better[-1]
    proposals = [
        Proposal(actions={worse[0]: worse[1]}, sample=0),
        Proposal(reason="LLM: HTTP 500", sample=1),
        Proposal(actions={best[0]: best[1]}, sample=2),
        Proposal(actions={worse[0]: worse[1]}, sample=3),  # a repeated answer: judged once
    ]
    refiner = Refiner(RefineConfig(tries=1), ScriptedSamples(proposals), layout, 0.99, tmp_path)
    row = refiner.refine(snap, buffer)
    record = read(tmp_path)[0]
    assert record["samples"] == 4 and record["distinct"] == 3 and record["chosen"] == 2
    assert [c["verdict"] for c in record["candidates"]] == ["accepted", "failed", "accepted"]
    assert record["verdict"] == "accepted" and record["reward_after"] == pytest.approx(best_reward)
    assert row == 1 and buffer.row(row)["joint"] == layout.joint_index(layout.sub_ids.index(best[0]), best[1])
    assert refiner.stats["tries"] == 1 and refiner.stats["accepted"] == 1


def rank(candidate):
    level = {"accepted": 3, "rejected": 1, "failed": 0}[candidate["verdict"]]
    if candidate["verdict"] == "rejected" and "reward_after" in candidate:
        level = 2 if "game over" not in candidate["reason"] else 1.5
    return (level, candidate.get("reward_after", -np.inf), -candidate.get("cost_after", np.inf))


def test_best_of_n_with_the_embedded_model(tmp_path, collected):
    pytest.importorskip("llama_cpp")
    from magrid.llm.backends import CachedBackend, LlamaCppBackend, ResponseCache

    builder = builder_of(collected)
    cache = ResponseCache(tmp_path / "cache")

    def run(folder):
        backend = CachedBackend(LlamaCppBackend(temperature=1.0, threads=1), cache)
        proposer = LLMProposer(backend, builder, 4, seed=0, samples=4)
        refiner = Refiner(RefineConfig(tries=2), proposer, collected.layout, 0.99, folder)
        for snap in collected.snapshots[:3]:
            refiner.refine(snap, collected.buffer, 1)
        return backend, read(folder)

    backend, records = run(tmp_path / "a")
    assert records and backend.calls == 4 * len(records)  # N answers per try, each its own request
    for r in records:
        candidates = r["candidates"]
        assert r["samples"] == 4 and r["distinct"] == len(candidates) <= 4
        assert len({json.dumps(c["changes"], sort_keys=True) for c in candidates}) == len(candidates)
        chosen = next(c for c in candidates if c["sample"] == r["chosen"])
        assert rank(chosen) == max(rank(c) for c in candidates)  # the best re-simulated answer
        assert (r["verdict"], r["changes"], r["answer"]) == (
            chosen["verdict"],
            chosen["changes"],
            chosen["answer"],
        )
    assert any(r["distinct"] > 1 for r in records)  # sampling gives different answers
    again_backend, again = run(tmp_path / "b")  # seeded and cached like one answer per try

    def answers(rs):
        return [
            [{k: v for k, v in c.items() if k not in ("cached", "latency_s")} for c in r["candidates"]]
            for r in rs
        ]

    assert again_backend.calls == 0 and answers(again) == answers(records)


# -- forbid_repeat ----------------------------------------------------------------------------------
def test_forbid_repeat_never_proposes_the_executed_changes(tmp_path, collected):
    pytest.importorskip("llama_cpp")
    from magrid.llm.backends import LlamaCppBackend

    proposer = LLMProposer(LlamaCppBackend(threads=1), builder_of(collected), 4, seed=0, forbid_repeat=True)
    refiner = Refiner(RefineConfig(tries=2), proposer, collected.layout, 0.99, tmp_path)
    for snap in collected.snapshots:
        refiner.refine(snap, collected.buffer, 1)
    records = read(tmp_path)
    assert records and all(r["verdict"] != "failed" for r in records)
    assert all(r["changes"] != r["original_changes"] for r in records)


# -- the table ----------------------------------------------------------------------------------------
def test_proposer_table_aggregates_per_proposer():
    def rec(source, verdict, serial, **kw):
        return {"source": source, "verdict": verdict, "serial": serial, "round": 1, "seconds": 1.0,
                "reason": kw.pop("reason", ""), **kw}  # fmt: skip

    records = [
        rec("llm", "accepted", 0, reward_before=0.1, reward_after=0.3, cost_before=0.2, cost_after=0.1,
            latency_s=2.0, cached=False),
        rec("llm", "rejected", 1, reason="the same action the agents executed", latency_s=1.0, cached=False),
        rec("llm", "failed", 1, reason="LLM: timeout", latency_s=3.0, cached=True),
        rec("random", "rejected", 0, reason="illegal now: sub 3", shadow=True),
        rec("random", "accepted", 1, reward_before=0.1, reward_after=0.2, cost_before=0.2, cost_after=0.2,
            shadow=True),
    ]  # fmt: skip
    llm, random = proposer_rows(records)
    assert (llm["proposer"], llm["tries"], llm["transitions"], llm["accepted"]) == ("llm", 3, 2, 1)
    assert llm["parse_rate"] == pytest.approx(2 / 3) and llm["mapping_rate"] == pytest.approx(2 / 3)
    assert llm["same_action_rate"] == pytest.approx(1 / 3) and llm["reward_change"] == pytest.approx(0.2)
    assert llm["llm_seconds_per_answer"] == pytest.approx(1.5)  # the cached answer cost nothing
    assert random["shadow"] and random["mapping_rate"] == 0.5 and random["cost_change"] == pytest.approx(0.0)
    assert main_records(records) == records[:3]
