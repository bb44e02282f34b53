"""Prioritized planning's searches around a tour (pickplan.planners.prioritized.around): the
other arm's shortest plan around a leader's tour, its parts in a given order or in any,
against A* on the same task with the order free (tests/reference/around_astar.py: a planner
that proves its optimum)."""

from __future__ import annotations

import itertools

from conftest import open_db, open_scene, write_scene
from reference.around_astar import reference_around

import pickplan
from pickplan.planners.base import combined_solution
from pickplan.planners.bounds import candidate_allocations
from pickplan.planners.prioritized import planner as prioritized
from pickplan.planners.prioritized.around import around_in_any_order, around_in_order, joint_tour, one_blas_thread

# Six parts in mode 2: in the first candidate allocation, the left arm's plan around the right
# arm's tour takes 41 steps (A*), 58 in the order it would take its parts alone.
SIX_PARTS = {
    "arms": [{"name": "right", "start_mm": [200, -450, 180]}, {"name": "left", "start_mm": [200, 450, 180]}],
    "pieces": [
        {"name": f"p{n}", "pick_mm": pick, "place_mm": place}
        for n, (pick, place) in enumerate(
            [
                ([400, -250], [600, 150]),
                ([500, 150], [400, 50]),
                ([400, 250], [600, -250]),
                ([500, -250], [400, 350]),
                ([500, -350], [600, -50]),
                ([500, 450], [600, 50]),
            ]
        )
    ],
}


def led_by(search, task, leader, tour, parts, *args, **kwargs):
    """A search around one arm's tour, the other arm following."""
    return search(task, [leader], joint_tour(task, leader, tour), 1 - leader, parts, *args, **kwargs)


def in_order(*args, **kwargs):
    return led_by(around_in_order, *args, **kwargs)


def any_order(*args, **kwargs):
    return led_by(around_in_any_order, *args, **kwargs)


def tours_of_the_first_allocation(prepared):
    task = prepared.task
    allocation = candidate_allocations(task, 1, prepared.allocations)[0]
    parts = [[p for p in task.parts if allocation.arm_of.get(p.name) == n] for n in (0, 1)]
    return [prioritized.tour_alone(task, n, parts[n]) for n in (0, 1)]


def named(task, *names):
    """The task's parts of these names."""
    return [p for p in task.parts if p.name in names]


def checked(prepared, steps):
    """The plan of these steps, checked against the full scene (raises where it is not valid)."""
    return combined_solution(prepared, steps, "test", "test", 0.0, {}).plan


def test_in_any_order_and_in_a_stars_the_search_gives_a_stars_optimum_and_in_another_no_less(tmp_path, seed_db):
    prepared = pickplan.prepare(write_scene(tmp_path / "s.yaml", seed_db, mode=2, **SIX_PARTS))
    task = prepared.task
    tours = tours_of_the_first_allocation(prepared)
    planned, result = reference_around(task, 0, tours[0], 120, None)
    assert result.outcome == pickplan.Outcome.SOLVED_OPTIMALLY  # the reference, order free
    by_name = {p.name: p for p in task.parts}
    a_stars_order = [by_name[s["left"][2]] for s in planned if s["left"][:2] == ("pick", 1)]
    swept = in_order(task, 0, tours[0], a_stars_order)
    alone = in_order(task, 0, tours[0], prioritized.delivery_order(task.parts, tours[1]))
    best = any_order(task, 0, tours[0], a_stars_order[::-1])  # (the order given does not matter)
    assert len(swept) == len(best) == len(planned) == 41 and len(alone) == 58
    for steps in (swept, alone, best):
        plan = checked(prepared, steps)
        right = [frame.arms["right"] for frame in plan.frames[1:]]
        assert [(f.action, f.part) for f in right if f.action != "stay"] == [
            (k, p) for k, _, p, _ in tours[0]
        ]  # the leader follows its tour, with waits
    assert in_order(task, 0, tours[0], a_stars_order, shorter_than=41) is None  # none shorter
    assert any_order(task, 0, tours[0], a_stars_order, lambda: 41) is None


def test_in_any_order_the_search_gives_a_stars_makespan_around_every_tour(tmp_path, seed_db):
    """Every candidate allocation's tours, both leaders, in mode 4 (the grid's three layers):
    the same least makespan as the reference, or no plan where it has none."""
    prepared = pickplan.prepare(write_scene(tmp_path / "s.yaml", seed_db, mode=4, **SIX_PARTS))
    task = prepared.task
    compared = 0
    for allocation in candidate_allocations(task, 3, prepared.allocations):
        parts = [[p for p in task.parts if allocation.arm_of[p.name] == n] for n in (0, 1)]
        tours = [prioritized.tour_alone(task, n, parts[n]) for n in (0, 1)]
        for leader in (0, 1):
            planned, result = reference_around(task, leader, tours[leader], 120, None)
            assert result.outcome in (pickplan.Outcome.SOLVED_OPTIMALLY, pickplan.Outcome.UNSOLVABLE)
            best = any_order(task, leader, tours[leader], parts[1 - leader])
            assert (best is None) == (planned is None), (allocation.arm_of, leader)
            if best is not None:
                assert len(best) == len(planned), (allocation.arm_of, leader)
                checked(prepared, best)
                compared += 1
    assert compared >= 4  # guard: tours with plans were compared


