"""Physics through the bindings, against theory and against the C++ demo's own numbers."""
import re
import subprocess

import numpy as np
import pytest

import bulletfem as bf
from conftest import executable

G = float(np.float32(9.81))  # gravity passes through Bullet's float btVector3
H = 1.0 / 60.0


def test_free_fall_follows_backward_euler_and_theory():
    """No contact, no damping: a rigid translation has no strain, so each node's backward Euler step
    is v += -g h, x += h v exactly: z_n = z0 - g h^2 n (n + 1) / 2. That is the theory
    z0 - g t^2 / 2 shifted by the method's first-order error g h t / 2 (the bound checked)."""
    world = bf.World(gravity=(0, 0, -9.81))
    body = world.add_body(bf.TetMesh.sphere(0.1, 3), bf.Material(1e5, 0.3, 1000), name="ball", position=(0, 0, 2))
    z0 = body.center_of_mass[2]
    steps = 30
    for n in range(1, steps + 1):
        world.step(H, 1, H)
        t = n * H
        z = body.center_of_mass[2]
        backward_euler = z0 - G * H * H * n * (n + 1) / 2
        theory = z0 - G * t * t / 2
        assert abs(z - backward_euler) < 1e-5, f"step {n}"
        assert abs(z - theory) <= G * H * t / 2 + 1e-5, f"step {n}"
    v = body.velocities
    np.testing.assert_allclose(v[:, 2], -G * steps * H, rtol=1e-5)
    np.testing.assert_allclose(v[:, :2], 0, atol=1e-6)
    assert body.elastic_energy < 1e-9  # falling does not strain it


def test_rigid_launch_keeps_kinetic_energy():
    world = bf.World(gravity=(0, 0, 0))
    body = world.add_body(bf.TetMesh.box((0.1, 0.1, 0.1), 3), bf.Material(1e5, 0.3, 1000))
    body.set_linear_velocity((0.5, 0, 0))
    for _ in range(20):
        world.step(H)
    expected = 0.5 * body.mass * 0.25
    assert body.kinetic_energy == pytest.approx(expected, rel=1e-5)
    assert body.mass == pytest.approx(1000 * 0.2 ** 3, rel=1e-5)


def tip_node(nodes, length):
    return int(np.argmin(np.linalg.norm(nodes - np.array([length, 0, 0]), axis=1)))


