import numpy as np
import pytest

from magrid.config import EpisodeSpec, RewardConfig
from magrid.grid.make import make_env, reset_episode
from magrid.grid.reward import PaperReward, loading_term, normalised_reward, raw_reward


def test_loading_term_is_a_smooth_maximum():
    rho = np.array([0.2, 0.3, 0.9])
    assert rho.mean() < loading_term(rho) < rho.max()
    assert loading_term(np.full(5, 0.3)) == pytest.approx(0.3)
    assert loading_term(np.array([])) == 0.0


def test_normalised_reward_falls_with_loading_and_stays_in_unit_range():
    cfg = RewardConfig()
    p = np.array([10.0, 20.0])
    calm = normalised_reward(np.full(4, 0.3), p, p, np.array([50.0, 50.0]), 5 / 60, cfg)
    stressed = normalised_reward(np.array([0.3, 0.3, 0.3, 0.99]), p, p, np.array([50.0, 50.0]), 5 / 60, cfg)
    overloaded = normalised_reward(np.full(4, 1.4), p, p, np.array([50.0, 50.0]), 5 / 60, cfg)
    assert calm == pytest.approx(0.7)
    assert 0 < stressed < 0.3 < calm
    assert overloaded == 0.0


def test_tracking_deviation_lowers_the_reward():
    cfg = RewardConfig(tracking_penalty=10.0)
    rho = np.full(4, 0.3)
    pmax = np.array([50.0, 50.0])
    on_schedule = normalised_reward(rho, np.array([10.0, 20.0]), np.array([10.0, 20.0]), pmax, 1.0, cfg)
    off = normalised_reward(rho, np.array([20.0, 20.0]), np.array([10.0, 20.0]), pmax, 1.0, cfg)
    assert off == pytest.approx(on_schedule - 10.0 * 0.5 * (10 / 50) ** 2)


def test_raw_reward_is_the_literal_equation():
    assert raw_reward(np.array([0.5, 0.5]), np.array([1.0]), np.array([0.0]), 0.5, 2.0) == pytest.approx(-2.0)


def test_paper_reward_inside_grid2op_episode():
    env = make_env("ieee14", reward_class=PaperReward)
    obs = reset_episode(env, EpisodeSpec(chronic="0000"), seed=0)
    rewards = []
    for _ in range(20):
        obs, reward, _done, _ = env.step(env.action_space({}))
        rewards.append(reward)
        expected = 1 - min(loading_term(obs.rho), 1.0)
        assert reward == pytest.approx(expected, abs=0.02)
    assert all(0 <= r <= 1 for r in rewards)
    env.close()
