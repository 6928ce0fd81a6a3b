"""Learning check: MPO solves Gymnasium's Pendulum-v1 within 30k env steps (slow), also with the
target critic's sampled evaluations in bfloat16 (``MPOConfig.target_precision``)."""

import time

import pytest
import torch

from myomorph.rl import evaluate, pendulum_config, train
from myomorph.rl.logger import read_log

torch.set_num_threads(1)


@pytest.mark.slow
@pytest.mark.timeout(1800)  # about 5 min on a free core; more on a shared machine
@pytest.mark.parametrize("target_precision", ["float32", "bfloat16"])
def test_mpo_solves_pendulum_within_30k_steps(tmp_path, request, target_precision):
    # pyproject's addopts does not deselect slow tests, so skip unless asked for (-m slow).
    if "slow" not in (request.config.getoption("markexpr") or "") or "not slow" in (
        request.config.getoption("markexpr") or ""
    ):
        pytest.skip("slow learning check (about 5 min); run with -m slow")
    start = time.perf_counter()
    result = train(
        "Pendulum-v1",
        pendulum_config(target_precision=target_precision),
        steps=30_000,
        seed=0,
        out_dir=tmp_path,
        test_episodes=10,
        epoch_steps=2_000,
        verbose=True,
    )
    wall = time.perf_counter() - start
    rows = read_log(tmp_path / "metrics.csv")
    solved_at = next((int(r["step"]) for r in rows if float(r["test_return_mean"]) > -300), None)
    print(
        f"\nPendulum-v1 ({target_precision}): final test return {result['test_return_mean']:.1f} +- "
        f"{result['test_return_std']:.1f} (10 episodes), first epoch above -300 at "
        f"{solved_at} steps, wall time {wall:.0f} s"
    )
    assert result["steps"] == 30_000
    assert result["test_return_mean"] > -300
    assert evaluate(tmp_path, episodes=10, seed=123)["score"] > -300
