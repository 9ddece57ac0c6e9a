"""Guided exploration and the expert's teaching: imitation loss, expert transitions, method variants."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from magrid.algos.replay import SOURCES
from magrid.algos.sac import behaviour_cloning
from magrid.errors import MagridInputError
from magrid.experiments.runner import plan
from magrid.experiments.spec import ExperimentSpec, method_variant
from magrid.nn.heads import ActionLayout, ActorHead


@pytest.fixture()
def layout():
    return ActionLayout(sub_ids=[3, 5, 8], sizes=[3, 2, 4])


def _index(layout):
    return (
        torch.as_tensor(layout.slot_offsets),
        torch.as_tensor(layout.joint_agent),
        torch.as_tensor(layout.joint_slot),
    )


def test_behaviour_cloning_targets_the_changed_agent_and_keep_elsewhere(layout):
    log_pi = torch.log(torch.full((2, layout.n_slots), 0.5))
    # row 0: agent 2 runs its action 3 (joint index 1 + 2 + 1 + 2 = 6); row 1: keep
    joint = torch.tensor([layout.joint_index(2, 3), 0])
    assert joint[0] == 6
    log_pi[0, layout.slot_offsets[2] + 3] = np.log(0.9)
    expert = torch.tensor([1.0, 0.0])
    loss = behaviour_cloning(log_pi, joint, expert, _index(layout))
    # row 0 only: agents 0 and 1 target keep (log 0.5), agent 2 its slot (log 0.9)
    assert loss.item() == pytest.approx(-(2 * np.log(0.5) + np.log(0.9)) / 3, rel=1e-6)
    assert behaviour_cloning(log_pi, joint, torch.zeros(2), _index(layout)).item() == 0.0


def test_behaviour_cloning_teaches_the_actor_the_experts_choice(layout):
    torch.manual_seed(0)
    head = ActorHead(layout, node_dim=4)
    h = torch.randn(1, layout.n_agents, 4)
    mask = torch.ones(1, layout.n_slots, dtype=torch.bool)
    joint = torch.tensor([layout.joint_index(1, 1)])
    optimiser = torch.optim.Adam(head.parameters(), lr=0.05)
    for _ in range(200):
        loss = behaviour_cloning(head.log_probs(head.logits(h, mask)), joint, torch.ones(1), _index(layout))
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    log_pi = head.log_probs(head.logits(h, mask))[0].detach().numpy()
    most_probable = [
        int(np.argmax(log_pi[start : start + size]))
        for start, size in zip(layout.slot_offsets, layout.sizes, strict=True)
    ]
    assert most_probable == [0, 1, 0]


def test_expert_is_a_stored_source_appended_after_the_old_ones():
    assert SOURCES[:3] == ("policy", "llm", "pgrl") and "expert" in SOURCES


def test_method_variants_and_shields_plan_one_evaluation_each(tmp_path):
    assert method_variant("safety-sac") == ("safety-sac", {})
    method, overrides = method_variant("safety-sac+guided")
    assert method == "safety-sac" and overrides["explore.mode"] == "guided"
    with pytest.raises(MagridInputError, match="unknown variant"):
        method_variant("safety-sac+nope")
    assert method_variant("sac+unmasked") == ("sac", {"noop_configs": "allow"})  # the masking's ablation
    assert method_variant("sac+noop-keep") == ("sac", {"noop_configs": "keep"})
    with pytest.raises(MagridInputError, match="sets noop_configs=keep, an earlier one allow"):
        method_variant("sac+unmasked+noop-keep")  # contradictory variants are refused, not merged
    spec = ExperimentSpec(
        grid="ieee14", methods=["safety-sac", "safety-sac+guided"], references=["do-nothing"], seeds=1,
        steps=100, episodes=1, shields=[0, 16],
    )  # fmt: skip
    train_jobs, eval_jobs = plan(spec, tmp_path)
    configs = {job.label: job.config for job in train_jobs}
    assert (
        configs["safety-sac"]["explore"]["mode"] == "uniform"
        and configs["safety-sac"]["sac"]["bc_weight"] == 0
    )
    assert configs["safety-sac+guided"]["explore"]["mode"] == "guided"
    assert configs["safety-sac+guided"]["sac"]["bc_weight"] == 1.0
    assert configs["safety-sac+guided"]["method"] == "safety-sac"
    # the user's --set wins over a variant's setting (here the variant's bc_weight 1.0)
    overridden = spec.model_copy(update={"overrides": {"sac.bc_weight": 5.0, "explore.keep": 0.3}})
    configs = {job.label: job.config for job in plan(overridden, tmp_path)[0]}
    assert configs["safety-sac+guided"]["sac"]["bc_weight"] == 5.0
    explore = configs["safety-sac+guided"]["explore"]
    assert (explore["mode"], explore["keep"]) == ("guided", 0.3)
    labels = {(job.label, job.policy.shield) for job in eval_jobs}
    assert {("safety-sac", 0), ("safety-sac+shield16", 16), ("safety-sac+guided+shield16", 16)} <= labels
    # --shield-act-rho / --shield-screen reach the shielded evaluations only; the pure policy is the run's
    spec = spec.model_copy(
        update={
            "shield_act_rho": 0.9,
            "shield_screen": 4,
            "shield_unsafe": 32,
            "shield_choice": "safety",
            "shield_cost": "metric",
            "act_rho": 0.95,
        }
    )
    _, eval_jobs = plan(spec, tmp_path)
    assert {j.policy.act_rho for j in eval_jobs if not j.reference} == {0.95}  # every trained evaluation

    def shield_options(job):
        policy = job.policy
        return (
            policy.shield_act_rho,
            policy.shield_screen,
            policy.shield_unsafe,
            policy.shield_choice,
            policy.shield_cost,
        )

    assert {shield_options(j) for j in eval_jobs if j.policy.shield} == {(0.9, 4, 32, "safety", "metric")}
    assert {shield_options(j) for j in eval_jobs if not j.policy.shield} == {(None,) * 5}
    # --gate reaches the evaluations and the runs' own evaluation during training (best.pt's choice)
    train_jobs, eval_jobs = plan(spec.model_copy(update={"gate": "actor"}), tmp_path)
    assert {j.policy.gate for j in eval_jobs if not j.reference} == {"actor"}
    assert {j.config["eval"]["gate"] for j in train_jobs} == {"actor"}
    assert {j.config["eval"]["gate"] for j in plan(spec, tmp_path)[0]} == {"reward"}


def test_act_forecast_reaches_the_runs_that_learned_a_forecast_and_only_those(tmp_path):
    spec = ExperimentSpec(
        grid="ieee14", methods=["safety-sac", "safety-sac+forecast"], references=["do-nothing"], seeds=1,
        steps=100, episodes=1, act_forecast=1.0,
    )  # fmt: skip
    train_jobs, eval_jobs = plan(spec, tmp_path)
    assert {j.label: j.config["sac"]["forecast"] for j in train_jobs} == {
        "safety-sac": False,
        "safety-sac+forecast": True,
    }
    acting = {j.label: j.policy.act_forecast for j in eval_jobs if not j.reference}
    assert acting == {"safety-sac": None, "safety-sac+forecast": 1.0}  # the other has nothing to act on
