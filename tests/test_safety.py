import numpy as np
import pytest

from magrid.config import SafetyConfig, VoltageBand
from magrid.grid.actions import KEEP, load_action_sets
from magrid.grid.make import reset_episode
from magrid.grid.safety import Indicators, MetricAccumulator, SafetyModel, safety_cost_metric
from magrid.grid.screening import ForecastGrid


@pytest.fixture()
def obs14(env14, grid14):
    return reset_episode(env14, grid14.splits.eval[0], seed=0)


def test_every_energised_bus_has_a_per_unit_voltage(env14, grid14, obs14):
    model = SafetyModel(env14, grid14.voltage_band)
    v_pu, subs = model.bus_voltages_pu(obs14)
    # reference topology: one energised bus per substation
    assert sorted(subs.tolist()) == list(range(env14.n_sub))
    assert np.all((v_pu > 0.9) & (v_pu < 1.2))


def test_bus_voltage_matches_the_elements_on_it(env14, grid14, obs14):
    model = SafetyModel(env14, grid14.voltage_band)
    v_pu, subs = model.bus_voltages_pu(obs14)
    sub = int(env14.load_to_subid[0])
    expected = obs14.load_v[0] / model.sub_kv[sub]
    assert v_pu[list(subs).index(sub)] == pytest.approx(expected, rel=1e-5)


def test_split_substation_counts_two_buses(env14, grid14, obs14):
    model = SafetyModel(env14, grid14.voltage_band)
    sub_id = 1  # five elements
    vector = np.array([1, 1, 2, 2, 2, 1][: env14.sub_info[sub_id]])
    obs, _, done, _ = env14.step(env14.action_space({"set_bus": {"substations_id": [(sub_id, vector)]}}))
    assert not done
    _, subs = model.bus_voltages_pu(obs)
    assert (subs == sub_id).sum() == 2
    assert len(subs) == env14.n_sub + 1


def test_cost_combines_fractions_with_weights(env14, obs14):
    everything_out = SafetyModel(env14, VoltageBand(low=1.5, high=2.0), SafetyConfig(a_v=0.9, a_l=0.1))
    ind = everything_out.indicators(obs14)
    assert ind.cost_voltage == 1.0 and ind.any_voltage_violation
    assert ind.cost == pytest.approx(0.9 * 1.0 + 0.1 * ind.cost_overload)
    nothing_out = SafetyModel(env14, VoltageBand(low=0.5, high=2.0))
    assert nothing_out.indicators(obs14).cost_voltage == 0.0


def test_overload_fraction_counts_lines_over_their_limit(env14, obs14):
    model = SafetyModel(env14, VoltageBand(low=0.5, high=2.0))
    ind = model.indicators(obs14)
    assert ind.cost_overload == pytest.approx(np.mean(obs14.rho > 1))
    assert ind.max_rho == pytest.approx(obs14.rho.max())


def test_metric_accumulator_rates_and_safety_cost():
    acc = MetricAccumulator(episode_length=10)
    ok = Indicators(0.0, 0.0, 0.0, False, False, 0.5)
    over = Indicators(0.0, 0.1, 0.01, True, False, 1.2)
    volt = Indicators(0.2, 0.0, 0.18, False, True, 0.7)
    for ind in (ok, over, volt, over):
        acc.add(0.5, ind, decision_seconds=0.001)
    acc.add(0.0, None)  # game over
    s = acc.summary()
    assert s["survival_steps"] == 5 and s["episode_length"] == 10
    assert s["reward"] == pytest.approx(2.0)
    assert s["overload_rate"] == pytest.approx(50.0)
    assert s["voltage_violation_rate"] == pytest.approx(25.0)
    assert s["safety_cost"] == pytest.approx(0.9 * 50 + 0.1 * 25)
    assert s["decision_ms"] == pytest.approx(0.8)


def test_safety_cost_metric_is_the_papers():
    assert safety_cost_metric(1.0, 10.0) == pytest.approx(1.9)


def test_many_indicators_are_each_states_indicators_bit_for_bit(env14, grid14, obs14):
    """The batched indicators (the shield's candidates) equal one call per state, on states with
    split substations, overloads and buses out of band (a band narrowed so that some fall out)."""
    sets = load_action_sets(env14, "ieee14")
    model = SafetyModel(env14, VoltageBand(low=1.0, high=1.06), SafetyConfig())
    original = np.array(env14.get_thermal_limit())
    env14.set_thermal_limit(0.7 * original)  # some candidates overload lines, some do not
    try:
        obs, *_ = env14.step(env14.action_space({}))
        forecast = ForecastGrid(obs, env14.action_space)
        states = [obs, forecast.keep] + [
            forecast.candidate(sets, sub_id, int(index))
            for sub_id in sets.sub_ids
            for index in np.flatnonzero(sets.legal_mask(obs, sub_id))
            if index != KEEP
        ]
        states = [s for s in states if s is not None]
        many = model.many_indicators(states)
        single = [model.indicators(s) for s in states]
    finally:
        env14.set_thermal_limit(original)
    assert many == single and len(many) > 30
    assert len({i.cost_voltage for i in many}) > 3 and len({i.cost_overload for i in many}) > 2
    assert any(i.any_overload for i in many) and not all(i.any_overload for i in many)
    assert model.many_indicators([]) == []
