"""What every figure the package writes must have: labels, colorbars, room for its titles.

:func:`problems` inspects a matplotlib figure just before it is saved and
lists what a reader would miss on a slide:

* an axes that shows data without an x or y label (a unit belongs in the
  label, e.g. ``"x [D]"``);
* a field (image, mesh, filled contours, or a scatter coloured by a value)
  without a colorbar, or with a colorbar without a label;
* a field whose axes do not have equal aspect (a circle drawn as an ellipse);
* a title or axis label that leaves the figure or runs into another axes'
  title (drawn with the figure's own renderer);
* a line whose y range is pure round-off (a quantity that is zero by
  symmetry autoscaled to 1e-12 looks like a signal).

The test suite calls it on every figure any test saves (the hook of
:func:`sphvortex.io.atomic.save_figure`), so a plot that breaks one of these
rules fails the test that draws it.
"""

from __future__ import annotations

import itertools

import numpy as np

#: a y range below this fraction of the largest |y| of the lines, and below
#: ROUNDOFF_ABS, is drawn as noise
ROUNDOFF_ABS = 1e-9


def _is_colorbar(ax) -> bool:
    return hasattr(ax, "_colorbar") or getattr(ax, "_colorbar_info", None) is not None


def _colorbar_axes(fig) -> set:
    out = set()
    for ax in fig.axes:
        for m in _mappables(ax):
            cb = getattr(m, "colorbar", None)
            if cb is not None:
                out.add(cb.ax)
    return out


def _mappables(ax) -> list:
    """Artists that colour by a value through a colormap."""
    from matplotlib.collections import Collection
    from matplotlib.image import AxesImage

    found = list(ax.images)
    for c in ax.collections:
        if isinstance(c, Collection) and c.get_array() is not None and c.get_cmap() is not None:
            found.append(c)
    # a contour set registers itself once, its paths as one collection (matplotlib >= 3.8)
    return [m for m in found if isinstance(m, AxesImage | Collection)]


def _same_scale(a, b) -> bool:
    return a.get_cmap().name == b.get_cmap().name and tuple(a.get_clim()) == tuple(b.get_clim())


def _shows_data(ax) -> bool:
    return bool(ax.lines or ax.collections or ax.images or ax.patches or ax.containers)


def _label(text) -> str:
    return text.strip() if isinstance(text, str) else ""


def problems(fig, name: str = "figure") -> list[str]:
    """Everything :mod:`this module <sphvortex.post.figcheck>` asks that ``fig`` lacks.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, complete, as it is about to be saved.
    name : str
        How to call it in the messages (e.g. its file name).

    Returns
    -------
    list of str
        One line per problem, naming the axes by its title; empty if none.
    """
    out: list[str] = []
    cbars = _colorbar_axes(fig)
    shared = [
        m for ax in fig.axes for m in _mappables(ax) if getattr(m, "colorbar", None) is not None
    ]
    for i, ax in enumerate(fig.axes):
        if ax in cbars or _is_colorbar(ax) or not ax.get_visible() or not ax.axison:
            continue
        if not _shows_data(ax):
            continue
        where = f"{name}: axes {i} ({ax.get_title() or 'untitled'!r})"
        if ax.name == "polar":
            pass
        elif ax.name == "3d":
            pass
        else:
            # panels stacked on a shared axis carry its label once
            xs = ax.get_shared_x_axes().get_siblings(ax)
            ys = ax.get_shared_y_axes().get_siblings(ax)
            if not any(_label(a.get_xlabel()) for a in xs):
                out.append(f"{where} has no x label")
            if not any(_label(a.get_ylabel()) for a in ys):
                out.append(f"{where} has no y label")
        maps = _mappables(ax)
        for m in maps:
            cb = getattr(m, "colorbar", None)
            if cb is None:
                # contour lines over a filled field, or panels on one scale, share a colorbar
                if any(_same_scale(m, o) for o in shared):
                    continue
                out.append(f"{where}: a coloured field ({type(m).__name__}) has no colorbar")
            elif not _label(cb.ax.get_ylabel()) and not _label(cb.ax.get_xlabel()):
                out.append(f"{where}: its colorbar has no label")
        if maps and ax.name == "rectilinear":
            aspect = ax.get_aspect()
            if not (aspect == "equal" or (isinstance(aspect, float) and abs(aspect - 1) < 1e-12)):
                out.append(f"{where}: a field drawn without equal aspect ({aspect!r})")
        out += _roundoff_lines(ax, where)
    out += _overlaps(fig, name)
    return out


def _roundoff_lines(ax, where: str) -> list[str]:
    ys = [np.asarray(ln.get_ydata(), dtype=float) for ln in ax.lines]
    ys = [y[np.isfinite(y)] for y in ys if np.size(y) > 2]
    ys = [y for y in ys if y.size > 2]
    if not ys or ax.get_autoscaley_on() is False:
        return []
    lo, hi = ax.get_ylim()
    span = abs(hi - lo)
    if 0.0 < span < ROUNDOFF_ABS and max(float(np.max(np.abs(y))) for y in ys) < ROUNDOFF_ABS:
        return [f"{where}: y range {span:.1e} is round-off; plot it on a fixed scale"]
    return []


def _overlaps(fig, name: str) -> list[str]:
    # layout only: the text extents need no rasterized image (savefig draws it)
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    fb = fig.bbox
    boxes = []
    out = []
    texts = [t for t in fig.texts if t.get_text().strip()]
    if fig._suptitle is not None and fig._suptitle.get_text().strip():
        texts.append(fig._suptitle)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for t in (ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label):
            if t.get_visible() and t.get_text().strip():
                texts.append(t)
    for t in texts:
        bb = t.get_window_extent(renderer)
        # a pixel of tolerance for anti-aliasing
        if bb.x0 < fb.x0 - 1 or bb.x1 > fb.x1 + 1 or bb.y0 < fb.y0 - 1 or bb.y1 > fb.y1 + 1:
            out.append(f"{name}: text {t.get_text()!r} runs off the figure")
        boxes.append((t, bb))
    titles = [
        (t, bb) for t, bb in boxes if t.get_text().strip() and t in {a.title for a in fig.axes}
    ]
    for (t1, b1), (t2, b2) in itertools.combinations(titles + _suptitle(fig, renderer), 2):
        if b1.overlaps(b2):
            out.append(f"{name}: titles {t1.get_text()!r} and {t2.get_text()!r} overlap")
    # an axis label must not sit on another panel (its frame)
    frames = [(a, a.get_window_extent(renderer)) for a in fig.axes if a.get_visible() and a.axison]
    for a in fig.axes:
        for lab in (a.xaxis.label, a.yaxis.label):
            if not (lab.get_visible() and lab.get_text().strip()):
                continue
            bb = lab.get_window_extent(renderer)
            for other, fr in frames:
                if other is not a and bb.overlaps(fr) and other not in _colorbar_axes(fig):
                    out.append(f"{name}: label {lab.get_text()!r} lies on another panel")
                    break
    return out


def _suptitle(fig, renderer) -> list:
    st = fig._suptitle
    if st is None or not st.get_text().strip():
        return []
    return [(st, st.get_window_extent(renderer))]