def test_the_searches_stop_at_a_bound_that_falls_meanwhile_and_at_their_deadline(tmp_path, seed_db):
    import time

    import pytest

    prepared = pickplan.prepare(write_scene(tmp_path / "s.yaml", seed_db, mode=2, **SIX_PARTS))
    task = prepared.task
    tours = tours_of_the_first_allocation(prepared)
    parts = [p for p in task.parts if p.name in {s[2] for s in tours[1] if s[2]}]
    asked = []

    def falling():  # another allocation's plan of 30 steps arrives after the tenth frame
        asked.append(1)
        return float("inf") if len(asked) <= 10 else 30

    for search in (in_order, any_order):
        asked.clear()
        assert search(task, 0, tours[0], parts, falling) is None
        assert 10 < len(asked) < 41
        with pytest.raises(TimeoutError):
            search(task, 0, tours[0], parts, deadline=time.perf_counter() - 1)
    assert len(any_order(task, 0, tours[0], parts)) == 41


def test_the_follower_never_mirrors_the_leaders_move_where_swaps_are_forbidden(tmp_path):
    # each arm's part lies at the other's start: in the same first step, the right arm would
    # move onto the left arm's waypoint and the left arm onto the right arm's
    lengths = {}
    for swaps in ("allow", "forbid"):
        path = open_scene(
            tmp_path / swaps, [((0, 1), (1, 1)), ((0, 0), (1, 0))], arms=((0, 0), (0, 1)), mode=1, swaps=swaps
        )
        prepared = pickplan.prepare(path)
        task = prepared.task
        tours = [prioritized.tour_alone(task, 0, named(task, "a")), prioritized.tour_alone(task, 1, named(task, "b"))]
        order = prioritized.delivery_order(task.parts, tours[1])
        for search in (in_order, any_order):
            steps = search(task, 0, tours[0], order)
            checked(prepared, steps)  # (the check rejects a swap where the scene forbids them)
            lengths[swaps, search] = len(steps)
            swapped = steps[0]["right"][3] == (0, 1, 0) and steps[0]["left"][3] == (0, 0, 0)
            assert swapped == (swaps == "allow")
    for search in (in_order, any_order):
        assert lengths["forbid", search] > lengths["allow", search] == 8


def test_a_drop_onto_a_part_the_other_arm_picks_waits_for_that_pick(tmp_path):
    # the right arm takes a (at its start) onto b, which the left arm, four moves away, picks
    # later; the left arm takes b onto c, which the right arm picks after its drop of a
    db = open_db(nx=2, ny=6)
    path = write_scene(
        tmp_path / "scene.yaml",
        db.write(tmp_path / "db"),
        mode=2,
        arms=[{"name": "right", "start_mm": db.xyz(0, 0, 0)}, {"name": "left", "start_mm": db.xyz(1, 5, 0)}],
        pieces=[
            {"name": n, "pick_mm": db.xy(*pick), "place_mm": db.xy(*place)}
            for n, (pick, place) in zip("abc", [((0, 0), (1, 1)), ((1, 1), (0, 4)), ((0, 4), (1, 0))])
        ],
    )
    prepared = pickplan.prepare(path)
    task = prepared.task
    tours = [prioritized.tour_alone(task, 0, named(task, "a", "c")), prioritized.tour_alone(task, 1, named(task, "b"))]
    for leader, search in itertools.product((0, 1), (in_order, any_order)):
        steps = search(task, leader, tours[leader], prioritized.delivery_order(task.parts, tours[1 - leader]))
        plan = checked(prepared, steps)  # (the check rejects a drop onto a part that still lies there)

        def end_of(arm, kind, part, phase, plan=plan):
            return next(
                f.t
                for f in plan.frames
                if (f.arms[arm].action, f.arms[arm].part, f.arms[arm].phase) == (kind, part, phase)
            )

        assert end_of("right", "drop", "a", 1) > end_of("left", "pick", "b", 3)
        assert end_of("left", "drop", "b", 1) > end_of("right", "pick", "c", 3)
    # the left arm with b and c: b's drop onto c, which it picks only later, is no plan
    by_name = {p.name: p for p in task.parts}
    a_alone = prioritized.tour_alone(task, 0, named(task, "a"))
    assert in_order(task, 0, a_alone, [by_name["b"], by_name["c"]]) is None
    c_first = in_order(task, 0, a_alone, [by_name["c"], by_name["b"]])
    assert len(any_order(task, 0, a_alone, [by_name["b"], by_name["c"]])) == len(c_first)


def test_blas_runs_on_one_thread_while_any_user_is_inside_and_as_before_after_the_last():
    from threadpoolctl import threadpool_info

    def blas_threads():
        return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]

    before = blas_threads()
    first, second = one_blas_thread(), one_blas_thread()
    first.__enter__()
    second.__enter__()  # (as two prioritized planning calls from two threads of an embedding program)
    first.__exit__(None, None, None)
    assert set(blas_threads()) <= {1}  # the second user is still inside
    second.__exit__(None, None, None)
    assert blas_threads() == before
