"""Neighbour search against brute force, and its storage, domain and threading behaviour.

The brute force below uses the same float arithmetic as the search (raw
difference, then one minimum-image correction; squares summed axis by axis),
so the neighbour sets, ``xij`` and ``rij`` are compared *exactly*, including
pairs exactly at the radius (lattice points with a lattice radius).
"""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from sphvortex.core import neighbours
from sphvortex.core.neighbours import NeighbourList, wrap_positions
from sphvortex.errors import ConfigError, SimulationError


def brute_force(xt, xs, radius, box, periodic, skip_self):
    """Mask of pairs with r < radius and the separations, by all-pairs numpy."""
    d = xt[:, None, :] - xs[None, :, :]
    dim = xt.shape[1]
    per = np.broadcast_to(np.asarray(periodic, dtype=bool), (dim,))
    for a in range(dim):
        if per[a]:
            length = float(box[1][a] - box[0][a])
            half = 0.5 * length
            da = d[..., a]
            d[..., a] = np.where(da > half, da - length, np.where(da < -half, da + length, da))
    r2 = d[..., 0] * d[..., 0]
    for a in range(1, dim):
        r2 = r2 + d[..., a] * d[..., a]
    mask = r2 < radius * radius
    if skip_self:
        np.fill_diagonal(mask, False)
    return mask, d, np.sqrt(r2)


def assert_matches_brute(nl, xt, xs, radius, box, periodic, skip_self=False):
    """Same neighbour sets, bitwise-equal xij and rij, CSR consistent."""
    if box is not None and np.any(periodic):
        xt = wrap_positions(xt, box, periodic)
        xs = wrap_positions(xs, box, periodic)
    mask, d, r = brute_force(xt, xs, radius, box, periodic, skip_self)
    assert nl.offsets[0] == 0
    assert np.array_equal(np.diff(nl.offsets), nl.counts)
    assert np.array_equal(nl.counts, mask.sum(axis=1))
    for i in range(xt.shape[0]):
        j = nl[i]
        order = np.argsort(j, kind="stable")
        assert np.array_equal(j[order], np.flatnonzero(mask[i])), f"target {i}"
        rows = slice(nl.offsets[i], nl.offsets[i + 1])
        assert np.array_equal(nl.xij[rows][order], d[i, j[order]])
        assert np.array_equal(nl.rij[rows][order], r[i, j[order]])


# ---- random point sets -----------------------------------------------------
LENGTHS = (1.0, 2.0, 2.5)


@st.composite
def problems(draw, distinct_sources):
    dim = draw(st.sampled_from((1, 2, 2, 3)))
    length = np.array([draw(st.sampled_from(LENGTHS)) for _ in range(dim)])
    periodic = [draw(st.booleans()) for _ in range(dim)]
    box = (np.zeros(dim), length)
    # Lattice coordinates and a lattice radius make exact ties at r == radius
    # and coincident points; wide floats put points outside the box.
    lattice = draw(st.booleans())
    if lattice:
        coord = st.integers(-4, 12).map(lambda k: 0.25 * k)
        radius = draw(st.sampled_from((0.25, 0.5)))
    else:
        coord = st.floats(-1.0, 3.5, allow_nan=False, width=64)
        radius = draw(st.floats(0.02, 0.5))

    def points(n):
        flat = draw(st.lists(coord, min_size=n * dim, max_size=n * dim))
        return np.array(flat, dtype=np.float64).reshape(n, dim)

    xt = points(draw(st.integers(0, 40)))
    xs = points(draw(st.integers(0, 40))) if distinct_sources else None
    return xt, xs, radius, box, periodic


def assert_overflow_flag(nl, capacity, n_sources):
    """One redone search exactly when some target had more than the initial capacity."""
    if capacity is None:
        assert nl.n_overflows in (0, 1)
        return
    initial = max(1, min(capacity, n_sources))
    overflowed = nl.n_targets > 0 and int(nl.counts.max()) > initial
    assert nl.n_overflows == int(overflowed)


