#!/usr/bin/env python3
"""The paper's parallel-plates scene (Fig. 1, data/scenes/parallel_plates.json) built in Python:
a stiff ball robot plans a guide path between two soft clamped plates, follows it, bends the
plates on the way, and the run is plotted (distance to goal and elastic energy against time).

    /usr/bin/python3 demos/python/squeeze.py --out squeeze.png [--duration 8] [--plate-e 2e4]
"""
import argparse
import sys
import time

import numpy as np

import bulletfem as bf

BOUNDS_MIN = (-0.7, -0.3, -0.4)
BOUNDS_MAX = (0.7, 0.9, 0.4)
GOAL = (0.0, 0.65, 0.0)
TIME_STEP = 1.0 / 60.0


def build_scene(plate_youngs_modulus=2e4):
    """World, robot and the two plates, as parallel_plates.json describes them (no gravity)."""
    world = bf.World(gravity=(0, 0, 0))
    robot = world.add_body(bf.TetMesh.sphere(0.1, 3), bf.Material(1e6, 0.3, 1000, mass_damping=1.0),
                           name="robot", volume_constraint=True)
    plates = []
    for name, x, clamped_end in (("left_plate", -0.33, -0.6), ("right_plate", 0.33, 0.6)):
        plate = world.add_body(bf.TetMesh.box((0.27, 0.02, 0.15), (6, 1, 3)),
                               bf.Material(plate_youngs_modulus, 0.3, 1000, mass_damping=2.0),
                               name=name, position=(x, 0.3, 0), volume_constraint=True)
        # Clamp the outer end face (the nodes at x = +-0.6).
        plate.fix_nodes_in_aabb((clamped_end - 0.01, 0.2, -0.2), (clamped_end + 0.01, 0.4, 0.2))
        plates.append(plate)
    for body in world.bodies:
        body.friction = 0.2
    return world, robot, plates


def simulate(world, robot, plates, follower, duration):
    """Steps until the goal or `duration` seconds; returns the time series as arrays."""
    times, distance, energy = [], [], []
    goal = np.array(GOAL)
    for step in range(1, int(round(duration / TIME_STEP)) + 1):
        world.step(TIME_STEP, 1, TIME_STEP)
        times.append(step * TIME_STEP)
        distance.append(np.linalg.norm(robot.positions[follower.control_node] - goal))
        energy.append(sum(p.elastic_energy for p in plates))
        if follower.goal_reached:
            break
    return np.array(times), np.array(distance), np.array(energy)


def plot(times, distance, energy, out):
    import matplotlib
    matplotlib.use("Agg")  # headless: write a file, never open a window
    import matplotlib.pyplot as plt

    figure, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    top.plot(times, distance, color="tab:red")
    top.set_ylabel("distance to goal (m)")
    top.set_title("Parallel plates: robot squeezing through (Python)")
    bottom.plot(times, energy, color="tab:blue")
    bottom.set_ylabel("plates' elastic energy (J)")
    bottom.set_xlabel("time (s)")
    for axes in (top, bottom):
        axes.grid(True, alpha=0.3)
    figure.tight_layout()
    figure.savefig(out, dpi=100)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="PNG file of the plots")
    parser.add_argument("--duration", type=float, default=8.0, help="simulated seconds at most (default 8)")
    parser.add_argument("--plate-e", type=float, default=2e4, help="plates' Young's modulus in Pa (default 2e4)")
    args = parser.parse_args(argv)

    world, robot, plates = build_scene(args.plate_e)
    plan = bf.plan_guide_path(robot, world.bodies, BOUNDS_MIN, BOUNDS_MAX, GOAL, planner="PRM", seed=1, time_limit=1.0, shrink_method="heuristic")
    if not plan["found"]:
        print(f"no guide path: {plan['error']}")
        return 1
    print(f"guide path: {len(plan['path'])} waypoints, {plan['length']:.3f} m, planned in {1000 * plan['planning_time']:.1f} ms")
    follower = world.add_path_follower(robot, plan["path"], max_distance=0.05, acceleration=3.0, max_speed=0.3, goal_tolerance=0.03)
    start = time.perf_counter()
    times, distance, energy = simulate(world, robot, plates, follower, args.duration)
    wall = time.perf_counter() - start
    print(f"{'goal reached' if follower.goal_reached else 'goal NOT reached'} after {times[-1]:.2f} s simulated "
          f"({len(times) / wall:.0f} steps/s); final distance {distance[-1]:.3f} m; "
          f"peak plate energy {energy.max():.4f} J at t = {times[energy.argmax()]:.2f} s; max penetration {world.max_penetration():.1e} m")
    plot(times, distance, energy, args.out)
    print(f"plots in {args.out}")
    return 0 if follower.goal_reached else 1


if __name__ == "__main__":
    sys.exit(main())
