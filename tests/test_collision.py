"""The exact continuous collision check of a run (``sim/collision.py``) against hand-made cases with
a known first contact, and against dense sampling."""

import math

import numpy as np
import pytest
from conftest import obstacle_gap

from mnhs_taichi.sim.collision import contacts, first_contact, map_contact, obstacle_contact
from mnhs_taichi.sim.scenario import Obstacle


def disc_at(x, y, r, **motion):
    path = np.array(motion.pop("path", [[x, y]]), dtype=float)
    return Obstacle(shape="disc", radius=r, path=path, **motion)


def test_head_on_disc_contact_time():
    # Robot (radius 1) from x = 0 to x = 10 in 1 s; a static disc of radius 1 at x = 6: contact at x = 4.
    assert obstacle_contact((0, 0), (10, 0), 0.0, 1.0, 1.0, disc_at(6, 0, 1)) == pytest.approx(0.4)
    # Passing at exactly the sum of the radii only touches: no collision.
    assert obstacle_contact((0, 0), (10, 0), 0.0, 1.0, 1.0, disc_at(5, 2, 1)) == math.inf
    assert obstacle_contact((0, 0), (10, 0), 0.0, 1.0, 1.0, disc_at(5, 1.999, 1)) < 1.0


def test_a_moving_disc_crossing_the_robots_line():
    # The obstacle comes down x = 5 at 10 px/s from y = 10; the robot waits at (5, 0), radius 1:
    # the disc (radius 1) touches it when its centre reaches y = 2, at t = 0.8.
    ob = disc_at(0, 0, 1, path=[[5, 10], [5, -10]], speed=10.0)
    assert obstacle_contact((5, 0), (5, 0), 0.0, 1.0, 1.0, ob) == pytest.approx(0.8)


def test_a_reflection_inside_the_tick_is_followed():
    # The obstacle runs toward the robot and turns back 3 px short within the tick. The straight line
    # between its positions at the tick's ends would pass through the robot; its true motion never does.
    ob = disc_at(0, 0, 0.5, path=[[0, 0], [6, 0]], speed=10.0)   # at t = 0.6 at x = 6, back at t = 1.2
    robot = (9.5, 0.0)
    assert obstacle_contact(robot, robot, 0.0, 1.2, 0.5, ob) == math.inf
    # One that does reach it: the same with the robot at x = 6.5 - 1e-3 (the radii overlap by 1e-3).
    assert obstacle_contact((6.999, 0), (6.999, 0), 0.0, 1.2, 0.5, ob) == pytest.approx(0.6 - 1e-4, abs=1e-9)


def test_box_faces_and_corners():
    box = Obstacle(shape="box", size=(4.0, 2.0), path=np.array([[10.0, 0.0]]))   # x in [8, 12], y in [-1, 1]
    # Toward the left face, radius 1: contact when the centre is at x = 7.
    assert obstacle_contact((0, 0), (10, 0), 0.0, 1.0, 1.0, box) == pytest.approx(0.7)
    # Diagonally onto the top-left corner (8, -1): along y = x - 9, the distance to the corner is 1
    # at x = 8 - 1/sqrt(2).
    t = obstacle_contact((0, -9), (10, 1), 0.0, 1.0, 1.0, box)
    assert t == pytest.approx((8 - 1 / math.sqrt(2)) / 10)
    # Gliding along the top face at exactly the radius: touching only.
    assert obstacle_contact((0, -2), (20, -2), 0.0, 1.0, 1.0, box) == math.inf


def test_the_static_map_is_checked_with_its_border():
    free = np.ones((10, 10), dtype=bool)
    free[4, 6] = False   # square [6, 7] x [4, 5]
    # Robot radius 0.5 moving right along y = 4.5: contact when its centre reaches x = 5.5.
    assert map_contact(free, (1.0, 4.5), (9.0, 4.5), 0.0, 8.0, 0.5) == pytest.approx(4.5)
    # Along y = 3.5 the disc only touches the square's top edge: no collision.
    assert map_contact(free, (1.0, 3.5), (9.0, 3.5), 0.0, 8.0, 0.5) == math.inf
    # The outside counts as obstacle: a disc of radius 1 at y = 0.9 overlaps the border row.
    assert map_contact(free, (2.0, 0.9), (3.0, 0.9), 0.0, 1.0, 1.0) == 0.0


def test_a_run_reports_each_collision_in_time_order():
    free = np.ones((20, 40), dtype=bool)
    free[9:11, 30] = False
    trajectory = np.array([[0.0, 2.0, 10.0], [1.0, 12.0, 10.0], [2.0, 22.0, 10.0], [3.0, 32.0, 10.0]])
    ob = disc_at(15, 10, 1.0)
    found = contacts(trajectory, 1.0, [ob], free)
    assert [c.what for c in found] == ["obstacle 0", "map"]   # the disc in the second tick only
    assert found[0].time == pytest.approx(1.1) and found[-1].time == pytest.approx(2.7)
    assert first_contact(trajectory, 1.0, [], None) is None


