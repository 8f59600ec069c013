"""Errors: every btFemError arrives as bulletfem.Error (a RuntimeError) with its message; bad arrays
are ValueErrors naming the argument; bad indices IndexErrors; stale handles bulletfem.Error."""
import json

import numpy as np
import pytest

import bulletfem as bf


def small_world():
    world = bf.World(gravity=(0, 0, 0))
    body = world.add_body(bf.TetMesh.box((0.1, 0.1, 0.1), 4), bf.Material(1e5, 0.3, 1000), name="cube")
    return world, body


def test_error_is_a_runtime_error():
    assert issubclass(bf.Error, RuntimeError)


@pytest.mark.parametrize("e", [0.0, -1e5])
def test_nonpositive_youngs_modulus(e):
    with pytest.raises(bf.Error, match="youngs|Young|E"):
        bf.Material(e, 0.3, 1000)


@pytest.mark.parametrize("nu", [0.5, 0.7])
def test_incompressible_poisson_ratio(nu):
    with pytest.raises(bf.Error, match="oisson"):
        bf.Material(1e5, nu, 1000)


def test_negative_toughness_names_the_field():
    with pytest.raises(bf.Error, match="toughness"):
        bf.Material(1e5, 0.3, 1000, toughness=-1.0)


def test_unknown_material_model_names_the_choices():
    with pytest.raises(bf.Error, match="mooney_rivlin.*corotational, stable_neo_hookean, fixed_corotated"):
        bf.Material(1e5, 0.3, 1000, model="mooney_rivlin")


def test_nan_material():
    with pytest.raises(bf.Error):
        bf.Material(float("nan"), 0.3, 1000)


def test_malformed_mesh_names_file_and_line(repo):
    path = repo / "tests" / "data" / "malformed" / "tetgen_short_tet_line.ele"
    with pytest.raises(bf.Error) as info:
        bf.TetMesh.load(str(path))
    message = str(info.value)
    assert "tetgen_short_tet_line" in message
    assert "line" in message


def test_missing_mesh_file():
    with pytest.raises(bf.Error, match="no_such_mesh"):
        bf.TetMesh.load("/nonexistent/no_such_mesh.msh")


def test_wrong_shape_positions_is_a_value_error():
    _, body = small_world()
    n = body.num_nodes
    with pytest.raises(ValueError, match=rf"set_positions: a must be an \(N, 3\) float64 array with N = {n} nodes, got \({n - 1}, 3\)"):
        body.set_positions(np.zeros((n - 1, 3)))
    with pytest.raises(ValueError, match="set_positions"):
        body.set_positions(np.zeros(3 * n))  # flat: never reshaped silently
    with pytest.raises(ValueError, match="set_velocities"):
        body.set_velocities(np.zeros((n, 4)))


def test_wrong_dtype_is_a_value_error():
    _, body = small_world()
    with pytest.raises(ValueError, match="float32"):
        body.set_positions(body.positions.astype(np.float32))
    with pytest.raises(ValueError, match="int64"):
        body.set_velocities(np.zeros((body.num_nodes, 3), dtype=np.int64))


def test_non_contiguous_array_is_accepted_and_copied():
    _, body = small_world()
    doubled = np.zeros((body.num_nodes, 6))
    doubled[:, ::2] = body.positions + 1.0
    body.set_positions(doubled[:, ::2])
    np.testing.assert_allclose(body.positions, doubled[:, ::2])


def test_nan_positions_rejected():
    _, body = small_world()
    positions = body.positions
    positions[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        body.set_positions(positions)
    assert np.isfinite(body.positions).all()


def test_bad_vectors():
    world, body = small_world()
    with pytest.raises(ValueError, match="add_node_force: f"):
        body.add_node_force(0, (1.0, 2.0))
    with pytest.raises(ValueError, match="gravity"):
        bf.World(gravity=(0, float("inf"), 0))
    with pytest.raises(ValueError, match="fix_nodes_in_aabb: lo"):
        body.fix_nodes_in_aabb("abc", (1, 1, 1))


def test_node_index_out_of_range():
    _, body = small_world()
    with pytest.raises(IndexError, match="out of range"):
        body.fix_node(body.num_nodes)
    with pytest.raises(IndexError):
        body.add_node_force(-1, (0, 0, 1))


def test_bad_step_arguments():
    world, _ = small_world()
    with pytest.raises(bf.Error):
        world.step(float("nan"))
    with pytest.raises(bf.Error):
        world.step(-1.0)


def test_removed_body_handle_raises():
    world, body = small_world()
    world.remove_body(body)
    assert not body.valid
    assert world.bodies == []
    with pytest.raises(bf.Error, match="removed"):
        body.positions
    with pytest.raises(bf.Error, match="not in this world"):
        world.remove_body(body)
    world.step(1 / 60)  # the world still works


def test_follower_goes_with_its_robot():
    world, body = small_world()
    follower = world.add_path_follower(body, np.array([[0.0, 0, 0], [0.0, 0, 1]]), 0.05, 1.0, 0.5)
    world.remove_body(body)
    assert not follower.valid
    with pytest.raises(bf.Error, match="removed"):
        follower.goal_reached
    world.step(1 / 60)


def test_handle_keeps_world_alive():
    _, body = small_world()  # the World object itself is gone from Python
    import gc
    gc.collect()
    assert body.num_nodes == 125
    assert body.positions.shape == (125, 3)


def test_bad_scene_raises_the_loaders_message(scratch):
    bad = scratch / "bad.json"
    bad.write_text(json.dumps({"name": "bad"}))
    with pytest.raises(bf.Error, match="bad.json"):
        bf.run_scene(str(bad))


def test_bad_path_follower_arguments():
    world, body = small_world()
    with pytest.raises(ValueError, match="path"):
        world.add_path_follower(body, np.zeros((0, 3)), 0.05, 1.0, 0.5)
    with pytest.raises(bf.Error):
        world.add_path_follower(body, np.zeros((2, 3)), -1.0, 1.0, 0.5)