def python_beam_sag(cells, seconds):
    """demos/beam_sag.cpp, step for step, through the bindings."""
    length, width, e, nu, rho = 1.0, 0.1, 1e7, 0.3, 1000.0
    world = bf.World(gravity=(0, -9.81, 0))
    mesh = bf.TetMesh.box((length / 2, width / 2, width / 2), (cells, max(1, cells // 10), max(1, cells // 10))).translated((length / 2, 0, 0))
    beam = world.add_body(mesh, bf.Material(e, nu, rho, 4.0), name="beam")
    assert beam.fix_nodes_in_aabb((-1e-4, -1, -1), (1e-4, 1, 1)) > 0
    tip = tip_node(mesh.nodes, length)
    for _ in range(int(seconds * 60)):
        world.step(H, 1, H)
    dynamic = -beam.positions[tip, 1]
    reference = world.add_body(mesh, bf.Material(e, nu, rho), name="reference", position=(0, 0, 5))
    reference.fix_nodes_in_aabb((-1e-4, -1, 4), (1e-4, 1, 6))
    assert reference.solve_static(gravity=(0, -9.81, 0))["converged"]
    static = -(reference.positions[tip, 1])
    moment = width ** 4 / 12
    theory = rho * G * width * width * length ** 4 / (8 * e * moment)
    return dynamic, static, theory


def test_cantilever_matches_the_cpp_demo_and_theory():
    """The cantilever of demos/beam_sag.cpp (1 x 0.1 x 0.1 m, E = 10 MPa, 20 x 2 x 2 cells, mass
    damping 4/s, 2 s at 1/60 s) run from C++ and from Python: the same numbers to the 5 digits
    beam_sag prints. Against Euler-Bernoulli, q L^4 / 8 E I: two linear tets through the thickness
    are stiff in bending, FEM / theory = 0.506 here (beam_sag prints it too; TestFemBeam shows the
    ratio converging to Timoshenko with refinement); checked within [0.45, 1.05]."""
    cells, seconds = 20, 2.0
    dynamic, static, theory = python_beam_sag(cells, seconds)
    out = subprocess.run([executable("demos/beam_sag"), "--cells", str(cells), "--seconds", str(seconds)],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    found = re.search(r"dynamic \(settled\) ([0-9.]+) m, static FEM ([0-9.]+) m, Euler-Bernoulli ([0-9.]+) m", out)
    assert found, out
    cpp_dynamic, cpp_static, cpp_theory = map(float, found.groups())
    assert dynamic == pytest.approx(cpp_dynamic, abs=2e-5)
    assert static == pytest.approx(cpp_static, abs=2e-5)
    assert theory == pytest.approx(cpp_theory, abs=2e-5)
    assert 0.45 < static / theory < 1.05
    assert dynamic == pytest.approx(static, rel=0.05)  # 2 s of damping: settled within 5 %


def test_volume_constraint_preserves_volume():
    """A soft cube clamped at the bottom and pressed down on top: with the volume constraint its
    volume stays within the constraint's tolerance (1e-3) of rest, without it it shrinks."""
    def pressed_volume_ratio(constrained):
        world = bf.World(gravity=(0, 0, 0))
        body = world.add_body(bf.TetMesh.box((0.1, 0.1, 0.1), 4), bf.Material(2e4, 0.3, 1000, 2.0), volume_constraint=constrained)
        body.fix_nodes_in_aabb((-1, -1, -0.101), (1, 1, -0.099))
        top = np.flatnonzero(body.positions[:, 2] > 0.099)
        for _ in range(30):
            for i in top:
                body.add_node_force(int(i), (0, 0, -40.0 / len(top)))
            world.step(H)
        return body.volume / body.rest_volume

    free = pressed_volume_ratio(False)
    held = pressed_volume_ratio(True)
    assert abs(held - 1) <= 1.5e-3
    assert abs(free - 1) > 5 * abs(held - 1)


def test_material_model_changes_only_large_strain():
    """Material(model=...): a cube pressed by a small load sinks the same in every model (they share
    linear elasticity's small-strain limit); pressed hard (nu = 0.45, ~30 % strain) without a
    volume term, the stable neo-Hookean cube keeps its volume far better than the corotational."""
    def pressed(model, load):
        world = bf.World(gravity=(0, 0, 0))
        material = bf.Material(2e4, 0.45, 1000, 4.0, model=model)
        assert material.model == model
        body = world.add_body(bf.TetMesh.box((0.1, 0.1, 0.1), 4), material, volume_constraint=False)
        body.fix_nodes_in_aabb((-1, -1, -0.101), (1, 1, -0.099))
        top = np.flatnonzero(body.positions[:, 2] > 0.099)
        for _ in range(120):
            for i in top:
                body.add_node_force(int(i), (0, 0, -load / len(top)))
            world.step(H)
        return body.positions[top, 2].mean() - 0.1, body.volume / body.rest_volume

    small = {m: pressed(m, 0.4)[0] for m in ("corotational", "stable_neo_hookean", "fixed_corotated")}
    for m in ("stable_neo_hookean", "fixed_corotated"):
        assert small[m] == pytest.approx(small["corotational"], rel=0.01), small
    _, corotational = pressed("corotational", 200.0)
    _, neo_hookean = pressed("stable_neo_hookean", 200.0)
    assert abs(neo_hookean - 1) < 0.5 * abs(corotational - 1), (neo_hookean, corotational)


def test_ball_rests_on_a_plane_without_penetrating():
    world = bf.World(gravity=(0, 0, -9.81))
    world.add_static_plane((0, 0, 1), 0)
    ball = world.add_body(bf.TetMesh.sphere(0.1, 3), bf.Material(1e5, 0.3, 1000, 1.0), position=(0, 0, 0.15))
    for _ in range(60):
        world.step(H)
    assert world.max_penetration() < 1e-3
    assert 0.07 < ball.center_of_mass[2] < 0.11


def test_positions_round_trip_and_copies():
    world = bf.World(gravity=(0, 0, 0))
    body = world.add_body(bf.TetMesh.box((0.1, 0.1, 0.1), 2), bf.Material(1e5, 0.3, 1000))
    p = body.positions
    p += 1.0  # a copy: the body does not move
    assert np.allclose(body.positions, p - 1.0)
    body.set_positions(p)
    np.testing.assert_array_equal(body.positions, p)
    assert body.positions.dtype == np.float64 and body.positions.shape == (27, 3)


def test_mesh_round_trip(scratch):
    mesh = bf.TetMesh.box((0.5, 0.25, 0.125), (4, 2, 1))
    assert mesh.num_nodes == 5 * 3 * 2 and mesh.num_tets == 6 * 8
    assert mesh.volume() == pytest.approx(0.125, rel=1e-6)
    path = str(scratch / "box.msh")
    mesh.save(path)
    again = bf.TetMesh.load(path)
    assert again.num_tets == mesh.num_tets
    np.testing.assert_allclose(again.nodes, mesh.nodes, atol=1e-6)
    rebuilt = bf.TetMesh.from_arrays(mesh.nodes, mesh.tets)
    assert rebuilt.volume() == pytest.approx(mesh.volume(), rel=1e-6)
    assert mesh.tets.shape == (48, 4) and mesh.nodes.shape == (30, 3)


def test_surface_file_is_filled_with_tets(scratch):
    """A closed unit cube surface (OBJ), filled by isosurface stuffing: the volume comes back."""
    corners = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    faces = [(1, 2, 4), (1, 4, 3), (5, 7, 8), (5, 8, 6), (1, 5, 6), (1, 6, 2), (3, 4, 8), (3, 8, 7), (1, 3, 7), (1, 7, 5), (2, 6, 8), (2, 8, 4)]
    path = scratch / "cube.obj"
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in corners) + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    mesh = bf.TetMesh.from_surface_file(str(path), 0.25)
    assert mesh.num_tets > 50
    assert mesh.volume() == pytest.approx(1.0, rel=0.05)


def test_pulled_bar_breaks_near_its_toughness_and_not_without_one():
    """Material(toughness=...) (issue 36): a free bar pulled apart by end tractions growing at
    toughness per second separates into two pieces once the traction is near its toughness
    (the loads are lumped on a grid, so within 20 %), and comes apart in two; with toughness 0 it
    only stretches."""
    def pull(toughness):
        world = bf.World(gravity=(0, 0, 0))
        material = bf.Material(1e6, 0.3, 1000, 2.0, toughness=toughness)
        assert material.toughness == toughness
        body = world.add_body(bf.TetMesh.box((0.05, 0.05, 0.5), (2, 2, 10)), material, volume_constraint=False)
        z = body.positions[:, 2]
        ends = np.flatnonzero(np.abs(np.abs(z) - 0.5) < 1e-6)
        # Each end node's share of the 0.1 x 0.1 end face on the 2 x 2 grid: corners 1/16, edges 1/8, centre 1/4.
        on_edge = lambda c: abs(abs(c) - 0.05) < 1e-6
        share = {int(i): 0.01 * (0.25 if not on_edge(body.positions[i, 0]) and not on_edge(body.positions[i, 1])
                                 else 0.0625 if on_edge(body.positions[i, 0]) and on_edge(body.positions[i, 1]) else 0.125) for i in ends}
        broke_at = None
        h = 1.0 / 240
        for step in range(int(1.5 / h)):
            traction = 1e4 * (step + 1) * h
            for i, a in share.items():
                body.add_node_force(i, (0, 0, np.sign(body.positions[i, 2]) * traction * a))
            world.step(h, 1, h)
            if broke_at is None and body.num_fractures > 0:
                broke_at = traction
            if body.num_components > 1:
                break  # each piece is then pulled by one end alone, and would break again
        return broke_at, body.num_components

    broke_at, pieces = pull(1e4)
    assert broke_at is not None and 0.8e4 <= broke_at <= 1.2e4, broke_at
    assert pieces == 2
    assert pull(0.0) == (None, 1)
