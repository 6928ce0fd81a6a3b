"""IQM and stratified bootstrap confidence intervals against hand computations."""

import numpy as np
import pytest

from myomorph.report.stats import iqm, mean_std, stratified_bootstrap_ci


def trim_mean_by_hand(values, proportion=0.25):
    """scipy.stats.trim_mean: drop int(proportion * n) sorted values at each end."""
    values = sorted(values)
    cut = int(proportion * len(values))
    kept = values[cut : len(values) - cut]
    return sum(kept) / len(kept)


@pytest.mark.parametrize(
    "values, expected",
    [
        ([5, 1, 9, 3, 7, 100, -50, 2], (2 + 3 + 5 + 7) / 4),  # n=8: drop 2 at each end
        ([1, 2, 3, 4, 100], (2 + 3 + 4) / 3),  # n=5: drop 1 at each end
        ([4, 1, 3, 2], (2 + 3) / 2),  # n=4: drop 1
        ([3, 1, 2], 2.0),  # n=3: int(0.75) = 0, plain mean
        ([7.5], 7.5),
    ],
)
def test_iqm_by_hand(values, expected):
    assert iqm(np.array(values)) == pytest.approx(expected, abs=1e-12)
    assert trim_mean_by_hand(values) == pytest.approx(expected, abs=1e-12)


def test_iqm_matches_trim_mean_on_random_data():
    rng = np.random.default_rng(3)
    for n in range(1, 30):
        x = rng.standard_cauchy(n)
        assert iqm(x) == pytest.approx(trim_mean_by_hand(list(x)), rel=1e-12, abs=1e-12)
    try:
        from scipy.stats import trim_mean
    except ImportError:
        return
    x = rng.normal(size=(11, 4))
    np.testing.assert_allclose(iqm(x, axis=0), trim_mean(x, 0.25, axis=0))


def test_iqm_along_an_axis():
    x = np.array([[1.0, 10.0], [2.0, 20.0], [3.0, 30.0], [100.0, -5.0]])
    np.testing.assert_allclose(iqm(x, axis=0), [2.5, 15.0])
    np.testing.assert_allclose(iqm(x.T, axis=1), [2.5, 15.0])


def test_mean_std_is_population_std():
    mean, std = mean_std(np.array([1.0, 2.0, 3.0, 4.0]))
    assert mean == 2.5 and std == pytest.approx(np.sqrt(1.25))


def test_bootstrap_ci_equals_a_plain_loop():
    x = np.array([3.1, 0.2, 5.5, 1.7, 2.2, 9.0, 4.4])
    reps, seed = 500, 11
    low, high = stratified_bootstrap_ci(x, iqm, reps=reps, seed=seed)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(x), size=(reps, len(x)))
    stats = [trim_mean_by_hand([x[i] for i in row]) for row in idx]
    assert low == pytest.approx(np.percentile(stats, 2.5))
    assert high == pytest.approx(np.percentile(stats, 97.5))
    assert low <= iqm(x) <= high
    assert (low, high) == stratified_bootstrap_ci(x, iqm, reps=reps, seed=seed)  # seeded


def test_bootstrap_resamples_within_strata():
    # Stratum sizes are kept: the pooled mean of 2 zeros and 6 ones is always 0.75,
    # while an unstratified bootstrap of the same 8 values would vary.
    low, high = stratified_bootstrap_ci([np.zeros(2), np.ones(6)], lambda v, axis: v.mean(axis))
    assert low == high == 0.75
    low, high = stratified_bootstrap_ci([np.r_[np.zeros(2), np.ones(6)]], lambda v, axis: v.mean(axis))
    assert low < 0.75 < high


def test_bootstrap_of_curves_and_constant_data():
    curves = np.array([[1.0, 2.0, 3.0], [1.0, 4.0, 3.0], [1.0, 6.0, 3.0]])
    low, high = stratified_bootstrap_ci(curves, iqm)
    assert low.shape == (3,) and low[0] == high[0] == 1.0 and low[2] == high[2] == 3.0
    assert 2.0 <= low[1] < high[1] <= 6.0


def test_bootstrap_ci_coverage():
    rng = np.random.default_rng(0)
    trials, n = 300, 25
    hits = 0
    for t in range(trials):
        x = rng.normal(1.0, 2.0, size=n)
        low, high = stratified_bootstrap_ci(x, lambda v, axis: v.mean(axis), reps=1000, seed=t)
        hits += low <= 1.0 <= high
    assert 0.88 <= hits / trials <= 0.99