# None: estimated from the density; 1 and 3 force the overflow pass often.
CAPACITIES = st.sampled_from((None, 1, 3))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(distinct_sources=False), include_self=st.booleans(), capacity=CAPACITIES)
def test_same_set_matches_brute_force(problem, include_self, capacity):
    xt, _, radius, box, periodic = problem
    nl = NeighbourList(xt, radius, box, periodic, include_self=include_self, capacity=capacity)
    assert_matches_brute(nl, xt, xt, radius, box, periodic, skip_self=not include_self)
    assert_overflow_flag(nl, capacity, xt.shape[0])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=problems(distinct_sources=True), capacity=CAPACITIES)
def test_distinct_sources_match_brute_force(problem, capacity):
    xt, xs, radius, box, periodic = problem
    nl = NeighbourList(xt, radius, box, periodic, sources=xs, capacity=capacity)
    assert nl.n_sources == xs.shape[0]
    assert_matches_brute(nl, xt, xs, radius, box, periodic)
    assert_overflow_flag(nl, capacity, xs.shape[0])


@pytest.fixture
def parallel_always():
    """Run even the smallest searches on the thread pool (normally serial below 512)."""
    saved = neighbours._PARALLEL_MIN_TARGETS
    neighbours._PARALLEL_MIN_TARGETS = 0
    yield
    neighbours._PARALLEL_MIN_TARGETS = saved


@settings(
    max_examples=50,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(problem=problems(distinct_sources=True), capacity=CAPACITIES)
def test_parallel_path_matches_brute_force_on_small_problems(parallel_always, problem, capacity):
    # The random problems above are small enough to take the serial path.
    xt, xs, radius, box, periodic = problem
    nl = NeighbourList(xt, radius, box, periodic, sources=xs, capacity=capacity)
    assert_matches_brute(nl, xt, xs, radius, box, periodic)
    nl = NeighbourList(xt, radius, box, periodic, include_self=False, capacity=capacity)
    assert_matches_brute(nl, xt, xt, radius, box, periodic, skip_self=True)


def test_small_search_restores_the_thread_count(on_threads):
    def run():
        NeighbourList(np.random.default_rng(0).random((10, 2)), 0.3)  # runs on one thread
        return numba.get_num_threads()

    assert on_threads(2, run) == 2


# ---- storage -----------------------------------------------------------------
def jittered_lattice(n_side, dim=2, jitter=0.3, seed=0):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(*[np.arange(n_side)] * dim, indexing="ij"), -1).reshape(-1, dim)
    return (g + 0.5 + jitter * (rng.random(g.shape) - 0.5)) / n_side


def test_overflow_reallocates_and_redoes_the_search():
    x = jittered_lattice(30)
    box = (np.zeros(2), np.ones(2))
    radius = 4.0 / 30
    nl = NeighbourList(x, radius, box, True, capacity=1)
    assert nl.n_overflows == 1
    assert nl.capacity >= nl.counts.max() > 40
    assert_matches_brute(nl, x, x, radius, box, True)
    nl.update(x)
    assert nl.n_overflows == 0


def test_capacity_exactly_full_keeps_every_neighbour():
    # The write-then-maybe-keep scan must not clobber the last kept slot of
    # a row filled to exactly the capacity.
    x = jittered_lattice(20, seed=3)
    box = (np.zeros(2), np.ones(2))
    radius = 3.0 / 20
    maxc = int(NeighbourList(x, radius, box, True).counts.max())
    nl = NeighbourList(x, radius, box, True, capacity=maxc)
    assert nl.n_overflows == 0
    assert_matches_brute(nl, x, x, radius, box, True)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_overflow_with_distinct_sources_and_without_self(dim):
    rng = np.random.default_rng(20 + dim)
    box = (np.zeros(dim), np.ones(dim))
    xt, xs = rng.random((300, dim)), rng.random((500, dim))
    radius = {1: 0.05, 2: 0.15, 3: 0.3}[dim]
    nl = NeighbourList(xt, radius, box, True, sources=xs, capacity=2)
    assert nl.n_overflows == 1 and nl.counts.max() > 2
    assert_matches_brute(nl, xt, xs, radius, box, True)
    nl = NeighbourList(xt, radius, box, False, include_self=False, capacity=1)
    assert nl.n_overflows == 1
    assert_matches_brute(nl, xt, xt, radius, box, False, skip_self=True)


