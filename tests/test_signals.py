"""Strouhal analysis on signals with known frequency, amplitude and mean."""

from __future__ import annotations

import numpy as np
import pytest

from sphvortex import ConfigError
from sphvortex.core.signals import shedding, upward_crossings


def _wake(t, f=0.182, amp=0.35, cd0=1.33, transient=20.0):
    # A growing oscillation that saturates, like a wake leaving its symmetric state,
    # plus drag at twice the frequency, as shedding from both sides gives.
    envelope = 1.0 - np.exp(-t / transient * 3)
    cl = amp * envelope * np.sin(2 * np.pi * f * t + 0.3) + 0.01
    cd = cd0 + 0.05 * envelope * np.sin(4 * np.pi * f * t)
    return cl, cd


def test_crossings_are_exact_for_a_linear_signal():
    t = np.linspace(0, 1, 11)
    assert upward_crossings(t, t - 0.437) == pytest.approx([0.437], abs=1e-14)


@pytest.mark.parametrize("dt", [0.01, 0.05, 0.13])
def test_shedding_recovers_frequency_amplitude_and_mean(dt):
    # Uneven sampling, as an adaptive time step gives.
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.5 * dt, 1.5 * dt, int(200 / dt)))
    cl, cd = _wake(t)
    s = shedding(t, cl, cd, periods=10)
    assert s.frequency == pytest.approx(0.182, rel=2e-4)
    assert s.frequency_fit == pytest.approx(0.182, rel=2e-4)
    # The peak-to-peak amplitude is sampled: it is low by at most 1 - cos(pi f dt).
    assert s.cl_amplitude == pytest.approx(0.35, rel=1 - np.cos(np.pi * 0.182 * 1.5 * dt) + 1e-3)
    assert s.cl_rms == pytest.approx(0.35 / np.sqrt(2), rel=2e-3)
    assert s.cd_mean == pytest.approx(1.33, abs=2e-4)
    assert s.t_end - s.t_start == pytest.approx(10 / 0.182, rel=1e-3)


def test_noise_leaves_the_fit_within_its_standard_error():
    rng = np.random.default_rng(2)
    t = np.arange(0, 300, 0.02)
    cl, _ = _wake(t)
    s = shedding(t, cl + rng.normal(0, 0.01, t.size), periods=20)
    assert s.frequency_fit == pytest.approx(0.182, rel=1e-3)
    assert s.frequency == pytest.approx(0.182, rel=3e-3)


def test_too_short_a_record_names_tf():
    t = np.arange(0, 30, 0.01)
    cl, _ = _wake(t)
    with pytest.raises(ConfigError, match="tf: the lift holds") as err:
        shedding(t, cl, periods=10)
    assert err.value.parameter == "tf"


def test_periods_must_be_at_least_two():
    t = np.arange(0, 30, 0.01)
    with pytest.raises(ConfigError, match="periods"):
        shedding(t, np.sin(t), periods=1)
