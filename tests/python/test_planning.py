"""plan_guide_path and the path follower through the bindings (a round trip on the paper scene)."""
import numpy as np
import pytest

import bulletfem as bf
import plates


def test_plan_round_trip():
    world, robot, obstacles = plates.build()
    result = bf.plan_guide_path(robot, world.bodies, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, planner="PRM", seed=1, time_limit=1.0, shrink_method="heuristic")
    assert result["found"], result["error"]
    assert result["error"] == ""
    path = result["path"]
    assert path.dtype == np.float64 and path.ndim == 2 and path.shape[1] == 3 and len(path) >= 2
    start = robot.positions[result["control_node"]]
    np.testing.assert_allclose(path[0], start, atol=1e-5)  # starts at the control point
    assert np.linalg.norm(path[0] - np.array(robot.center_of_mass)) < 0.05  # ... at the robot's centre
    np.testing.assert_allclose(path[-1], plates.GOAL, atol=1e-5)
    segments = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
    assert result["length"] == pytest.approx(segments, rel=1e-4)
    assert result["length"] >= np.linalg.norm(np.array(plates.GOAL) - path[0]) - 1e-6
    assert result["planning_time"] > 0
    # Seeded PRM: the same seed gives the same path.
    again = bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, seed=1, shrink_method="heuristic")
    np.testing.assert_array_equal(again["path"], path)


def test_goal_inside_an_obstacle_is_not_found():
    world, robot, obstacles = plates.build()
    block = world.add_rigid_box((0.05, 0.05, 0.05), 0.0, plates.GOAL, name="block")
    result = bf.plan_guide_path(robot, obstacles + [block], plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, shrink_method="heuristic")
    assert not result["found"]
    assert result["status"] == "invalid_goal"
    assert "goal" in result["error"] and result["error"]
    assert result["path"].shape == (0, 3)


def test_goal_outside_bounds_is_not_found():
    world, robot, obstacles = plates.build()
    result = bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, (0, 5, 0), shrink_method="heuristic")
    assert not result["found"] and result["status"] == "invalid_goal" and result["error"]


def test_unknown_planner_is_an_error():
    world, robot, obstacles = plates.build()
    with pytest.raises(bf.Error, match="NoSuchPlanner"):
        bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, planner="NoSuchPlanner", shrink_method="heuristic")
    assert "PRM" in bf.available_planners()


def test_follower_drives_the_robot_between_the_plates():
    """Plan, follow, step: the robot squeezes between the plates (they bend) and reaches the goal."""
    world, robot, obstacles = plates.build()
    result = bf.plan_guide_path(robot, world.bodies, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, shrink_method="heuristic")
    follower = world.add_path_follower(robot, result["path"], 0.05, 3.0, 0.3, goal_tolerance=0.03)
    assert follower.control_node == result["control_node"]
    max_energy = 0.0
    for _ in range(8 * 60):
        world.step(1 / 60, 1, 1 / 60)
        max_energy = max(max_energy, sum(p.elastic_energy for p in obstacles))
        if follower.goal_reached:
            break
    assert follower.goal_reached
    tip = robot.positions[follower.control_node]
    assert np.linalg.norm(tip - np.array(plates.GOAL)) < 0.05
    assert max_energy > 1e-4  # the plates were bent on the way
    assert world.max_penetration() < 1e-3


def test_shrink_method_is_passed_and_checked():
    # Issue 14: the physical shrink is the default; the paper's plates are held at their outer ends,
    # so the probes find the gap pushable and the path goes through it, as the heuristic's does.
    world, robot, obstacles = plates.build()
    physical = bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL)
    assert physical["found"], physical["error"]
    path = physical["path"]
    assert path[-1] == pytest.approx(plates.GOAL, abs=1e-6)
    crossing = next(a + (0.3 - a[1]) / (b[1] - a[1]) * (b - a) for a, b in zip(path, path[1:]) if (a[1] - 0.3) * (b[1] - 0.3) <= 0)
    assert abs(crossing[0]) < 0.06, crossing  # between the plates' free ends
    with pytest.raises(bf.Error, match="shrink_method 'magic'"):
        bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, shrink_method="magic")


def test_energy_objective_and_clearance_are_passed_and_checked():
    # Issue 14: with objective "energy" the cost is the length plus the weighted predicted energy,
    # so it is at least the length; the plates are soft and the path bends them, so the predicted
    # energy is positive. Objective "length" costs exactly its length.
    world, robot, obstacles = plates.build()
    length = bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, shrink_method="heuristic")
    assert length["found"], length["error"]
    assert length["cost"] == pytest.approx(length["length"], rel=1e-9)
    assert length["clearance"] == 0
    energy = bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, planner="PRMstar",
                                shrink_method="heuristic", objective="energy", energy_weight=10.0)
    assert energy["found"], energy["error"]
    assert energy["predicted_energy"] > 0
    assert energy["cost"] >= energy["length"]
    with pytest.raises(bf.Error, match="objective 'work'"):
        bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, objective="work")
    with pytest.raises(bf.Error, match="m_objective"):  # PRM stops at its first path
        bf.plan_guide_path(robot, obstacles, plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, objective="energy")