def test_storage_follows_dense_sparse_dense_updates():
    # Grows, shrinks (capacity and pair storage) and grows again; each list
    # must be right, not left over from the previous, larger one.
    box = (np.zeros(2), np.ones(2))
    dense = jittered_lattice(40, seed=12)
    sparse = jittered_lattice(8, seed=13)
    nl = NeighbourList(dense, 0.1, box, True)
    cap_dense = nl.capacity
    for x in (sparse, dense, sparse):
        nl.update(x)
        assert_matches_brute(nl, x, x, 0.1, box, True)
    assert nl.capacity < cap_dense


def test_geometry_false_gives_the_same_indices_and_no_geometry():
    x = jittered_lattice(25, dim=3, seed=14)
    box = (np.zeros(3), np.ones(3))
    full = NeighbourList(x, 0.1, box, (True, False, True))
    bare = NeighbourList(x, 0.1, box, (True, False, True), geometry=False)
    assert np.array_equal(full.offsets, bare.offsets)
    assert np.array_equal(full.indices, bare.indices)
    assert bare.xij.shape == (0, 3) and bare.rij.shape == (0,)


def test_update_reuses_storage_and_tracks_new_positions():
    rng = np.random.default_rng(5)
    box = (np.zeros(2), np.ones(2))
    x1, x2 = rng.random((500, 2)), rng.random((800, 2))
    nl = NeighbourList(x1, 0.08, box, (True, False))
    nl.update(x2)
    assert nl.n_targets == 800
    assert_matches_brute(nl, x2, x2, 0.08, box, (True, False))


# ---- domain ----------------------------------------------------------------
def test_open_box_grows_to_cover_particles_outside_it():
    rng = np.random.default_rng(1)
    x = rng.random((300, 2))
    x[:3] += [5.0, -7.0]  # three strays outside the nominal box
    box = (np.zeros(2), np.ones(2))
    nl = NeighbourList(x, 0.1, box, False)
    assert_matches_brute(nl, x, x, 0.1, box, False)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_targets_outside_the_sources_open_grid(dim):
    # Targets beyond the sources' extent are clipped into the edge cells;
    # those within the radius of the edge must still find their sources.
    rng = np.random.default_rng(30 + dim)
    xs = rng.random((400, dim))
    xt = rng.uniform(-0.3, 1.3, (400, dim))
    xt[:5] = rng.uniform(50.0, 60.0, (5, dim))  # far away: no neighbours
    radius = {1: 0.02, 2: 0.1, 3: 0.2}[dim]
    nl = NeighbourList(xt, radius, sources=xs)
    assert np.array_equal(nl.counts[:5], np.zeros(5))
    outside = np.any((xt < 0.0) | (xt > 1.0), axis=1)
    assert nl.counts[outside].sum() > 0  # the clipped targets that do have some
    assert_matches_brute(nl, xt, xs, radius, None, False)


def test_minimum_image_separation_across_the_boundary():
    box = (np.array([0.0, -1.0]), np.array([1.0, 1.0]))
    x = np.array([[0.01, -0.99], [0.99, 0.98]])
    nl = NeighbourList(x, 0.05, box, True, include_self=False)
    assert list(nl[0]) == [1] and list(nl[1]) == [0]
    np.testing.assert_allclose(nl.xij[0], [0.02, 0.03], rtol=0, atol=1e-15)
    np.testing.assert_allclose(nl.rij[0], np.hypot(0.02, 0.03), rtol=0, atol=1e-15)
    assert np.array_equal(nl.xij[1], -nl.xij[0])
    # Open along y: the same pair is then 1.97 apart, no neighbours.
    assert NeighbourList(x, 0.05, box, (True, False), include_self=False).nnz == 0


def test_wrap_positions_lands_in_the_half_open_box():
    box = ([0.0, -2.0], [1.0, 2.0])
    x = np.array([[-1e-17, 2.0], [3.25, -6.5], [1.0, -2.0], [0.5, 7.0]])
    w = wrap_positions(x, box, True)
    assert np.array_equal(w, [[0.0, -2.0], [0.25, 1.5], [0.0, -2.0], [0.5, -1.0]])
    assert np.array_equal(wrap_positions(x, box, (False, True))[:, 0], x[:, 0])
    assert np.array_equal(wrap_positions(x, None, False), x)


