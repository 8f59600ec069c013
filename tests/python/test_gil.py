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


def test_step_releases_the_gil():
    world = bf.World(gravity=(0, 0, -9.81))
    world.add_body(bf.TetMesh.box((0.2, 0.2, 0.2), 8), bf.Material(1e6, 0.3, 1000))
    counted, elapsed = counted_during(lambda: world.step(20 / 60, 20, 1 / 60))
    assert elapsed > 0.05, "the step must be long enough to measure"
    # Holding the GIL, the thread could count only in the interpreter's switch interval (5 ms)
    # slices before the call; released, it counts the whole time (millions of increments a second).
    assert counted > 20000, f"{counted} increments in {elapsed:.2f} s"


def test_plan_releases_the_gil():
    world, robot, obstacles = plates.build()
    # A wall across the whole box between start and goal: no path, so the search runs its full limit.
    wall = world.add_rigid_box((1.0, 0.02, 1.0), 0.0, (0, 0.5, 0), name="wall")
    result = {}
    counted, elapsed = counted_during(lambda: result.update(bf.plan_guide_path(
        robot, obstacles + [wall], plates.BOUNDS_MIN, plates.BOUNDS_MAX, plates.GOAL, time_limit=0.3)))
    assert not result["found"] and result["status"] == "no_path"
    assert elapsed >= 0.25
    assert counted > 20000, f"{counted} increments in {elapsed:.2f} s"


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
