"""Units of the learning core: the executed-action distribution, the hinge, the multiplier, the buffer."""

import numpy as np
import pytest
import torch

from magrid.algos.replay import ReplayBuffer, Transition
from magrid.algos.safety_sac import LagrangeMultiplier, safety_hinge, safety_target
from magrid.nn.heads import ActionLayout, ActorHead, executed_distribution


@pytest.fixture()
def layout():
    return ActionLayout(sub_ids=[3, 5, 8], sizes=[3, 2, 4])


def test_layout_indices_round_trip(layout):
    assert layout.n_slots == 9 and layout.n_joint == 1 + 2 + 1 + 3
    for agent, size in enumerate(layout.sizes):
        for index in range(1, size):
            assert layout.joint_to_agent_action(layout.joint_index(agent, index)) == (agent, index)
            assert layout.joint_actions[layout.joint_index(agent, index) - 1] == (
                layout.sub_ids[agent],
                index,
            )
    assert layout.joint_index(1, 0) == 0 and layout.joint_to_agent_action(0) is None


def _distribution(layout, log_pi, score):
    return executed_distribution(
        log_pi,
        score,
        layout,
        torch.as_tensor(layout.joint_slot),
        torch.as_tensor(layout.joint_agent),
        torch.as_tensor(layout.slot_offsets),
    )


def test_executed_distribution_matches_monte_carlo_of_the_coordinator(layout):
    torch.manual_seed(0)
    head = ActorHead(layout, node_dim=4)
    h = torch.randn(1, layout.n_agents, 4)
    mask = torch.ones(1, layout.n_slots, dtype=torch.bool)
    mask[0, 2] = False  # one masked action
    log_pi = head.log_probs(head.logits(h, mask))
    score = torch.randn(1, layout.n_joint)
    score[0, 0] = score[0, 1:].median()  # keep in the middle: some proposals are gated out
    p = _distribution(layout, log_pi, score)[0].detach().numpy()
    assert p.sum() == pytest.approx(1.0, abs=1e-6)
    # simulate: every agent samples a proposal, the coordinator runs the best-scored non-keep one
    rng = np.random.default_rng(0)
    pi = log_pi.exp()[0].detach().numpy()
    counts = np.zeros(layout.n_joint)
    n = 40_000
    offsets = layout.slot_offsets
    for _ in range(n):
        best, best_score = 0, -np.inf
        for agent, size in enumerate(layout.sizes):
            k = rng.choice(
                size,
                p=pi[offsets[agent] : offsets[agent] + size]
                / pi[offsets[agent] : offsets[agent] + size].sum(),
            )
            if k:
                j = layout.joint_index(agent, k)
                if score[0, j] > best_score:
                    best, best_score = j, float(score[0, j])
        if best and score[0, best] <= score[0, 0]:
            best = 0  # the critic gates: keep unless the best proposal beats it
        counts[best] += 1
    np.testing.assert_allclose(counts / n, p, atol=0.01)
    assert p[layout.joint_index(0, 2)] == 0.0  # the masked action never runs


def test_a_kept_proposal_counts_as_keep_and_blocks_no_one(layout):
    """``noop_configs: keep``: an agent proposing its current configuration proposes keep, so the
    distribution with that joint action marked kept equals the one where its probability sat on the
    agent's keep slot."""
    torch.manual_seed(1)
    head = ActorHead(layout, node_dim=4)
    every_slot = torch.ones(1, layout.n_slots, dtype=torch.bool)
    log_pi = head.log_probs(head.logits(torch.randn(1, layout.n_agents, 4), every_slot))
    score = torch.randn(1, layout.n_joint)
    score[0, 0] = score[0, 1:].min() - 1.0  # no gating: every proposal beats keep
    noop = layout.joint_index(0, 1)
    score[0, noop] = score[0, 1:].max() + 1.0  # ranked first: unmarked, it would block every agent
    kept = torch.zeros(1, layout.n_joint - 1, dtype=torch.bool)
    kept[0, noop - 1] = True
    p_kept = executed_distribution(
        log_pi, score, layout, torch.as_tensor(layout.joint_slot), torch.as_tensor(layout.joint_agent),
        torch.as_tensor(layout.slot_offsets), kept=kept,
    )  # fmt: skip
    pi = log_pi.exp().clone()
    slot = int(layout.joint_slot[noop - 1])
    pi[0, int(layout.slot_offsets[0])] += pi[0, slot]  # the same probability on agent 0's keep
    pi[0, slot] = 0.0
    p_moved = _distribution(layout, pi.clamp_min(1e-30).log(), score)
    assert p_kept[0, noop] == 0.0
    torch.testing.assert_close(p_kept, p_moved)
    assert not torch.allclose(p_kept, _distribution(layout, log_pi, score))  # the mark matters


