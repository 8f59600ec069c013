"""run_scene: femplan's own scene runner, returning metrics.json's content."""
import json
import subprocess

import pytest

import bulletfem as bf
from conftest import executable


def key_tree(value):
    """The nested key structure of a JSON value (lists by their first element)."""
    if isinstance(value, dict):
        return {k: key_tree(v) for k, v in value.items()}
    if isinstance(value, list) and value and isinstance(value[0], dict):
        return [key_tree(value[0])]
    return None


def test_run_scene_returns_metrics_json(scenes, scratch):
    scene = str(scenes / "parallel_plates.json")
    metrics = bf.run_scene(scene, out=str(scratch / "py"), duration=0.25)
    on_disk = json.loads((scratch / "py" / "metrics.json").read_text())
    assert metrics == on_disk
    for key in ("passed", "planning", "simulation", "outcome", "failures", "tets_total"):
        assert key in metrics
    assert metrics["planning"]["found"]
    assert (scratch / "py" / "series.csv").exists()
    # The same keys as femplan run writes.
    subprocess.run([executable("demos/femplan"), "run", scene, "--out", str(scratch / "cpp"), "--no-render", "--quiet", "--duration", "0.25"],
                   check=False, timeout=300)
    cpp = json.loads((scratch / "cpp" / "metrics.json").read_text())
    assert key_tree(metrics) == key_tree(cpp)
    assert sorted(p.name for p in (scratch / "py").iterdir()) == sorted(p.name for p in (scratch / "cpp").iterdir())


def test_run_scene_without_output_folder(scenes):
    metrics = bf.run_scene(str(scenes / "parallel_plates.json"), duration=0.1)
    assert metrics["simulation"]["sim_time_s"] == pytest.approx(0.1, abs=1 / 60)


def test_world_from_scene(scenes):
    world = bf.World.from_scene(str(scenes / "parallel_plates.json"))
    names = [b.name for b in world.bodies]
    assert names == ["robot", "left_plate", "right_plate"]
    assert world.gravity == (0, 0, 0)
    world.step(1 / 60)
    with pytest.raises(bf.Error, match="scene"):
        world.remove_body(world.bodies[0])


def test_describe_scene(scenes):
    summary = bf.describe_scene(str(scenes / "parallel_plates.json"))
    assert summary["robot"] == "robot" and len(summary["bodies"]) == 3


def test_bad_duration(scenes):
    with pytest.raises(ValueError, match="duration"):
        bf.run_scene(str(scenes / "parallel_plates.json"), duration=-1)


def test_run_scene_without_a_robot(scenes):
    """Issue 34: a robot-less scene is a simulation: no planning or outcome, its bodies at rest."""
    m = bf.run_scene(str(scenes / "drop.json"))
    assert m["passed"], m["failures"]
    assert "planning" not in m and "outcome" not in m
    assert max(m["motion"]["final_max_node_speed_m_s"].values()) < 0.01
    assert bf.describe_scene(str(scenes / "drop.json"))["robot"] is None


def test_run_scene_profile(scenes):
    """Issue 33: profile=True adds simulation.stages (the same as femplan run --profile); off by default."""
    plain = bf.run_scene(str(scenes / "spheres.json"), duration=0.5)
    profiled = bf.run_scene(str(scenes / "spheres.json"), duration=0.5, profile=True)
    assert "stages" not in plain["simulation"]
    stages = profiled["simulation"]["stages"]
    assert stages["substeps"] == profiled["simulation"]["steps"]
    assert stages["seconds"]["fem_step"] <= stages["seconds"]["physics"] * (1 + 1e-9)
    assert stages["counts"]["newton_iterations"] > 0
    assert plain["contact"] == profiled["contact"] and plain["outcome"] == profiled["outcome"]
