"""The plotting rules (sphvortex.post.figcheck) catch what they name, and pass a good figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from sphvortex.io.figures import field_colorbar, fixed_scale_if_roundoff
from sphvortex.post import figcheck


def _field(ax):
    x = np.linspace(0, 1, 20)
    return ax.pcolormesh(x, x, np.outer(x, x), shading="auto")


def good():
    fig, (a, b) = plt.subplots(1, 2, figsize=(8, 3))
    a.plot([0, 1, 2], [1, 2, 1.5])
    a.set_xlabel("t [D/U]")
    a.set_ylabel("$C_d$")
    a.set_title("drag")
    field_colorbar(fig, b, _field(b), "ω [U/D]")
    b.set_title("vorticity")
    fig.tight_layout()
    return fig


def test_a_good_figure_passes():
    fig = good()
    assert figcheck.problems(fig) == []
    plt.close(fig)


def _no_ylabel(fig):
    fig.axes[0].set_ylabel("")


def _no_colorbar_label(fig):
    fig.axes[-1].set_ylabel("")


def _unequal(fig):
    fig.axes[1].set_aspect("auto")


def _roundoff(fig):
    fig.axes[0].lines[0].set_ydata([1e-13, -2e-13, 0.0])
    fig.axes[0].relim()
    fig.axes[0].autoscale_view()


def _long_title(fig):
    fig.axes[0].set_title("a title much too long for its panel " * 4)


@pytest.mark.parametrize(
    ("spoil", "expect"),
    [
        (_no_ylabel, "no y label"),
        (_no_colorbar_label, "colorbar has no label"),
        (_unequal, "without equal aspect"),
        (_roundoff, "round-off"),
        (_long_title, "runs off the figure"),
    ],
)
def test_each_rule_catches_its_fault(spoil, expect):
    fig = good()
    spoil(fig)
    found = figcheck.problems(fig, "f.png")
    assert any(expect in p for p in found), found
    plt.close(fig)


def test_a_field_without_colorbar_and_overlapping_titles():
    fig, (a, b) = plt.subplots(1, 2, figsize=(4, 3))
    _field(a)
    a.set_aspect("equal")
    for ax in (a, b):
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.plot([0, 1], [0, 1])
    a.set_title("a long title that spreads to the right")
    b.set_title("another long title to the left")
    found = figcheck.problems(fig)
    assert any("has no colorbar" in p for p in found)
    assert any("overlap" in p or "runs off" in p for p in found)
    plt.close(fig)


def test_a_zero_by_symmetry_line_on_a_fixed_scale_passes():
    fig, ax = plt.subplots()
    ax.plot([0, 1, 2], [1e-13, -1e-13, 2e-13])
    ax.set_xlabel("t [D/U]")
    ax.set_ylabel("$C_l$")
    assert fixed_scale_if_roundoff(ax, [1e-13, -1e-13, 2e-13])
    assert ax.get_ylim() == (-0.1, 0.1)
    fig.tight_layout()
    assert figcheck.problems(fig) == []
    assert not fixed_scale_if_roundoff(ax, [0.0, 0.3])
    # a conserved quantity: its mean, ±1e-3 of it
    assert fixed_scale_if_roundoff(ax, [2.0, 2.0 + 1e-12, 2.0])
    assert ax.get_ylim() == pytest.approx((1.998, 2.002))
    assert not fixed_scale_if_roundoff(ax, [2.0, 2.0 + 1e-6])
    plt.close(fig)


def test_a_label_on_another_panel_is_caught():
    fig, (a, b) = plt.subplots(1, 2, figsize=(6, 3))
    for ax in (a, b):
        ax.plot([0, 1, 2], [0, 1, 0])
        ax.set_xlabel("x [D]")
    a.set_ylabel("y [D]")
    b.set_ylabel("a long label [D]", labelpad=60)
    found = figcheck.problems(fig)
    assert any("lies on another panel" in p for p in found), found
    plt.close(fig)
