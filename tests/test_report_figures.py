"""report/ draws the step-response figure from the study's saved file alone."""

import numpy as np

from myomorph.report.step_response import plot
from myomorph.studies import step_response


def test_step_response_is_saved_then_drawn_from_the_file(tmp_path):
    responses = [step_response.record(m, duration=0.2) for m in ("torque", "muscle")]
    path = step_response.save(responses, tmp_path / "step_response.npz")
    loaded = step_response.load(path)
    assert [r.morphology for r in loaded] == ["torque", "muscle"]
    for a, b in zip(responses, loaded):
        assert (a.command, a.t_step) == (b.command, b.t_step)
        for key in ("time", "angle", "torque"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
        assert a.summary() == b.summary()
    png = plot(path)
    assert png == tmp_path / "step_response.png" and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
