"""The GIL is released while World.step and plan_guide_path run: a Python thread keeps counting."""
import threading
import time

import pytest

import bulletfem as bf
import plates


class Counter(threading.Thread):
    def __init__(self):
        super().__init__(daemon=True)
        self.count = 0
        self.stop = False

    def run(self):
        while not self.stop:
            self.count += 1


def counted_during(call):
    counter = Counter()
    counter.start()
    time.sleep(0.05)  # let it get going
    before = counter.count
    start = time.perf_counter()
    call()
    elapsed = time.perf_counter() - start
    counted = counter.count - before
    counter.stop = True
    counter.join()
    return counted, elapsed


def rate(call):
    counted, elapsed = counted_during(call)
    return counted / elapsed, elapsed


# The counter's rate while the main thread waits in a call, as a fraction of its rate while the main
# thread sleeps. Released GIL: about 1 (less on a loaded machine). Held in C++: the counter only
# runs in the few milliseconds around the call (measured: 0.04). The threshold between them:
RELEASED_FRACTION = 0.25


def baseline_rate():
    return rate(lambda: time.sleep(0.2))[0]


def test_the_measure_tells_a_held_gil():
    """Control: a C++ call that keeps the GIL (building a 42,875-cell mesh) stops the counter."""
    # 35^3 cells: 25^3 took 0.048 s on a quiet machine, under the measurable 0.05 s.
    held, elapsed = rate(lambda: bf.TetMesh.box((1, 1, 1), 35))
    assert elapsed > 0.05
    assert held < RELEASED_FRACTION * baseline_rate()


def test_step_releases_the_gil():
    world = bf.World(gravity=(0, 0, -9.81))
    world.add_body(bf.TetMesh.box((0.2, 0.2, 0.2), 8), bf.Material(1e6, 0.3, 1000))
    # 100 substeps: a falling body keeps its step matrix since session 10, and 20 of them took
    # 0.05 s, at the edge of measurable.
    during, elapsed = rate(lambda: world.step(100 / 60, 100, 1 / 60))
    assert elapsed > 0.05, "the step must be long enough to measure"
    assert during > RELEASED_FRACTION * baseline_rate(), f"{during:.0f} increments/s in {elapsed:.2f} s"


def test_plan_releases_the_gil():
    world, robot, obstacles = plates.build()
    # A wall across the whole box between start and goal: no path, so the search runs its full limit.
    wall = world.add_rigid_box((1.0, 0.02, 1.0), 0.0, (0, 0.5, 0), name="wall")
    result = {}
    during, elapsed = rate(lambda: result.update(bf.plan_guide_path(
        robot, obstacles + [wall], plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, time_limit=0.3, shrink_method="heuristic")))
    assert not result["found"] and result["status"] == "no_path"
    assert elapsed >= 0.25
    assert during > RELEASED_FRACTION * baseline_rate(), f"{during:.0f} increments/s in {elapsed:.2f} s"


def test_using_a_world_while_it_steps_is_an_error():
    world = bf.World(gravity=(0, 0, -9.81))
    body = world.add_body(bf.TetMesh.box((0.2, 0.2, 0.2), 8), bf.Material(1e6, 0.3, 1000))
    stepper = threading.Thread(target=lambda: world.step(20 / 60, 20, 1 / 60))
    stepper.start()
    time.sleep(0.02)
    raised = None
    try:
        body.positions
    except bf.Error as error:
        raised = error
    stepper.join()
    if raised is None:
        pytest.skip("the step ended before the check (machine too fast for this timing)")
    assert "busy" in str(raised)
    assert body.positions.shape == (729, 3)  # fine again afterwards


def test_two_worlds_step_in_parallel_threads_as_in_sequence():
    def falling_cube():
        world = bf.World(gravity=(0, 0, -9.81))
        world.add_static_plane((0, 0, 1), 0)
        body = world.add_body(bf.TetMesh.box((0.1, 0.1, 0.1), 4), bf.Material(5e4, 0.3, 1000), position=(0, 0, 0.12))
        return world, body

    reference_world, reference = falling_cube()
    reference_world.step(0.5, 30, 1 / 60)
    pairs = [falling_cube() for _ in range(2)]
    threads = [threading.Thread(target=lambda w=w: w.step(0.5, 30, 1 / 60)) for w, _ in pairs]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for _, body in pairs:
        assert (body.positions == reference.positions).all()
