"""The refinement pipeline: re-simulation consistency, mapping to agents, verdicts, the methods.

Proposals come from the real embedded LLM, the real PGRL heuristic, or (for the mapping and verdict
rules, where an exact proposal is the point) ``ScriptedProposer``, which replays fixed answers.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from magrid.algos.replay import ReplayBuffer, Transition
from magrid.config import RefineConfig, train_config
from magrid.llm.refiner import Proposal, Refiner, Snapshot, resimulate
from magrid.marl.parallel_env import SubstationParallelEnv
from magrid.nn.heads import ActionLayout
from magrid.runs.trainer import Trainer


def stepped(env: SubstationParallelEnv, actions: dict[str, int]):
    _, _, terms, _, infos = env.step(actions)
    info = next(iter(infos.values()))
    return info["step_rewards"], env.graph.x.copy(), env.obs.rho.copy(), bool(next(iter(terms.values())))


@pytest.mark.parametrize("grid", ["ieee36", "ieee118"])  # maintenance drawn at random; an opponent
def test_resimulating_a_stored_state_reproduces_its_transition(grid):
    env = SubstationParallelEnv(grid, split="train", danger_rho=0.9)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(4):
        if not env.agents:
            break
        twin = env.fork()
        masks = env.action_masks()
        agent = env.possible_agents[int(rng.integers(len(env.possible_agents)))]
        actions = {agent: int(rng.choice(np.flatnonzero(masks[agent])))}
        live = stepped(env, actions)
        again = stepped(twin, actions)
        assert live[0] == again[0]  # rewards of every grid step of the decision step
        np.testing.assert_array_equal(live[1], again[1])  # next state's graph features
        np.testing.assert_array_equal(live[2], again[2])
        assert live[3] == again[3]
    env.close()


class ScriptedProposer:
    """Returns the given proposals in turn (to test the mapping and verdict rules exactly)."""

    source = "llm"

    def __init__(self, proposals: list[Proposal]) -> None:
        self.proposals = list(proposals)

    def propose(self, snap, failures, attempt):
        return self.proposals[attempt - 1]


def one_snapshot(grid: str = "ieee36"):
    """A stored poor transition: the agents kept the topology in danger (ieee36 eval, seed 0)."""
    env = SubstationParallelEnv(grid, split="eval", danger_rho=0.9)
    env.reset(seed=0)
    env.step({})
    twin = env.fork()
    layout = ActionLayout.from_action_sets(env.action_sets)
    g = env.graphs
    buffer = ReplayBuffer(50, g.n_sub, g.node_dim, 2 * g.n_line, g.edge_dim, layout.n_slots, layout.n_agents)
    mask = env.slot_mask()
    x, edge = env.graph.x.copy(), env.graph.edge_attr.copy()
    _, _, terms, _, infos = env.step({})
    info = next(iter(infos.values()))
    t = Transition(
        x=x, edge_attr=edge, slot_mask=mask, proposals=np.zeros(layout.n_agents, np.int64), joint=0,
        reward=float(sum(info["step_rewards"])), cost=0.0, cost_sum=0.0, cost_voltage=0.0, cost_overload=0.0,
        grid_steps=info["grid_steps"], next_x=env.graph.x, next_edge_attr=env.graph.edge_attr,
        next_slot_mask=mask, terminated=bool(next(iter(terms.values()))),
    )  # fmt: skip
    row = buffer.add(t)
    snap = Snapshot(
        env=twin, row=row, serial=0, executed={}, step_rewards=list(info["step_rewards"]),
        cost=info["cost"] / info["grid_steps"], cost_voltage=0.0, cost_overload=0.0, terminated=t.terminated,
        episode=0, decision_step=0, grid_step=0, violations_before=0, violations_after=0, rho_after=[],
    )  # fmt: skip
    return env, layout, buffer, snap


def test_changes_outside_the_action_sets_are_dropped_with_reasons(tmp_path):
    env, layout, buffer, snap = one_snapshot()
    sets = env.action_sets
    no_agent_line = int(np.flatnonzero((sets.line_or_sub == 0) & ~np.isin(sets.line_ex_sub, [0]))[0])
    scripted = ScriptedProposer(
        [
            Proposal(changes={no_agent_line: 1}, crucial_subs=(0,)),
            Proposal(reason="LLM: HTTP 500 from http://127.0.0.1:1"),
            Proposal(changes={}),  # "change nothing" = what the agents did
        ]
    )
    refiner = Refiner(RefineConfig(tries=3), scripted, layout, 0.99, tmp_path)
    assert refiner.refine(snap, buffer) is None
    records = [json.loads(line) for line in (tmp_path / "refinements.jsonl").read_text().splitlines()]
    assert [r["verdict"] for r in records] == ["rejected", "failed", "rejected"]
    assert "no change maps to an agent" in records[0]["reason"] and records[0]["dropped"]
    assert "HTTP 500" in records[1]["reason"]
    assert records[2]["reason"] == "the same action the agents executed"
    assert len(buffer) == 1 and not buffer.data["refined"][0]  # the original alone, unchanged


def test_a_better_proposal_is_appended_beside_the_original(tmp_path):
    env, layout, buffer, snap = one_snapshot()
    original = {k: v.copy() for k, v in buffer.row(0).items() if isinstance(v, np.ndarray)}
    from magrid.agents.references import PGRLAgent

    ranked = PGRLAgent(snap.env.env.action_space, env.action_sets).ranked_topologies(snap.env.obs)

    def better(sub_id: int, index: int) -> bool:
        out = resimulate(snap.env, {sub_id: index})
        return out.mean_reward > snap.mean_reward and out.cost <= snap.cost and not out.terminated

    best = next((s, i) for s, i, _ in ranked if better(s, i))
    scripted = ScriptedProposer([Proposal(actions={best[0]: best[1]}, changes={})])
    refiner = Refiner(RefineConfig(tries=1), scripted, layout, 0.99, tmp_path)
    row = refiner.refine(snap, buffer)
    assert row == 1 and len(buffer) == 2
    added = buffer.row(1)
    assert added["source"] == "llm" and added["parent"] == 0 and buffer.data["refined"][0]
    assert added["joint"] == layout.joint_index(layout.sub_ids.index(best[0]), best[1])
    np.testing.assert_array_equal(added["x"], original["x"])  # same state s_t
    for key, value in original.items():  # the original row is untouched
        if key != "refined":
            np.testing.assert_array_equal(buffer.row(0)[key], value)
    record = json.loads((tmp_path / "refinements.jsonl").read_text())
    assert record["verdict"] == "accepted" and record["reward_after"] > record["reward_before"]


def short_config(method: str, **llm):
    return train_config(
        grid="ieee14",
        method=method,
        steps=400,
        seed=0,
        danger_rho=0.8,
        refine={"every": 25, "per_round": 2, "tries": 2},
        llm=llm or None,
    )


def test_pgrl_refines_through_the_same_pipeline(tmp_path):
    trainer = Trainer(short_config("pgrl"), tmp_path)
    shown: list[tuple[int, int]] = []
    trainer.refine_progress = lambda done, total: shown.append((done, total))
    trainer.run()
    records = [json.loads(line) for line in (tmp_path / "refinements.jsonl").read_text().splitlines()]
    assert records and {r["source"] for r in records} == {"pgrl"}
    # the round reports each transition before it is refined, and its end
    assert shown and shown[0][0] == 0 and any(done == total for done, total in shown)
    assert len({(r["round"], r["serial"]) for r in records}) == sum(done < total for done, total in shown)
    accepted = [r for r in records if r["verdict"] == "accepted"]
    sources = trainer.buffer.data["source"][: len(trainer.buffer)]
    assert len(accepted) == int(np.sum(sources == 2)) == trainer.refiner.stats["accepted"]
    for r in accepted:
        assert r["reward_after"] > r["reward_before"] and r["cost_after"] <= r["cost_before"] + 1e-9
        assert trainer.buffer.row(r["appended_row"])["parent"] == r["row"]


@pytest.mark.slow
def test_ours_with_the_embedded_llm_records_every_call_and_reruns_from_the_cache(tmp_path, embedded):
    first = Trainer(short_config("ours"), tmp_path / "a")
    first.refiner.proposer.backend.backend = embedded  # the session's loaded model, same identity
    first.run()
    records = [json.loads(x) for x in (tmp_path / "a" / "refinements.jsonl").read_text().splitlines()]
    assert records
    for r in records:
        assert r["prompt"].startswith("You are an expert power grid operator")
        assert {"answer", "verdict", "reason", "reward_before", "latency_s", "changes"} <= set(r)
    assert any(not r["cached"] for r in records)
    second = Trainer(short_config("ours"), tmp_path / "b")
    second.refiner.proposer.backend.backend = embedded
    second.run()
    again = [json.loads(x) for x in (tmp_path / "b" / "refinements.jsonl").read_text().splitlines()]
    assert second.refiner.proposer.backend.calls == 0  # every answer came from the cache
    assert [r["answer"] for r in again] == [r["answer"] for r in records]
    assert [r["verdict"] for r in again] == [r["verdict"] for r in records]


def test_a_dead_llm_server_never_stops_training(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    config = short_config("ace", backend="openai", url=f"http://127.0.0.1:{port}/v1", model="m", retries=0)
    trainer = Trainer(config, tmp_path)
    trainer.run()
    assert trainer.counters.step >= 400
    records = [json.loads(x) for x in (tmp_path / "refinements.jsonl").read_text().splitlines()]
    assert records and all(r["verdict"] == "failed" and "cannot reach" in r["reason"] for r in records)
    assert "Voltage" not in records[0]["prompt"]  # ace: no safety information
