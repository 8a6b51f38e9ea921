"""Design numbers from time series: batch-means uncertainty and the pressure-drop frequency."""
import numpy as np
import pytest

from reactor_designer.design import batch_means_half_width, dominant_frequency_Hz


def _ar1(rng, n, phi, mean, sigma):
    """An AR(1) series x_k = mean + phi (x_{k-1} - mean) + e_k, started in its stationary state."""
    e = rng.normal(0.0, sigma, n)
    x = np.empty(n)
    x[0] = mean + e[0] / np.sqrt(1 - phi ** 2)
    for k in range(1, n):
        x[k] = mean + phi * (x[k - 1] - mean) + e[k]
    return x


def test_batch_means_interval_covers_the_true_mean():
    """A correlated series (AR(1), phi = 0.9: correlation time about 10 samples) of known mean:
    the 95 % batch-means interval covers the mean in 88 % to 99 % of 200 trials; the naive
    interval that ignores the correlation (s / sqrt(n)) covers it far less often."""
    rng = np.random.default_rng(12)
    mean, hits, naive = 950.0, 0, 0
    for _ in range(200):
        x = _ar1(rng, 4000, 0.9, mean, 20.0)
        hw = batch_means_half_width(x)
        hits += abs(x.mean() - mean) <= hw
        naive += abs(x.mean() - mean) <= 1.96 * x.std(ddof=1) / np.sqrt(len(x))
    assert 0.88 <= hits / 200 <= 0.99
    assert naive / 200 < 0.7


def test_batch_means_needs_two_batches():
    assert batch_means_half_width([1.0, 2.0, 3.0]) is None
    assert batch_means_half_width([1.0, np.nan, 2.0, 3.0, 4.0]) is not None


def test_dominant_frequency_of_a_noisy_drifting_sine():
    """A 2.3 Hz pressure oscillation with noise and a slow drift, sampled at 20 Hz for 10 s:
    the dominant frequency within a fifth of the 0.1 Hz bin."""
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 10.0, 0.05)
    x = 5000.0 + 40.0 * t + 150.0 * np.sin(2 * np.pi * 2.3 * t + 0.4) + rng.normal(0.0, 60.0, t.size)
    assert dominant_frequency_Hz(t, x) == pytest.approx(2.3, abs=0.02)
    assert dominant_frequency_Hz(t[:5], x[:5]) is None
