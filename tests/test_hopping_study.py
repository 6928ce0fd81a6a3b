"""Hop counting, the random-force evaluation (Fig. 10) and its figure from saved files."""

import json

import numpy as np
import pytest

from myomorph.report.forces import plot_sweep, relative_per_run
from myomorph.studies import hopping

G, DT = 9.81, 0.01


def ballistic(hops=3, v0=1.0, ground=10, tail_air=0):
    """Contact and COM height of hops with take-off speed v0 (flight 2 v0 / g, rise v0^2 / 2g)."""
    n_air = int(round(2 * v0 / G / DT))
    t = np.arange(1, n_air + 1) * DT
    flight = 1.0 + v0 * t - 0.5 * G * t**2
    com, contact = [np.full(ground, 1.0)], [np.ones((ground, 2))]
    for _ in range(hops):
        com += [flight, np.full(ground, 1.0)]
        contact += [np.zeros((n_air, 2)), np.ones((ground, 2))]
    if tail_air:
        com.append(1.0 + v0 * np.arange(1, tail_air + 1) * DT)
        contact.append(np.zeros((tail_air, 2)))
    return np.concatenate(contact), np.concatenate(com)


def test_count_hops_on_ballistic_hops():
    contact, com = ballistic(hops=3)
    assert hopping.count_hops(contact, com) == 3
    assert hopping.count_hops(contact) == 3
    # the rise of a 1 m/s take-off is v0^2 / 2g = 5.1 cm: a 6 cm threshold rejects them all
    assert hopping.count_hops(contact, com, min_rise=0.06) == 0
    assert hopping.count_hops(contact, com, min_rise=0.045) == 3
    # an episode that ends in the air does not count its last flight
    contact, com = ballistic(hops=2, tail_air=15)
    assert hopping.count_hops(contact, com) == 2
    # one foot down is contact: no hop
    contact, com = ballistic(hops=2)
    contact[:, 0] = 1
    assert hopping.count_hops(contact, com) == 0


def test_tipping_with_feet_off_the_floor_is_no_hop():
    contact = np.ones((30, 2))
    contact[10:16] = 0  # 6 steps with both feet up ...
    com = np.concatenate([np.full(10, 1.0), 1.0 - 0.02 * np.arange(1, 21)])  # ... while the COM falls
    assert hopping.count_hops(contact, com) == 0
    assert hopping.count_hops(contact) == 1  # without the COM it looks like a hop
    with pytest.raises(ValueError, match="contact"):
        hopping.count_hops(np.ones(10))


def _zero(obs):
    return np.zeros(4)


def test_force_evaluation_is_reproducible_and_zero_sigma_is_the_plain_env():
    kwargs = dict(sigmas=[0.0, 300.0], episodes=3, seed=5, trace_episodes=2)
    a = hopping.evaluate_forces(_zero, "myomorph/BipedHop-torque-v0", **kwargs)
    b = hopping.evaluate_forces(_zero, "myomorph/BipedHop-torque-v0", **kwargs)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert a["relative"][0] == 1.0
    # sigma 0 is the unwrapped env, episode i reset with seed + i
    env = hopping.make_env("myomorph/BipedHop-torque-v0")
    plain = hopping.rollouts(_zero, env, 3, seed=5)
    np.testing.assert_array_equal(plain.returns, a["returns"][0])
    # pushes happen (p = 0.05 per step) and change the episodes; traces hold resets and pushes
    assert not np.array_equal(a["returns"][1], a["returns"][0])
    assert a["trace1_pushes"].sum() >= 1 and a["trace0_pushes"].sum() == 0
    assert a["trace1_starts"][0] == 0 and a["trace1_starts"][1] == a["trace1_lengths"][0]
    with pytest.raises(ValueError, match="sigma 0"):
        hopping.evaluate_forces(_zero, "myomorph/BipedHop-torque-v0", sigmas=[100.0], episodes=1)


def test_figure_and_table_from_saved_files(tmp_path):
    rng = np.random.default_rng(0)
    expected = {}
    for morph, seed, drop in [("muscle", 1, 0.1), ("muscle", 2, 0.2), ("torque", 1, 0.5)]:
        run = tmp_path / f"{morph}_s{seed}"
        run.mkdir()
        (run / "config.json").write_text(json.dumps({"cell": {"morphology": morph}, "config": {}}))
        returns = np.array([np.full(4, 100.0), np.full(4, 100.0 * (1 - drop))])
        n = 50
        result = {
            "sigmas": np.array([0.0, 100.0]),
            "returns": returns,
            "lengths": np.full((2, 4), 100),
            "hops": np.ones((2, 4)),
            "relative": returns.mean(1) / 100.0,
            "trace_sigmas": np.array([0.0, 100.0]),
        }
        for k in range(2):
            result.update(
                {
                    f"trace{k}_com_height": rng.uniform(0.9, 1.1, n),
                    f"trace{k}_contact": np.ones((n, 2)),
                    f"trace{k}_starts": np.array([0, 25]),
                    f"trace{k}_returns": np.ones(2),
                    f"trace{k}_lengths": np.array([25, 25]),
                    f"trace{k}_pushes": np.zeros(n),
                    f"trace{k}_dt": np.array(0.01),
                }
            )
        hopping.save(result, run / "forces.npz")
        expected.setdefault(morph, []).append(1 - drop)
        assert relative_per_run(hopping.load(run / "forces.npz"))[1] == pytest.approx(1 - drop)
    out = plot_sweep(tmp_path)
    assert out.exists() and out.stat().st_size > 10_000
    table = out.with_suffix(".md").read_text()
    assert "| muscle | 100 | 2 | 0.850 (0.800..0.900) |" in table
    assert "| torque | 100 | 1 | 0.500 (0.500..0.500) |" in table


def test_trace_files_round_trip_and_draw(tmp_path):
    from myomorph.report.hopping import plot_traces

    env = hopping.make_env("myomorph/BipedHop-torque-v0", sigma=200.0)
    trace = hopping.rollouts(_zero, env, 2, seed=1)
    path = hopping.save_trace(
        trace, tmp_path / "a_trace.npz", run="a", env="myomorph/BipedHop-torque-v0", sigma=200.0, hops="0 0"
    )
    back, meta = hopping.load_trace(path)
    np.testing.assert_array_equal(back.com_height, trace.com_height)
    assert back.falls == trace.falls and meta == {
        "run": "a",
        "env": "myomorph/BipedHop-torque-v0",
        "sigma": 200.0,
        "hops": "0 0",
    }
    # the trace's COM is MuJoCo's subtree COM of the root after each step, and episodes are back to back
    assert back.starts.tolist() == [0, int(back.lengths[0])] and back.com_height.size == back.lengths.sum()
    out = plot_traces([path], tmp_path / "t.png")
    assert out.exists() and out.stat().st_size > 5_000
