#!/usr/bin/env python3
"""Per-step overhead of the bulletfem Python binding on the paper's parallel-plates scene (issue 15).

Two measures, both on the same scene world (femplan's loader), planned and followed as
`femplan run` does, stepping 1/60 s at a time:

 1. in process: the wall time of each `world.step()` call seen from Python minus the C++
    stepSimulation time measured inside it (`world.last_step_seconds`): exactly what the binding
    adds (argument conversion, GIL release and re-acquire, busy flag, return);
 2. across processes: Python's median step against the C++ program bench_scene_step's median
    step (same scene, same steps), alternated ROUNDS times; on a loaded machine this one is
    noisy in both directions.

Also the cost of reading every body's positions once (the O(N) copy).
Acceptance (issue 15): overhead <= 5 % of the C++ step.

    PYTHONPATH=build/python /usr/bin/python3 tests/bench/python/bench_binding_overhead.py \
        --cpp build/tests/bench/bench_scene_step --out bench-binding.json
"""
import argparse
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import time

import bulletfem as bf

REPO = pathlib.Path(__file__).resolve().parents[3]
SCENE = REPO / "data" / "scenes" / "parallel_plates.json"


def python_run(scene, steps):
    """Steps the scene from Python; returns per-step wall, C++-inside and position-read times."""
    summary = bf.describe_scene(scene)
    world = bf.World.from_scene(scene)
    robot = next(b for b in world.bodies if b.name == summary["robot"])
    planner = summary["planner"]
    plan = bf.plan_guide_path(robot, world.bodies, summary["bounds_min"], summary["bounds_max"], summary["goal"],
                              planner=planner["name"], seed=planner["seed"], time_limit=planner["time_limit"], shrink_method="heuristic")
    if not plan["found"]:
        raise SystemExit("no guide path: " + plan["error"])
    f = summary["follower"]
    follower = world.add_path_follower(robot, plan["path"], f["max_distance"], f["acceleration"], f["max_speed"], f["goal_tolerance"])
    h = summary["time_step"]
    wall, inside, reads = [], [], []
    bodies = world.bodies
    for _ in range(steps):
        start = time.perf_counter()
        world.step(h, 1, h)
        wall.append(time.perf_counter() - start)
        inside.append(world.last_step_seconds)
        start = time.perf_counter()
        for body in bodies:
            body.positions
        reads.append(time.perf_counter() - start)
    return {"wall_s": wall, "inside_s": inside, "read_positions_s": reads, "goal_reached": follower.goal_reached,
            "nodes": sum(b.num_nodes for b in bodies)}


def cpp_run(executable, scene, steps):
    out = subprocess.run([executable, scene, str(steps)], capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def load_average():
    try:
        return os.getloadavg()
    except OSError:
        return None


def main(argv=None):
    parser = argparse.ArgumentParser(description="bulletfem binding overhead per step")
    parser.add_argument("--scene", default=str(SCENE))
    parser.add_argument("--steps", type=int, default=240, help="steps a run (default 240: 4 s, the robot passing the plates)")
    parser.add_argument("--rounds", type=int, default=3, help="alternated Python / C++ runs (default 3)")
    parser.add_argument("--cpp", default=str(REPO / "build" / "tests" / "bench" / "bench_scene_step"), help="the C++ reference program")
    parser.add_argument("--out", default=None, help="JSON file of the results")
    args = parser.parse_args(argv)

    load_before = load_average()
    python_rounds, cpp_rounds = [], []
    for _ in range(args.rounds):
        python_rounds.append(python_run(args.scene, args.steps))
        cpp_rounds.append(cpp_run(args.cpp, args.scene, args.steps))
    median = statistics.median
    # In process: per-step differences, over every step of every round.
    overhead = [w - i for r in python_rounds for w, i in zip(r["wall_s"], r["inside_s"])]
    inside_median = median([i for r in python_rounds for i in r["inside_s"]])
    overhead_median = median(overhead)
    # Across processes: the best (least disturbed) round's median of each.
    python_best = min(median(r["wall_s"]) for r in python_rounds)
    cpp_best = min(median(r["steps_s"]) for r in cpp_rounds)
    read_median = median([x for r in python_rounds for x in r["read_positions_s"]])
    result = {
        "scene": args.scene, "steps": args.steps, "rounds": args.rounds, "nodes": python_rounds[0]["nodes"],
        "machine": {"cpu": cpu_name(), "cores": os.cpu_count(), "load_before": load_before, "load_after": load_average()},
        "in_process": {"median_cpp_step_s": inside_median, "median_overhead_s": overhead_median,
                       "overhead_percent": 100 * overhead_median / inside_median},
        "across_processes": {"python_median_step_s": python_best, "cpp_median_step_s": cpp_best,
                             "overhead_percent": 100 * (python_best - cpp_best) / cpp_best,
                             "python_round_medians_s": [median(r["wall_s"]) for r in python_rounds],
                             "cpp_round_medians_s": [median(r["steps_s"]) for r in cpp_rounds]},
        "read_positions_all_bodies_median_s": read_median,
        "goal_reached": {"python": [r["goal_reached"] for r in python_rounds], "cpp": [r["goal_reached"] for r in cpp_rounds]},
    }
    result["passed"] = result["in_process"]["overhead_percent"] <= 5.0
    print(f"parallel plates, {result['nodes']} nodes, {args.steps} steps x {args.rounds} rounds")
    print(f"in process:       C++ step {1e3 * inside_median:.3f} ms, binding overhead {1e6 * overhead_median:.1f} us "
          f"= {result['in_process']['overhead_percent']:.2f} %")
    print(f"across processes: Python step {1e3 * python_best:.3f} ms, C++ program step {1e3 * cpp_best:.3f} ms "
          f"= {result['across_processes']['overhead_percent']:+.2f} %")
    print(f"reading every body's positions: {1e6 * read_median:.1f} us a step")
    print("PASS" if result["passed"] else "FAIL", "(overhead <= 5 % of the C++ step)")
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(result, indent=2))
    return 0 if result["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