def test_outside_raise_names_the_number_of_particles_lost():
    rng = np.random.default_rng(1)
    x = rng.random((300, 2))
    x[:3, 1] += 2.0  # y open: lost; x periodic: would be wrapped
    x[3, 0] += 2.0
    box = (np.zeros(2), np.ones(2))
    with pytest.raises(SimulationError, match="3 of 300 particles left the domain"):
        NeighbourList(x, 0.1, box, (True, False), outside="raise")


def test_non_finite_positions_raise_with_count():
    x = np.random.default_rng(2).random((50, 2))
    x[[4, 9]] = np.nan
    with pytest.raises(SimulationError, match="2 of 50 particles have non-finite"):
        NeighbourList(x, 0.1)


def test_far_stray_particle_keeps_cell_count_bounded():
    # One particle 1e12 away would ask for ~1e13 cells at the nominal width.
    rng = np.random.default_rng(4)
    x = rng.random((400, 2))
    x[0] = [1e12, -1e12]
    nl = NeighbourList(x, 0.05)
    assert nl.counts[0] == 1  # only itself
    assert_matches_brute(nl, x, x, 0.05, None, False)


def test_periodic_images_give_the_same_lists():
    rng = np.random.default_rng(6)
    box = (np.array([-1.0, 0.0]), np.array([1.0, 3.0]))
    x = box[0] + rng.random((400, 2)) * (box[1] - box[0])
    shifted = x + rng.integers(-3, 4, size=x.shape) * (box[1] - box[0])
    a = NeighbourList(x, 0.3, box, True)
    b = NeighbourList(shifted, 0.3, box, True)
    assert np.array_equal(a.counts, b.counts)
    for i in range(x.shape[0]):
        ia, ib = np.argsort(a[i]), np.argsort(b[i])
        assert np.array_equal(a[i][ia], b[i][ib])
        ra = slice(a.offsets[i], a.offsets[i + 1])
        rb = slice(b.offsets[i], b.offsets[i + 1])
        # Wrapping the shifted copy rounds at the 1e-16 level.
        np.testing.assert_allclose(a.xij[ra][ia], b.xij[rb][ib], rtol=0, atol=1e-12)


@pytest.mark.parametrize("length", [1.0, 1.2, 1.6])
def test_few_periodic_cells_give_no_duplicates(length):
    # radius = L/2 gives 1 or 2 cells along each axis: the 3-cell stencil
    # would visit a cell twice.
    rng = np.random.default_rng(7)
    box = (np.zeros(2), np.full(2, length))
    x = rng.random((60, 2)) * length
    nl = NeighbourList(x, 0.5, box, True)
    for i in range(x.shape[0]):
        assert np.unique(nl[i]).size == nl[i].size
    assert_matches_brute(nl, x, x, 0.5, box, True)


@pytest.mark.parametrize(
    "kwargs, parameter",
    [
        ({"box": ([0, 0, 0], [1, 1, 1])}, "box"),
        ({"box": ([0, 0], [1, 1]), "periodic": [True, False, True]}, "periodic"),
        ({"box": ([0, 0], [0, 1])}, "box"),
        ({"box": ([0, 0], "up")}, "box"),
        ({"periodic": True}, "periodic"),
        ({"outside": "raise"}, "outside"),
        ({"outside": "clip"}, "outside"),
        ({"capacity": 0}, "capacity"),
        ({"sources": np.zeros((3, 2)), "include_self": False}, "include_self"),
        ({"sources": np.zeros((3, 3))}, "sources"),
    ],
)
def test_bad_arguments_raise_config_error_naming_the_parameter(kwargs, parameter):
    x = np.random.default_rng(15).random((20, 2))
    with pytest.raises(ConfigError) as err:
        NeighbourList(x, 0.1, **kwargs)
    assert err.value.parameter == parameter


@pytest.mark.parametrize("radius", [0.0, -1.0, np.inf, np.nan, 1e200])
def test_bad_radius_is_rejected(radius):
    with pytest.raises(ConfigError, match="radius"):
        NeighbourList(np.zeros((3, 2)), radius)


def test_radius_larger_than_the_cloud_finds_all_pairs():
    # The capacity estimate must not overflow for a huge (but squarable) radius.
    x = np.random.default_rng(16).random((50, 3))
    nl = NeighbourList(x, 1e100)
    assert np.array_equal(nl.counts, np.full(50, 50))


