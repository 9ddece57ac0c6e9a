"""The single-agent gymnasium view: env_checker, union action space, cost in info."""

import numpy as np
from gymnasium.utils.env_checker import check_env

import magrid


def test_passes_gymnasium_env_checker():
    env = magrid.make_gym_env("ieee14", max_steps=40, skip_safe_steps=False)
    check_env(env, skip_render_check=True)
    env.close()


def test_union_actions_cost_and_mask_in_info():
    env = magrid.make_gym_env("ieee14", max_steps=30, skip_safe_steps=False)
    obs, info = env.reset(seed=0)
    assert env.action_space.n == 1 + env.parallel.action_sets.total_configs
    mask = info["action_mask"]
    assert mask.shape == (env.action_space.n,) and mask[0]
    legal = int(np.flatnonzero(mask)[1])
    obs, reward, _terminated, _truncated, info = env.step(legal)
    assert 0.0 <= reward <= 1.0 and env.observation_space.contains(obs)
    assert {"cost", "cost_voltage", "cost_overload"} <= set(info) and info["refused"] == ""
    assert sum(info["joint_executed"].values()) > 0
    _, _, _, _, info = env.step(env.action_space.n + 3)
    assert "outside" in info["refused"] and info["joint_executed"] == {}
    env.close()
