"""The rank helpers of ``sphvortex.core.parallel`` (no MPI needed)."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphvortex.core.parallel import (
    SERIAL,
    PrangeLoop,
    map_range,
    map_rows,
    partition,
    prange_loop,
    rows_of,
)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(0.0, 1e6, allow_nan=False), min_size=0, max_size=300),
    st.integers(1, 9),
)
def test_partition_is_contiguous_complete_and_balanced(weights, size):
    w = np.array(weights)
    b = partition(w, size)
    assert len(b) == size + 1 and b[0] == 0 and b[-1] == len(w)
    assert np.all(np.diff(b) >= 0)
    total = w.sum()
    if total > 0 and size > 1:
        # each piece carries at most its fair share plus one element
        for r in range(size):
            assert w[b[r] : b[r + 1]].sum() <= total / size + w.max() * (1 + 1e-12) + 1e-9 * total


def test_partition_of_uniform_rows_is_even():
    assert list(partition(np.ones(10), 3)) == [0, 4, 7, 10]
    lo, hi, counts = rows_of(SERIAL, 17)
    assert (lo, hi, list(counts)) == (0, 17, [17])


@prange_loop(chunksize=8)
def _cubes(x, out):
    for i in nb.prange(x.shape[0]):
        s = 0.0
        for j in range(x.shape[0]):
            s += (x[i] - x[j]) ** 3
        out[i] = s


def test_prange_loop_compiles_a_threaded_and_a_serial_twin_with_the_same_bits():
    assert isinstance(_cubes, PrangeLoop)
    assert _cubes.parallel.targetoptions.get("parallel") is True
    assert not _cubes.serial.targetoptions.get("parallel")
    # numba's cache does not key on the options: the twins need their own entries
    names = {f._cache._cache_file._index_name for f in (_cubes.parallel, _cubes.serial)}
    assert len(names) == 2
    x = np.random.default_rng(0).random(300)
    out = [np.empty(300), np.empty(300)]
    _cubes(True, x, out[0])
    _cubes(False, x, out[1])
    assert np.array_equal(out[0], out[1])


def test_serial_map_rows_is_the_function():
    x = np.arange(12.0).reshape(6, 2)
    assert np.array_equal(map_rows(SERIAL, lambda a: 2 * a, x), 2 * x)
    assert SERIAL.bcast(5) == 5 and SERIAL.allreduce_max(3.0) == 3.0


class _OneOfRanks:
    """Rank ``rank`` of ``size``, whose gather returns its own block (for checking shares)."""

    def __init__(self, rank, size):
        self.rank, self.size = rank, size

    def allgather_rows(self, block, counts):
        assert len(block) == counts[self.rank]
        return block


@pytest.mark.parametrize("size", [2, 3])
def test_rank_shares_of_map_rows_and_map_range_tile_the_serial_result(size):
    x = np.arange(22.0).reshape(11, 2)
    w = np.arange(1.0, 12.0)

    def ranged(lo, hi):
        return 3 * x[lo:hi]

    rows = [map_rows(_OneOfRanks(r, size), lambda a: 3 * a, x, w) for r in range(size)]
    ranges = [map_range(_OneOfRanks(r, size), ranged, len(x), w) for r in range(size)]
    for shares in (rows, ranges):
        assert np.array_equal(np.concatenate(shares), 3 * x)
    # the same weighted split for both
    assert [len(a) for a in rows] == [len(a) for a in ranges] == list(np.diff(partition(w, size)))
    assert np.array_equal(map_range(None, ranged, len(x)), 3 * x)
    assert np.array_equal(map_rows(None, lambda a: 3 * a, x), 3 * x)


def test_launcher_detection_needs_several_ranks():
    from sphvortex.core.parallel import launched_by_mpi, ranks_on_this_node

    assert launched_by_mpi({}) is False
    assert launched_by_mpi({"PMI_SIZE": "2"}) is True
    assert launched_by_mpi({"OMPI_COMM_WORLD_SIZE": "3"}) is True
    # a one-task srun (or a PMIx shell) is a serial run: it must not need mpi4py
    assert launched_by_mpi({"SLURM_STEP_NUM_TASKS": "1", "PMIX_RANK": "0"}) is False
    assert ranks_on_this_node({"MPI_LOCALNRANKS": "2"}) == 2
    assert ranks_on_this_node({"SLURM_STEP_TASKS_PER_NODE": "4(x2)"}) == 4


def test_slab_halo_budget_rebuilds_early_and_stops_past_the_skin():
    from sphvortex.errors import SimulationError
    from sphvortex.sph import Domain
    from sphvortex.sph.decomposition import SlabDecomposition

    rng = np.random.default_rng(4)
    n = 200
    state = {
        "x": rng.random((n, 2)),
        "okey": np.arange(n, dtype=np.int64),
        "id": rng.permutation(n).astype(np.int64),
    }
    dc = SlabDecomposition(SERIAL, Domain([0, 0], [1, 1], periodic=True), width=0.1, skin=0.02)
    local = dc.split(state)
    assert dc.n_global == n and dc.owned.all()
    # local rows in the order key, whatever order they came in
    assert np.array_equal(local["okey"], np.arange(n))
    x = local["x"]
    # moved 0.001 this step: 0.001 + 1.5 * 0.001 < skin / 2, keep the halo
    assert not dc.needs_rebuild(x + 0.001 / np.sqrt(2), x)
    # 0.005 + 1.5 * 0.005 > 0.01: the next step could pass skin / 2
    assert dc.needs_rebuild(x + 0.005 / np.sqrt(2), x)
    with pytest.raises(SimulationError, match="more than the Verlet skin"):
        dc.needs_rebuild(x + 0.03, x + 0.03)


def test_sph_on_ranks_needs_a_verlet_skin():
    import sphvortex as sv
    from sphvortex.config import resolve
    from sphvortex.errors import ConfigError

    case = sv.cases["taylor-green"]()
    model = case.build(resolve(case, {}, {"nx": 16}))
    model.params["skin"] = 0.0

    class TwoRanks:  # the check comes before any exchange
        size, rank, root = 2, 0, True

    with pytest.raises(ConfigError, match="skin"):
        model.comm = TwoRanks()
