"""Rigid bodies from Python (issue 32, item 6): kinematic tools, capsules and convex hulls,
attachments and hinges. Depths are measured here with numpy against the rigid shapes' own
formulas, not with the solver's distances."""
import math

import numpy as np
import pytest

import bulletfem as bf

H = 1.0 / 60.0


def nodes_inside_box(positions, centre, half):
    """Deepest node inside an axis-aligned box (m; 0: none)."""
    p = np.abs(positions - np.asarray(centre)) - np.asarray(half)
    depth = -p.max(axis=1)
    return float(max(0.0, depth.max()))


def test_a_kinematic_paddle_driven_by_its_velocity_pushes_a_soft_cube_without_cutting_in():
    world = bf.World(gravity=(0, 0, -9.81))
    world.add_static_plane((0, 0, 1), 0)
    cube = world.add_body(bf.TetMesh.box((0.05, 0.05, 0.05), 4), bf.Material(3e4, 0.3, 1000, 1.0), name="cube",
                          position=(0, 0, 0.0505))
    half = (0.02, 0.1, 0.06)
    paddle = world.add_rigid_box(half, 0, (-0.075, 0, 0.065), name="paddle", kinematic=True)
    assert paddle.kinematic
    paddle.linear_velocity = (0.2, 0, 0)
    assert paddle.linear_velocity == pytest.approx((0.2, 0, 0))
    x0 = cube.center_of_mass[0]
    deepest = 0.0
    for _ in range(60):
        world.step(H)
        deepest = max(deepest, nodes_inside_box(cube.positions, paddle.position, half))
    assert paddle.position[0] == pytest.approx(-0.075 + 0.2 * 60 * H, abs=1e-5)  # it moved at its drive velocity
    assert cube.center_of_mass[0] - x0 > 0.1  # the cube was pushed ahead of it
    assert deepest < 1e-4  # 1e-3 of the cube's size


def test_set_pose_sweeps_a_kinematic_body_and_teleport_does_not():
    world = bf.World(gravity=(0, 0, 0))
    tool = world.add_rigid_capsule(0.01, 0.05, 0, (0, 0, 0), kinematic=True)
    q = (0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8))  # 45 degrees about z
    tool.set_pose((0.1, 0, 0), q)
    world.step(H)
    assert tool.position == pytest.approx((0.1, 0, 0), abs=1e-6)
    assert tool.orientation == pytest.approx(q, abs=1e-6)
    tool.set_pose((1, 0, 0), teleport=True)
    assert tool.position == pytest.approx((1, 0, 0))


def test_a_capsule_and_a_convex_hull_rest_on_a_soft_slab_without_sinking_between_its_nodes():
    world = bf.World(gravity=(0, 0, -9.81))
    slab = world.add_body(bf.TetMesh.box((0.2, 0.15, 0.05), (8, 6, 2)), bf.Material(5e4, 0.3, 1000, 2.0), name="slab",
                          position=(0, 0, -0.05))
    lo = np.array(slab.positions).min(axis=0)
    for i, p in enumerate(slab.positions):
        if p[2] < lo[2] + 1e-6:
            slab.fix_node(i)
    capsule = world.add_rigid_capsule(0.03, 0.1, 0.3, (-0.1, 0, 0.04), name="capsule")  # its axis along y: lying on the slab
    capsule.set_pose((-0.1, 0, 0.04), (0, 0, math.sin(math.pi / 8), math.cos(math.pi / 8)), teleport=True)  # turned 45 degrees about z
    # A tetrahedron-like hull of 6 points (an octahedron), 4 cm across.
    octahedron = np.array([[0.04, 0, 0], [-0.04, 0, 0], [0, 0.04, 0], [0, -0.04, 0], [0, 0, 0.04], [0, 0, -0.04]])
    hull = world.add_rigid_mesh(octahedron, 0.2, (0.1, 0, 0.05), name="hull")
    for _ in range(150):
        world.step(H)
    report = world.penetration()
    assert report["depth"] < 5e-5, report  # rigid shapes in the slab and slab nodes in rigid shapes, both ways
    assert capsule.position[2] > 0.02  # the capsule lies on the slab (its axis 3 cm above the top unloaded)
    assert hull.position[2] > 0.02
    assert math.hypot(*capsule.linear_velocity) < 0.05
    assert math.hypot(*hull.linear_velocity) < 0.01


def test_a_heavy_soft_ball_hangs_from_a_light_hinged_arm():
    # 0.5 kg ball on a 0.5 g arm (1000:1): the hinge holds at the position level.
    world = bf.World(gravity=(0, 0, -9.81))
    arm = world.add_rigid_box((0.01, 0.01, 0.25), 0.5e-3, (0, 0, 0.75), name="arm")
    world.add_hinge(arm, pivot=(0, 0, 1.0), axis=(0, 1, 0))
    ball = world.add_body(bf.TetMesh.sphere(0.05, 4), bf.Material(1e6, 0.3, 1000, 1.0), name="ball", position=(0, 0, 0.455))
    n = ball.attach_nodes_in_aabb((-0.03, -0.03, 0.48), (0.03, 0.03, 0.52), arm)
    assert n >= 3 and ball.num_attachments == n
    arm.linear_velocity = (0.3, 0, 0)  # a push sideways: it swings
    for _ in range(120):
        world.step(H)
    # The arm's upper end stays at the pivot: its centre 0.25 m from it.
    assert math.dist(arm.position, (0, 0, 1.0)) == pytest.approx(0.25, abs=1e-4)
    assert ball.center_of_mass[2] < 0.5  # hanging below, not fallen off
    assert math.dist(ball.center_of_mass, (0, 0, 1.0)) == pytest.approx(0.545, abs=2e-3)


def test_bad_rigid_calls_are_clear_errors():
    world = bf.World(gravity=(0, 0, 0))
    with pytest.raises(bf.Error, match="kinematic body has mass 0"):
        world.add_rigid_box((0.1, 0.1, 0.1), 1.0, (0, 0, 0), kinematic=True)
    with pytest.raises(bf.Error, match="span no volume"):
        world.add_rigid_mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]]), 1.0, (0, 0, 0))
    static = world.add_rigid_box((0.1, 0.1, 0.1), 0, (0, 0, 0))
    with pytest.raises(bf.Error, match="not dynamic"):
        world.add_hinge(static, (0, 0, 0), (0, 0, 1))
    body = world.add_body(bf.TetMesh.box((0.1, 0.1, 0.1), 2), bf.Material(1e5, 0.3, 1000), name="block")
    with pytest.raises(bf.Error, match="no node lies in the box"):
        body.attach_nodes_in_aabb((5, 5, 5), (6, 6, 6), static)
    other = bf.World()
    foreign = other.add_rigid_sphere(0.1, 1.0, (0, 0, 0))
    with pytest.raises(bf.Error, match="another world"):
        body.attach_node(0, foreign)