def test_radius_longer_than_half_the_period_is_rejected():
    box = (np.zeros(2), np.array([1.0, 4.0]))
    with pytest.raises(ConfigError, match="radius"):
        NeighbourList(np.full((3, 2), 0.5), 0.6, box, (True, False))
    NeighbourList(np.full((3, 2), 0.5), 0.6, box, (False, True))  # open x: allowed


def test_include_self_false_removes_exactly_the_diagonal():
    x = jittered_lattice(15, seed=8)
    x[1] = x[0]  # coincident pair must still see each other
    with_self = NeighbourList(x, 0.2)
    without = NeighbourList(x, 0.2, include_self=False)
    assert np.array_equal(with_self.counts - 1, without.counts)
    assert all(i not in without[i] for i in range(x.shape[0]))
    assert 1 in without[0] and 0 in without[1]


def test_empty_target_and_source_sets():
    x = np.random.default_rng(9).random((10, 2))
    empty = np.empty((0, 2))
    assert NeighbourList(empty, 0.1).nnz == 0
    nl = NeighbourList(x, 0.5, sources=empty)
    assert nl.nnz == 0 and np.array_equal(nl.offsets, np.zeros(11))
    assert NeighbourList(empty, 0.5, sources=x).n_targets == 0


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_sparse_matrix_agrees_with_ckdtree(dim):
    # An independent implementation (scipy) for the same pairs and distances.
    rng = np.random.default_rng(10 + dim)
    n = {1: 3000, 2: 3000, 3: 3000}[dim]
    x = rng.random((n, dim))
    radius = {1: 0.01, 2: 0.05, 3: 0.12}[dim]
    nl = NeighbourList(x, radius, geometry=True)
    tree = cKDTree(x)
    ref = tree.sparse_distance_matrix(tree, radius, output_type="coo_matrix").tocsr()
    ours = nl.to_sparse(nl.rij + 1.0)  # +1: keep the self pairs' zeros
    ref.data += 1.0
    ref.setdiag(1.0)
    ref.sort_indices()
    ours.sort_indices()
    assert ours.nnz == ref.nnz > 10 * n
    assert np.array_equal(ours.indices, ref.indices)
    np.testing.assert_allclose(ours.data, ref.data, rtol=0, atol=1e-15)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("distinct", [False, True], ids=["same", "sources"])
def test_result_is_independent_of_thread_count(dim, distinct, on_threads):
    n_side = {1: 5000, 2: 70, 3: 17}[dim]
    x = jittered_lattice(n_side, dim=dim, jitter=0.9, seed=11)
    xs = jittered_lattice(n_side, dim=dim, jitter=0.9, seed=17) if distinct else None
    box = (np.zeros(dim), np.ones(dim))
    periodic = [True, False, True][:dim]
    radius = 4.0 / n_side

    def run():
        # capacity=8 < ~50 neighbours: the overflow pass runs on both.
        nl = NeighbourList(x, radius, box, periodic, sources=xs, capacity=8)
        assert nl.n_overflows == 1
        return [a.copy() for a in (nl.offsets, nl.indices, nl.xij, nl.rij)]

    results = [on_threads(n, run) for n in (1, 2)]
    for a, b in zip(*results, strict=True):
        assert np.array_equal(a, b)  # same order, bitwise


@pytest.mark.parametrize("spacing", [0.999, 0.9999999, 1.0 - 1e-12])
@pytest.mark.parametrize("offset", [0.0, 0.3, -7.1])
def test_pairs_just_inside_the_radius_across_cells_are_found(spacing, offset):
    # A chain at spacing just below the radius: every pair of consecutive
    # particles straddles cells, which must be at least the radius wide
    # (also after rounding) for both to be found.
    n = 200
    x = (offset + spacing * np.arange(n))[:, None]
    nl = NeighbourList(x, 1.0)
    assert np.array_equal(nl.counts, np.r_[2, np.full(n - 2, 3), 2])
    nl = NeighbourList(x, 1.0, box=([offset - 0.5], [offset - 0.5 + n * spacing]), periodic=True)
    assert np.array_equal(nl.counts, np.full(n, 3))