def test_executed_distribution_is_differentiable_without_nans(layout):
    head = ActorHead(layout, node_dim=4)
    h = torch.randn(2, layout.n_agents, 4)
    mask = torch.ones(2, layout.n_slots, dtype=torch.bool)
    mask[:, 1] = False
    log_pi = head.log_probs(head.logits(h, mask))
    p = _distribution(layout, log_pi, torch.randn(2, layout.n_joint))
    (p * torch.randn(2, layout.n_joint)).sum().backward()
    assert all(torch.isfinite(w.grad).all() for w in head.parameters())


def test_hinge_acts_only_above_the_threshold():
    qc = torch.tensor([0.0, 0.01, 0.2, 0.9])
    assert safety_hinge(qc, 0.05).tolist() == pytest.approx([0.0, 0.0, 0.15, 0.85])
    # the paper's literal threshold with a sigmoid critic: always zero (PAPER-NOTES item 1)
    assert safety_hinge(torch.sigmoid(torch.randn(100)), 1.0).abs().sum() == 0


def test_multiplier_moves_when_violated_and_stays_when_not():
    signed = LagrangeMultiplier(init=1.0, lr=0.5, signed=True)
    assert signed.update(mean_qc=0.3, eps_c=0.1) == pytest.approx(1.1)  # violated: grows
    assert signed.update(mean_qc=0.0, eps_c=0.1) == pytest.approx(1.05)  # satisfied: shrinks
    paper = LagrangeMultiplier(init=1.0, lr=0.5, signed=False)
    assert paper.update(mean_qc=0.3, eps_c=0.1) == pytest.approx(1.1)
    assert paper.update(mean_qc=0.0, eps_c=0.1) == pytest.approx(1.1)  # paper: never shrinks
    floor = LagrangeMultiplier(init=0.0, lr=1.0, signed=True)
    assert floor.update(mean_qc=0.0, eps_c=0.5) == 0.0  # projected on lambda >= 0
    again = LagrangeMultiplier()
    again.load_state_dict(signed.state_dict())
    assert again.value == signed.value


def test_safety_targets_normalised_and_paper():
    cost, total = torch.tensor([0.2]), torch.tensor([0.6])
    gamma, nxt, alive = torch.tensor([0.9]), torch.tensor([0.5]), torch.tensor([1.0])
    assert safety_target(cost, total, gamma, nxt, alive, normalised=True).item() == pytest.approx(
        0.1 * 0.2 + 0.9 * 0.5
    )
    assert safety_target(cost, total, gamma, nxt, alive, normalised=False).item() == pytest.approx(0.6 + 0.45)
    dead = torch.tensor([0.0])
    assert safety_target(cost, total, gamma, nxt, dead, normalised=True).item() == pytest.approx(0.02 + 0.9)


def _transition(i: int, source: str = "policy") -> Transition:
    z = np.zeros((3, 2), np.float32)
    e = np.zeros((4, 2), np.float32)
    m = np.ones(5, bool)
    return Transition(
        x=z + i,
        edge_attr=e,
        slot_mask=m,
        proposals=np.zeros(2, np.int32),
        joint=i % 3,
        reward=float(i),
        cost=0.1,
        cost_sum=0.2,
        cost_voltage=0.0,
        cost_overload=0.1,
        grid_steps=1,
        next_x=z,
        next_edge_attr=e,
        next_slot_mask=m,
        terminated=False,
        source=source,
    )


def test_replay_buffer_ring_sample_and_state_dict():
    buf = ReplayBuffer(4, 3, 2, 4, 2, 5, 2)
    for i in range(6):
        buf.add(_transition(i, "llm" if i == 5 else "policy"))
    assert len(buf) == 4 and buf.row(1)["source"] == "llm"
    batch = buf.sample(8, np.random.default_rng(0))
    assert batch.x.shape == (8, 3, 2) and batch.slot_mask.dtype == torch.bool
    assert set(batch.reward.tolist()) <= {2.0, 3.0, 4.0, 5.0}
    other = ReplayBuffer(4, 3, 2, 4, 2, 5, 2)
    other.load_state_dict(buf.state_dict())
    assert other.row(1)["reward"] == buf.row(1)["reward"] and other.position == buf.position
    # no kept slots recorded (every mode but noop_configs: keep) is stored as none, not as NaN -> True
    assert not batch.kept_mask.any() and not batch.next_kept_mask.any()
    kept = np.array([False, True, False, False, False])
    row = buf.add(Transition(**{**vars(_transition(6, "policy")), "kept_mask": kept}))
    assert buf.row(row)["kept_mask"].tolist() == kept.tolist() and not buf.row(row)["next_kept_mask"].any()
    older = buf.state_dict()
    del older["data"]["kept_mask"], older["data"]["next_kept_mask"]  # a checkpoint from before them
    other.load_state_dict(older)
    assert not other.data["kept_mask"].any()
