"""The tau_max matching studies' replay: the peak joint torque of a replayed control sequence."""

import numpy as np

from myomorph.envs.domains import arm_hill
from myomorph.studies.tau_max import replay_peak


def test_replay_peak_of_a_full_torque_command_is_the_torque_limit():
    controls = np.ones((10, 2))
    controls[3] = [-1.0, 0.5]  # the peak is of |torque|, whatever the sign
    np.testing.assert_allclose(replay_peak("ArmHillSmoothReach", controls, morphology="torque"), arm_hill.TAU_MAX)


def test_replay_peak_of_zero_stimulation_is_the_passive_torque_only():
    peak = replay_peak("ArmHillSmoothReach", np.zeros((10, 6)))
    assert np.all(peak < 0.1 * np.asarray(arm_hill.TAU_MAX))  # the relaxed arm hangs (issue 9)


def test_generation_progress_prints_the_generation_best_cost_and_eta():
    import io
    from types import SimpleNamespace

    from myomorph.progress import generation_progress

    out = io.StringIO()
    callback = generation_progress("FullBodySquat seed 1", 30, stream=out)
    callback(SimpleNamespace(generation=3, best_cost=104.5), {})
    line = out.getvalue()
    assert line.startswith("FullBodySquat seed 1: generation 3/30, best cost 104.5,") and "ETA 0:" in line
