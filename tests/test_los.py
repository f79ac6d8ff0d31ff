"""The Taichi line-of-sight kernels against SPEC's eps contract and the float64 reference."""

import numpy as np
import pytest
from band import contract
from conftest import random_grid
from hypothesis import given, settings
from hypothesis import strategies as st

from mnhs_taichi.geometry import segments_blocked
from mnhs_taichi.maps.grid import clearance

pytestmark = pytest.mark.usefixtures("taichi_cpu")


def kernel_free(free, a, b, with_clearance=False):
    from kernels.los import segments_free

    return segments_free(free, a, b, clearance=clearance(free) if with_clearance else None)


def check_contract(free, a, b, with_clearance=False) -> int:
    """Assert 0 false free and 0 false blocked outside the eps band, for the kernel and the float64
    reference alike (so they can differ only inside the band). Returns how many segments the rule
    decided."""
    a32 = np.asarray(a, dtype=np.float32)
    b32 = np.asarray(b, dtype=np.float32)
    must_block, must_free = contract(free, a32, b32)
    got = kernel_free(free, a32, b32, with_clearance)
    reference = ~segments_blocked(free, a32.astype(np.float64), b32.astype(np.float64))
    assert not (got & must_block).any(), "false free"
    assert got[must_free].all(), "false blocked"
    assert not (reference & must_block).any() and reference[must_free].all(), "reference breaks the rule"
    return int((must_block | must_free).sum())


def awkward_points(rng, shape, count) -> np.ndarray:
    """Points of the awkward classes: cell centres, lattice vertices, on grid lines, near lattice
    vertices by 1e-6..1e-2, on the map border, and plain random."""
    height, width = shape
    kind = rng.integers(0, 6, count)
    x = rng.uniform(0, width, count)
    y = rng.uniform(0, height, count)
    ix, iy = rng.integers(0, width + 1, count), rng.integers(0, height + 1, count)
    jitter = rng.choice([1e-6, 1e-4, 1e-3, 1e-2], count) * rng.choice([-1, 1], count)
    x = np.select([kind == 0, kind == 1, kind == 2, kind == 3], [np.minimum(ix, width - 1) + 0.5, ix, ix, ix + jitter], x)
    y = np.select([kind == 0, kind == 1, kind == 3, kind == 4], [np.minimum(iy, height - 1) + 0.5, iy, iy + jitter,
                                                                 rng.choice([0.0, height], count)], y)
    return np.stack([x, y], axis=1)


@pytest.mark.parametrize("density", [0.05, 0.3, 0.5])
@pytest.mark.parametrize("with_clearance", [False, True])
def test_noise_maps_where_corners_are_everywhere(density, with_clearance):
    rng = np.random.default_rng(int(density * 100) + with_clearance)
    free = random_grid(rng, (48, 64), density)
    a = awkward_points(rng, free.shape, 6000)
    b = awkward_points(rng, free.shape, 6000)
    assert check_contract(free, a, b, with_clearance) > 5000


def test_axis_aligned_very_short_and_zero_length():
    rng = np.random.default_rng(7)
    free = random_grid(rng, (30, 30), 0.2)
    a = awkward_points(rng, free.shape, 3000)
    horizontal = a + np.stack([rng.uniform(-5, 5, 3000), np.zeros(3000)], 1)
    vertical = a + np.stack([np.zeros(3000), rng.uniform(-5, 5, 3000)], 1)
    short = a + rng.normal(scale=1e-3, size=a.shape)
    for b in (horizontal, vertical, short, a):
        assert check_contract(free, a, b) > 1000


def test_centre_to_centre_matches_the_reference_exactly():
    rng = np.random.default_rng(1)
    free = random_grid(rng, (40, 40), 0.25)
    cells = np.stack(np.nonzero(free)[::-1], axis=1) + 0.5
    a = cells[rng.integers(0, len(cells), 5000)]
    b = cells[rng.integers(0, len(cells), 5000)]
    np.testing.assert_array_equal(kernel_free(free, a, b), ~segments_blocked(free, a, b))


def test_diagonal_corner_gaps_are_closed():
    free = np.ones((6, 6), dtype=bool)
    free[2, 2] = free[3, 3] = False  # they touch at the lattice point (3, 3)
    a = np.array([[2.5, 3.5], [3.0 - 1e-4, 3.5], [2.2, 3.8], [0.5, 5.5]])
    b = np.array([[3.5, 2.5], [3.5, 3.0 - 1e-4], [3.8, 2.2], [5.5, 0.5]])
    np.testing.assert_array_equal(kernel_free(free, a, b), [False, False, False, False])


def test_sampling_misses_a_clipped_corner_the_walk_does_not():
    """Why the kernel walks cells: a segment clipping an obstacle's corner by 0.03 px slips between
    the samples of a check that looks every 0.5 px, as dense sampling implementations do."""
    free = np.ones((20, 20), dtype=bool)
    free[10, 10] = False
    a, b = np.array([[0.5, 19.56]]), np.array([[19.56, 0.5]])  # x + y = 20.06: through (10.03, 10.03)
    t = np.linspace(0, 1, int(np.hypot(*(b - a)[0]) / 0.5) + 1)[:, None]
    samples = np.floor(a + t * (b - a)).astype(int)
    sampled_free = free[samples[:, 1], samples[:, 0]].all()
    must_block, _ = contract(free, a, b)
    assert must_block[0] and sampled_free
    assert not kernel_free(free, a, b)[0]


