"""myomorph.envs.mujoco_lib: the bindings' libmujoco, and MuJoCo's profiling timers off."""

from __future__ import annotations

import threading

import mujoco
import numpy as np
import pytest

from myomorph.envs import make_env
from myomorph.envs.batch import EnvLoop, make_simulator
from myomorph.envs.mujoco_lib import _time_callback, mujoco_library, timers_off

XML = """<mujoco><worldbody><body><joint type="hinge"/><geom size=".1" mass="1"/></body></worldbody></mujoco>"""


def step_time(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[float, int]:
    mujoco.mj_resetData(model, data)
    mujoco.mj_step(model, data, nstep=20)
    timer = data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)]
    return float(timer.duration), int(timer.number)


def test_library_is_the_one_the_bindings_loaded():
    lib = mujoco_library()
    if lib is None:
        pytest.skip("libmujoco not found next to the bindings")
    lib.mj_version.restype = int
    assert lib.mj_version() == mujoco.mj_version()


def test_timers_off_stops_the_timer_callback_and_restores_it():
    if _time_callback() is None or _time_callback().value is None:
        pytest.skip("no mjcb_time set by these bindings: nothing to turn off")
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    saved = _time_callback().value
    assert step_time(model, data)[0] > 0.0  # the bindings' clock runs
    with timers_off():
        with timers_off():  # nested: still off, and the outer block restores
            assert step_time(model, data) == (0.0, 20)  # counted, not timed
        assert _time_callback().value is None
        assert step_time(model, data)[0] == 0.0
    assert _time_callback().value == saved
    assert step_time(model, data)[0] > 0.0


def test_timers_off_from_several_threads_restores_once_all_end():
    if _time_callback() is None or _time_callback().value is None:
        pytest.skip("no mjcb_time set by these bindings")
    saved = _time_callback().value
    inside, leave = threading.Barrier(3), threading.Event()

    def work():
        with timers_off():
            inside.wait()
            leave.wait()

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    inside.wait()
    assert _time_callback().value is None
    leave.set()
    for t in threads:
        t.join()
    assert _time_callback().value == saved


@pytest.mark.parametrize("morphology", ["muscle", "torque"])
def test_simulators_without_timers_equal_the_env_loop_with_them(morphology):
    """The batch simulators run with the timers off, env.step with them on: the same numbers."""
    args = {"task": "ArmHillSmoothReach", "morphology": morphology}
    sim = make_simulator(args, seed=2, workers=2)
    try:
        n = sim.env.action_space.shape[0]
        u = np.random.default_rng(0).uniform(0.0, 1.0, (3, 15, n))
        got = sim.simulate(u)
        want = EnvLoop(make_env(**args), seed=2).simulate(u)
        for field in ("qpos", "qvel", "sensordata", "diverged"):
            np.testing.assert_array_equal(getattr(got, field), getattr(want, field), err_msg=field)
    finally:
        sim.close()
