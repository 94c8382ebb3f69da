r"""Time-series analysis of force histories: shedding frequency, mean and amplitude.

The Strouhal number of a periodic wake is :math:`St = f D / U`; with time in
units of :math:`D/U` it is simply the lift frequency. Raw FFT bins quantise
:math:`f` to :math:`1/T_{window}` (a 10 % error over ten periods), so
:func:`shedding` measures it two independent ways instead:

- **zero crossings**: upward zero crossings of :math:`C_l - \overline{C_l}`
  located by linear interpolation; the period is the mean spacing, fitted by
  least squares over every crossing in the window;
- **sinusoid fit**: a nonlinear least-squares fit of
  :math:`a_0 + a \sin(2\pi f t) + b \cos(2\pi f t)` started from the
  zero-crossing frequency.

Both use only the last ``periods`` full periods of the signal, so the start-up
transient is excluded; the function refuses a window with fewer periods than
requested instead of returning a number that looks trustworthy.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from itertools import pairwise

import numpy as np

from ..errors import ConfigError

__all__ = ["Shedding", "saturated_periods", "shedding", "upward_crossings"]


@dataclass(frozen=True)
class Shedding:
    """Figures of a periodic lift signal over an analysis window.

    Attributes
    ----------
    frequency : float
        From the zero crossings (1 / time unit).
    frequency_fit : float
        From the sinusoid fit.
    periods : int
        Full periods in the window.
    t_start, t_end : float
        The window.
    cl_amplitude : float
        Half the mean peak-to-peak lift over the window's periods.
    cl_rms : float
        Root mean square of the lift fluctuation.
    cd_mean : float or None
        Mean drag over the same window (whole periods), if a drag signal was given.
    """

    frequency: float
    frequency_fit: float
    periods: int
    t_start: float
    t_end: float
    cl_amplitude: float
    cl_rms: float
    cd_mean: float | None = None

    def as_dict(self) -> dict:
        return asdict(self)


def upward_crossings(t: np.ndarray, y: np.ndarray, hysteresis: float = 0.0) -> np.ndarray:
    """Times where ``y`` crosses zero upwards, by linear interpolation between samples.

    With ``hysteresis`` > 0 a crossing counts only once the signal has been
    below ``-hysteresis`` since the last counted one and then reaches
    ``+hysteresis`` (a Schmitt trigger), so noise near zero cannot add
    spurious crossings; the time reported is that of the last upward zero
    crossing before ``+hysteresis`` was reached.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    i = np.nonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    times = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    if hysteresis <= 0.0 or times.size == 0:
        return times
    keep = []
    armed = False
    last = -1  # index into times of the latest zero crossing seen
    below = np.nonzero(y < -hysteresis)[0]
    above = np.nonzero(y > hysteresis)[0]
    events = sorted([(k, -1) for k in below] + [(k, 1) for k in above])
    for k, sign in events:
        if sign < 0:
            armed = True
        elif armed:
            # The last zero crossing before sample k.
            last = np.searchsorted(i, k - 1, side="right") - 1
            if last >= 0:
                keep.append(last)
            armed = False
    return times[np.unique(keep)] if keep else times[:0]


