"""``myomorph play RUN --video`` writes an MP4 with imageio-ffmpeg from the env's own camera
(headless with MUJOCO_GL=egl); checked on the Biped's tracking camera with a fixed policy."""

import os
import subprocess
import sys
import textwrap

import pytest

import myomorph

SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    import imageio.v2 as imageio
    import myomorph  # noqa: F401
    from myomorph.rl.play import record_video, renderer_problem
    env = "myomorph/BipedHop-torque-v0"
    problem = renderer_problem(env)
    if problem:
        print("SKIP", problem)
        sys.exit(0)
    out = record_video(lambda obs: np.zeros(4), env, {}, sys.argv[1], seed=0)
    first = last = None
    n = 0
    for frame in imageio.get_reader(out + "/episode.mp4"):
        first = frame if first is None else first
        last, n = frame, n + 1
    print("FRAMES", n, first.shape, float(np.abs(first.astype(float) - last).mean()))
""")


def test_video_of_a_falling_biped(tmp_path):
    src = os.path.dirname(os.path.dirname(myomorph.__file__))  # this checkout's src/, not an installed copy
    env = dict(
        os.environ,
        MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"),
        PYTHONPATH=os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]),
    )
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(tmp_path / "video")], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    if proc.stdout.startswith("SKIP"):
        pytest.skip(proc.stdout)
    _, n, *rest = proc.stdout.split()
    # zero torque: the biped folds and the episode ends within a second; one frame per control
    # step plus the reset frame, each 480 x 640, and the last differs from the first
    assert 2 < int(n) <= 101
    assert "(480, 640, 3)" in proc.stdout
    assert float(rest[-1]) > 1.0