def tangent_segments(rng, corner, count, offset):
    """Segments tangent to the top-left corner of the square at ``corner``, moved ``offset`` px
    away from it (> 0) or into it (< 0), spanning most of a 4000 px map."""
    k = np.exp(rng.uniform(-3, 3, count))
    d = np.stack([np.ones(count), -k], axis=1) / np.hypot(1, k)[:, None]
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1)
    normal *= -np.sign(np.sum(normal * 0.5, axis=1))[:, None]  # away from the square's centre
    reach_a = rng.uniform(500, 1900, count)[:, None]
    reach_b = rng.uniform(500, 1900, count)[:, None]
    a = corner - reach_a * d + offset * normal
    b = corner + reach_b * d + offset * normal
    return a, b


def test_eps_contract_holds_in_float32_on_a_4000px_map():
    rng = np.random.default_rng(4000)
    free = np.ones((4000, 4000), dtype=bool)
    corner = np.array([2003.0, 1997.0])
    free[int(corner[1]), int(corner[0])] = False
    for offset in (2e-3, -2e-3):
        a, b = tangent_segments(rng, corner, 4000, offset)
        a32, b32 = a.astype(np.float32), b.astype(np.float32)
        must_block, must_free = contract(free, a32, b32)
        assert (must_free if offset > 0 else must_block).mean() > 0.99
        for with_clearance in (False, True):
            got = kernel_free(free, a32, b32, with_clearance)
            assert not (got & must_block).any()
            assert got[must_free].all()


def test_pair_visibility_symmetric_zero_diagonal_and_lengths():
    from kernels.los import pair_visibility

    rng = np.random.default_rng(2)
    free = random_grid(rng, (50, 70), 0.15)
    points = rng.uniform(0, [70, 50], (9, 12, 2)).astype(np.float32)
    points[0, 3] = points[0, 4]  # a repeated point
    adj = pair_visibility(free, points)
    assert adj.shape == (9, 12, 12) and adj.dtype == np.float32
    np.testing.assert_array_equal(adj, adj.transpose(0, 2, 1))
    np.testing.assert_array_equal(np.diagonal(adj, axis1=1, axis2=2), 0)
    i, j = np.triu_indices(12, 1)
    a = points[:, i].reshape(-1, 2)
    b = points[:, j].reshape(-1, 2)
    visible = np.isfinite(adj[:, i, j]).ravel()
    np.testing.assert_array_equal(visible, kernel_free(free, a, b))
    lengths = np.hypot(*(b.astype(np.float64) - a).T)
    np.testing.assert_allclose(adj[:, i, j].ravel()[visible], lengths[visible], rtol=1e-6)
    with_field = pair_visibility(free, points, clearance=clearance(free))
    np.testing.assert_array_equal(with_field, adj)


def test_any_population_shape_works_and_bad_shapes_are_refused():
    from kernels.los import pair_visibility, segments_free

    free = np.ones((10, 10), bool)
    for count, n in ((1, 2), (3, 7), (0, 4), (5, 0)):
        assert pair_visibility(free, np.full((count, n, 2), 5.0)).shape == (count, n, n)
    with pytest.raises(ValueError, match="shape"):
        pair_visibility(free, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="same shape"):
        segments_free(free, np.zeros((3, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="2-D"):
        segments_free(np.ones(5, bool), np.zeros((1, 2)), np.zeros((1, 2)))


coordinate = st.one_of(
    st.integers(0, 16).map(float),
    st.integers(0, 15).map(lambda v: v + 0.5),
    st.floats(0, 16, allow_nan=False),
    st.tuples(st.integers(0, 16), st.sampled_from([-1e-3, -1e-5, 1e-5, 1e-3])).map(lambda t: t[0] + t[1]),
)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(cells=st.lists(st.booleans(), min_size=16 * 16, max_size=16 * 16),
       segment=st.tuples(coordinate, coordinate, coordinate, coordinate))
def test_property_random_maps_and_awkward_segments(cells, segment):
    free = np.array(cells, dtype=bool).reshape(16, 16)
    ax, ay, bx, by = segment
    check_contract(free, np.array([[ax, ay]]), np.array([[bx, by]]))


@pytest.mark.parametrize("density", [0.02, 0.15])
def test_the_farthest_chain_is_the_greedy_pull_asked_one_point_at_a_time(density):
    """``farthest_chain`` (one serial launch) against the greedy string pull that asks
    ``segments_free`` about all the later points of each kept point: the same indices."""
    from kernels.los import farthest_chain, segments_free

    rng = np.random.default_rng(int(density * 100))
    free = random_grid(rng, (60, 80), density)
    field = clearance(free)
    cells = np.argwhere(free)[:, ::-1] + 0.5
    for case in range(12):
        points = cells[rng.integers(0, len(cells), int(rng.integers(2, 40)))].astype(np.float32)
        lookahead = None if case % 2 else int(rng.integers(0, 6))   # at most that many beyond the next
        expected, anchor = [0], 0
        while anchor < len(points) - 1:
            ahead = points[anchor + 1:] if lookahead is None else points[anchor + 1:anchor + 2 + lookahead]
            seen = np.flatnonzero(segments_free(free, np.broadcast_to(points[anchor], ahead.shape), ahead,
                                                clearance=field))
            anchor = anchor + 1 + (int(seen[-1]) if len(seen) else 0)
            expected.append(anchor)
        assert farthest_chain(free, points, clearance=field, lookahead=lookahead).tolist() == expected
    assert farthest_chain(free, points[:1]).tolist() == [0]