def shedding(t, cl, cd=None, periods: int = 10) -> Shedding:
    """Shedding frequency, lift amplitude and mean drag over the last ``periods`` periods.

    Parameters
    ----------
    t : array_like
        Sample times, increasing.
    cl : array_like
        Lift coefficient samples.
    cd : array_like, optional
        Drag coefficient samples at the same times.
    periods : int
        Number of full periods to analyse (at least 2).

    Raises
    ------
    ConfigError
        If the signal holds fewer than ``periods`` full periods (parameter ``tf``: run longer).
    """
    t = np.asarray(t, dtype=float)
    cl = np.asarray(cl, dtype=float)
    if t.shape != cl.shape or t.ndim != 1:
        raise ConfigError("cl", f"must be a 1D array like t; got shapes {cl.shape} and {t.shape}")
    if periods < 2:
        raise ConfigError("periods", f"got {periods}; allowed: periods >= 2")
    # The mean lift is removed using the second half of the record, where the
    # transient has died out, so the crossings of a biased signal are still found.
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    fluctuation = cl - cl[half].mean()
    crossings = upward_crossings(t, fluctuation, hysteresis=0.3 * fluctuation[half].std())
    if crossings.size < periods + 1:
        raise ConfigError(
            "tf",
            f"the lift holds {max(crossings.size - 1, 0)} full periods; "
            f"{periods} are needed for a Strouhal number: run longer",
        )
    edges = crossings[-(periods + 1) :]
    window = (t >= edges[0]) & (t <= edges[-1])
    tw, yw = t[window], cl[window]
    k = np.arange(edges.size)
    period = np.polyfit(k, edges, 1)[0]
    frequency = 1.0 / period
    frequency_fit = _sinusoid_frequency(tw, yw, frequency)
    peaks = [np.ptp(cl[(t >= a) & (t <= b)]) for a, b in pairwise(edges)]
    mean = _time_mean(tw, yw)
    rms = np.sqrt(_time_mean(tw, (yw - mean) ** 2))
    cd_mean = None
    if cd is not None:
        cd = np.asarray(cd, dtype=float)
        cd_mean = float(_time_mean(tw, cd[window]))
    return Shedding(
        frequency=float(frequency),
        frequency_fit=float(frequency_fit),
        periods=periods,
        t_start=float(edges[0]),
        t_end=float(edges[-1]),
        cl_amplitude=float(0.5 * np.mean(peaks)),
        cl_rms=float(rms),
        cd_mean=cd_mean,
    )


def saturated_periods(t, cl, rel: float = 0.1) -> int:
    r"""Number of trailing full lift periods that belong to a saturated oscillation.

    Counted back from the last full period (between upward crossings of
    :math:`C_l - \overline{C_l}`, found as in :func:`shedding`): a period
    counts while its length and its half peak-to-peak amplitude are both
    within ``rel`` of the last period's. A wake still growing towards its
    limit cycle, or noise about a symmetric wake (irregular spacing), gives
    few such periods, so a Strouhal number measured on it is not one of
    periodic shedding.
    """
    t = np.asarray(t, dtype=float)
    cl = np.asarray(cl, dtype=float)
    if t.size < 4:
        return 0
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    fluctuation = cl - cl[half].mean()
    crossings = upward_crossings(t, fluctuation, hysteresis=0.3 * fluctuation[half].std())
    if crossings.size < 2:
        return 0
    lengths = np.diff(crossings)
    amps = np.array(
        [0.5 * np.ptp(cl[(t >= a) & (t <= b)]) for a, b in pairwise(crossings)], dtype=float
    )
    count = 0
    for length, amp in zip(lengths[::-1], amps[::-1], strict=True):
        if abs(length / lengths[-1] - 1.0) > rel or abs(amp / amps[-1] - 1.0) > rel:
            break
        count += 1
    return count


def _time_mean(t, y):
    # Trapezoidal mean, so uneven sampling (adaptive dt) is weighted correctly.
    return np.trapezoid(y, t) / (t[-1] - t[0])


def _sinusoid_frequency(t, y, f0):
    from scipy.optimize import least_squares

    def residual(p):
        a0, a, b, f = p
        w = 2.0 * np.pi * f * t
        return a0 + a * np.sin(w) + b * np.cos(w) - y

    w0 = 2.0 * np.pi * f0 * t
    basis = np.column_stack([np.ones_like(t), np.sin(w0), np.cos(w0)])
    start = np.linalg.lstsq(basis, y, rcond=None)[0]
    fit = least_squares(residual, [*start, f0], x_scale="jac")
    return fit.x[3]