def test_the_exact_check_agrees_with_dense_sampling():
    rng = np.random.default_rng(13)
    hits = 0
    for _ in range(150):
        shape = ["disc", "box"][rng.integers(2)]
        path = rng.uniform(0, 20, (int(rng.integers(1, 4)), 2))
        extra = {"radius": float(rng.uniform(0.5, 3))} if shape == "disc" else {"size": tuple(rng.uniform(0.5, 4, 2))}
        mode = ["pingpong", "loop"][rng.integers(2)]
        ob = Obstacle(shape=shape, path=path, speed=float(rng.uniform(0, 30)), mode=mode,
                      phase=float(rng.uniform(0, 3)), **extra)
        a, b = rng.uniform(0, 20, 2), rng.uniform(0, 20, 2)
        radius = float(rng.uniform(0, 2))
        t = obstacle_contact(a, b, 0.0, 1.0, radius, ob)
        size = ob.radius if shape == "disc" else ob.size
        times = np.linspace(0.0, 1.0, 4001)
        gaps = obstacle_gap(shape, ob.position(times), size, radius, a + times[:, None] * (b - a))
        if (gaps < -1e-9).any():
            assert t <= times[np.argmax(gaps < -1e-9)] + 1e-12   # never later than a sampled overlap
        if math.isfinite(t):
            hits += 1
            at = float(obstacle_gap(shape, ob.position(t), size, radius, a + t * (b - a)))
            assert at == pytest.approx(0.0, abs=1e-7) or (t == 0.0 and at < 0)   # first touch, or from the start
    assert 20 < hits < 130


def test_the_neighbour_filter_misses_no_contact_of_a_crowd():
    # 150 discs and boxes at all speeds against a zigzag robot: the filtered check reports exactly
    # what checking every obstacle at every tick does.
    rng = np.random.default_rng(4)
    obstacles = []
    for k in range(150):
        path = rng.uniform(0, 200, size=(int(rng.integers(1, 4)), 2))
        speed = float(rng.choice([0.0, 20.0, 80.0]))
        if k % 2:
            obstacles.append(Obstacle(shape="disc", radius=float(rng.uniform(1, 6)), path=path, speed=speed,
                                      mode="pingpong"))
        else:
            obstacles.append(Obstacle(shape="box", size=tuple(rng.uniform(1, 8, 2)), path=path, speed=speed,
                                      mode="loop"))
    times = np.arange(0, 6.0, 0.05)
    xy = np.stack([100 + 80 * np.sin(times), 100 + 80 * np.cos(1.3 * times)], axis=1)
    trajectory = np.column_stack([times, xy])
    expected = []
    for (t0, ax, ay), (t1, bx, by) in zip(trajectory[:-1], trajectory[1:]):
        for k, ob in enumerate(obstacles):
            t = obstacle_contact((ax, ay), (bx, by), t0, t1, 2.0, ob)
            if math.isfinite(t):
                expected.append((t, f"obstacle {k}"))
    got = sorted((c.time, c.what) for c in contacts(trajectory, 2.0, obstacles))
    assert len(expected) > 30 and got == sorted(expected)


def test_the_check_stops_when_asked_and_says_how_far_it_got():
    from mnhs_taichi.sim.collision import POLL_TICKS, CheckInterrupted

    trajectory = np.column_stack([np.arange(0, 20.0, 0.05), np.linspace(5, 195, 400), np.full(400, 50.0)])
    polls = []
    with pytest.raises(CheckInterrupted) as stopped:
        contacts(trajectory, 1.0, [disc_at(100, 50, 3.0)], should_stop=lambda: polls.append(1) or len(polls) > 2)
    assert stopped.value.until == pytest.approx(trajectory[2 * POLL_TICKS, 0])
    assert stopped.value.found == []   # the disc at x = 100 lies beyond the ticks checked


@pytest.mark.parametrize("seed", range(4))
def test_the_broad_phase_drops_only_boxes_that_cannot_be_met(seed):
    """``box_entry`` on a crowd (its broad phase drops the rows whose motion misses the box grown by
    the radius) against the same rows asked one at a time (no broad phase): the same first time,
    to the bit, also where the disc only touches or ends a piece on a box's edge."""
    from mnhs_taichi.sim.collision import box_entry

    rng = np.random.default_rng(seed)
    count = 400
    r0 = rng.uniform(-60, 60, (count, 2))
    half = np.where(rng.random((count, 1)) < 0.5, 0.0, rng.uniform(0, 6, (count, 2)))
    radius = rng.uniform(0.5, 5, count)
    v = rng.uniform(-40, 40, (count, 2))
    r0[:20] = np.stack([half[:20, 0] + radius[:20], rng.uniform(-3, 3, 20)], axis=1)   # on the edge
    v[:20, 0] = np.abs(v[:20, 0])                                                       # and leaving
    for duration in (0.0, 0.3, 1.0, 4.0):
        one_by_one = min(box_entry(r0[k:k + 1], v[k], half[k:k + 1], radius[k], duration) for k in range(count))
        assert box_entry(r0, v, half, radius, duration) == one_by_one
        hit = int(np.argmin([box_entry(r0[k:k + 1], v[k], half[k:k + 1], radius[k], 1.0) for k in range(count)]))
        keep = np.arange(count) != hit
        assert box_entry(r0[keep], v[keep], half[keep], radius[keep], duration) == min(
            box_entry(r0[k:k + 1], v[k], half[k:k + 1], radius[k], duration) for k in np.flatnonzero(keep))
