// bulletfem.World, bulletfem.RigidBody, bulletfem.Follower.
#include "PyWorld.h"
#include "PyArrays.h"
#include "PyBindings.h"

#include "scene/SceneWorld.h"

#include <BulletFEM/btFemPenetration.h>

#include <pybind11/stl.h>
#include <chrono>
#include <cmath>

namespace bulletfem_py
{
namespace
{
using WorldPtr = std::shared_ptr<PyWorldCore>;

std::shared_ptr<PyWorldCore> makeWorld(py::object gravity)
{
	auto core = std::make_shared<PyWorldCore>();
	core->world().setGravity(toBtVector3(gravity, "World: gravity"));
	return core;
}

std::shared_ptr<PyWorldCore> loadSceneWorld(py::object path)
{
	return std::make_shared<PyWorldCore>(std::make_unique<SceneWorld>(loadSceneFile(toPath(path))));
}

PyBody addBody(const WorldPtr& world, const btFemTetMesh& mesh, const btFemMaterial& material, const std::string& name, py::object position,
			   bool volumeConstraint)
{
	world->requireIdle("World.add_body");
	material.validate("World.add_body: material");
	auto body = std::make_unique<btFemBody>(mesh, material);
	body->setName(name);
	if (!position.is_none()) body->transform(btTransform(btQuaternion::getIdentity(), toBtVector3(position, "World.add_body: position")));
	if (volumeConstraint) body->setVolumeConstraint(true);
	return PyBody{world, world->addBody(std::move(body))};
}

void removeBody(const WorldPtr& world, const PyBody& body)
{
	world->requireIdle("World.remove_body");
	if (body.m_world != world) throw btFemError("World.remove_body: the body belongs to another world");
	world->removeBody(body.m_entry);
}

int step(const WorldPtr& world, double timeStep, int maxSubsteps, double fixedTimeStep)
{
	PyBusyScope busy(*world, "World.step");
	int substeps = 0;
	{
		// No Python object is touched in here: only the C++ world, which the busy flag guards.
		py::gil_scoped_release release;
		const auto start = std::chrono::steady_clock::now();
		world->driveKinematicBodies(timeStep);
		substeps = world->world().stepSimulation(btScalar(timeStep), maxSubsteps, btScalar(fixedTimeStep));
		world->m_lastStepSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
	}
	return substeps;
}

py::list bodyList(const WorldPtr& world)
{
	py::list out;
	for (const auto& entry : world->bodies())
		if (entry->m_body) out.append(PyBody{world, entry});
	return out;
}

py::list rigidList(const WorldPtr& world)
{
	py::list out;
	for (const auto& entry : world->rigidBodies()) out.append(PyRigid{world, entry});
	return out;
}

py::dict penetration(const WorldPtr& world)
{
	world->requireIdle("World.penetration");
	const btFemPenetrationResult r = btFemMeasurePenetration(world->world());
	py::dict out;
	out["depth"] = r.m_depth;
	out["body"] = r.m_body ? py::object(py::str(r.m_body->getName())) : py::object(py::none());
	out["node"] = r.m_node;
	out["point"] = tupleOf(r.m_point);
	out["num_penetrating_nodes"] = r.m_numPenetratingNodes;
	return out;
}

PyRigid addStaticPlane(const WorldPtr& world, py::object normal, double offset, const std::string& name)
{
	world->requireIdle("World.add_static_plane");
	btVector3 n = toBtVector3(normal, "World.add_static_plane: normal");
	if (n.length2() <= 0) throw py::value_error("World.add_static_plane: normal must not be zero");
	if (!std::isfinite(offset)) throw py::value_error("World.add_static_plane: offset must be finite");
	n.normalize();
	return PyRigid{world, world->addRigid(std::make_unique<btStaticPlaneShape>(n, btScalar(offset)), 0, btVector3(0, 0, 0), name)};
}

void checkMass(double mass, const char* what, bool kinematic = false)
{
	if (!std::isfinite(mass) || mass < 0) throw btFemError(std::string(what) + ": mass must be finite and >= 0 (0: static), got " + std::to_string(mass));
	if (kinematic && mass != 0) throw btFemError(std::string(what) + ": a kinematic body has mass 0 (its motion is prescribed), got " + std::to_string(mass));
}

PyRigid addRigidBox(const WorldPtr& world, py::object halfExtents, double mass, py::object position, const std::string& name, bool kinematic)
{
	world->requireIdle("World.add_rigid_box");
	const btVector3 h = toBtVector3(halfExtents, "World.add_rigid_box: half_extents");
	if (h.x() <= 0 || h.y() <= 0 || h.z() <= 0) throw btFemError("World.add_rigid_box: half_extents must be > 0");
	checkMass(mass, "World.add_rigid_box", kinematic);
	return PyRigid{world, world->addRigid(std::make_unique<btBoxShape>(h), mass, toBtVector3(position, "World.add_rigid_box: position"), name, kinematic)};
}

PyRigid addRigidSphere(const WorldPtr& world, double radius, double mass, py::object position, const std::string& name, bool kinematic)
{
	world->requireIdle("World.add_rigid_sphere");
	if (!std::isfinite(radius) || radius <= 0) throw btFemError("World.add_rigid_sphere: radius must be finite and > 0, got " + std::to_string(radius));
	checkMass(mass, "World.add_rigid_sphere", kinematic);
	return PyRigid{world, world->addRigid(std::make_unique<btSphereShape>(btScalar(radius)), mass,
										  toBtVector3(position, "World.add_rigid_sphere: position"), name, kinematic)};
}

PyRigid addRigidCapsule(const WorldPtr& world, double radius, double height, double mass, py::object position, const std::string& name, bool kinematic)
{
	world->requireIdle("World.add_rigid_capsule");
	if (!std::isfinite(radius) || radius <= 0) throw btFemError("World.add_rigid_capsule: radius must be finite and > 0, got " + std::to_string(radius));
	if (!std::isfinite(height) || height < 0) throw btFemError("World.add_rigid_capsule: height must be finite and >= 0, got " + std::to_string(height));
	checkMass(mass, "World.add_rigid_capsule", kinematic);
	return PyRigid{world, world->addRigid(std::make_unique<btCapsuleShape>(btScalar(radius), btScalar(height)), mass,
										  toBtVector3(position, "World.add_rigid_capsule: position"), name, kinematic)};
}

PyRigid addRigidMesh(const WorldPtr& world, py::object points, double mass, py::object position, const std::string& name, bool kinematic)
{
	world->requireIdle("World.add_rigid_mesh");
	const auto rows = toRowsOf3(points, -1, "World.add_rigid_mesh: points", "a (K, 3) float64 array of points (m), K >= 4, in the body's frame", 4);
	std::vector<btVector3> p = toBtVectors(rows);
	checkMass(mass, "World.add_rigid_mesh", kinematic);
	// The hull's volume must not be zero (flat or collinear points): Bullet would give it no
	// inertia and a degenerate shape.
	btVector3 lo = p[0], hi = p[0];
	for (const btVector3& q : p) lo.setMin(q), hi.setMax(q);
	const btVector3 e = hi - lo;
	if (!(e.x() > 0 && e.y() > 0 && e.z() > 0)) throw btFemError("World.add_rigid_mesh: the points span no volume (their box is flat)");
	auto hull = std::make_unique<btConvexHullShape>();
	for (const btVector3& q : p) hull->addPoint(q, false);
	hull->optimizeConvexHull();
	// Bullet grows a hull outward by its collision margin, 0.04 m by default: a 4 cm tool would
	// collide as a blob twice its size. 2 % of its smallest extent keeps GJK's rounding and the shape.
	hull->setMargin(std::min(hull->getMargin(), btScalar(0.02) * e[e.minAxis()]));
	hull->recalcLocalAabb();
	return PyRigid{world, world->addRigid(std::move(hull), mass, toBtVector3(position, "World.add_rigid_mesh: position"), name, kinematic)};
}

void addHinge(const WorldPtr& world, const PyRigid& body, py::object pivot, py::object axis)
{
	world->requireIdle("World.add_hinge");
	if (body.m_world != world) throw btFemError("World.add_hinge: the rigid body belongs to another world");
	btRigidBody& rb = body.get("World.add_hinge");
	if (!(rb.getInvMass() > 0)) throw btFemError("World.add_hinge: '" + body.m_entry->m_name + "' is not dynamic (mass 0): only a dynamic body swings on a hinge");
	const btVector3 a = toBtVector3(axis, "World.add_hinge: axis");
	if (!(a.length2() > 0)) throw btFemError("World.add_hinge: axis must not be zero");
	world->addHinge(rb, toBtVector3(pivot, "World.add_hinge: pivot"), a);
}

btQuaternion toQuaternion(py::object q, const char* what)
{
	const py::sequence s = q.cast<py::sequence>();
	if (s.size() != 4) throw btFemError(std::string(what) + ": expected a quaternion (x, y, z, w)");
	btQuaternion out(btScalar(s[0].cast<double>()), btScalar(s[1].cast<double>()), btScalar(s[2].cast<double>()), btScalar(s[3].cast<double>()));
	if (!std::isfinite(double(out.length2())) || !(out.length2() > 0)) throw btFemError(std::string(what) + ": the quaternion must be finite and not zero");
	return out.normalized();
}

void setPose(const PyRigid& r, py::object position, py::object orientation, bool teleport)
{
	btRigidBody& body = r.get("RigidBody.set_pose");
	btTransform T = body.getWorldTransform();
	T.setOrigin(toBtVector3(position, "RigidBody.set_pose: position"));
	if (!orientation.is_none()) T.setRotation(toQuaternion(orientation, "RigidBody.set_pose: orientation"));
	body.setWorldTransform(T);
	// A kinematic body is swept from where the last step left it to this pose over the next
	// step (unless teleported); any other body simply is here now.
	if (teleport || !r.m_entry->m_kinematic) body.setInterpolationWorldTransform(T);
	if (body.getMotionState()) body.getMotionState()->setWorldTransform(T);
	body.activate(true);
}

PyFollower addPathFollower(const WorldPtr& world, const PyBody& robot, py::object path, double maxDistance, double acceleration, double maxSpeed,
						   double goalTolerance)
{
	world->requireIdle("World.add_path_follower");
	if (robot.m_world != world) throw btFemError("World.add_path_follower: the robot belongs to another world");
	btFemBody& body = robot.get("World.add_path_follower");
	const auto rows = toRowsOf3(path, -1, "add_path_follower: path", "a (K, 3) float64 array of waypoints (m), K >= 1", 1);
	btFemPathFollowerSettings settings;
	settings.m_goalTolerance = goalTolerance;
	auto follower = std::make_unique<btFemPathFollower>(&body, toBtVectors(rows), btScalar(maxDistance), btScalar(acceleration), btScalar(maxSpeed), settings);
	return PyFollower{world, world->addFollower(std::move(follower), robot.m_entry)};
}

void bindRigid(py::module_& m)
{
	py::class_<PyRigid>(m, "RigidBody", R"doc(
A Bullet rigid body of a World: a static plane (World.add_static_plane), a box or a sphere
(mass 0: static; > 0: dynamic), a capsule or a convex hull; kinematic=True makes one the
application moves (set_pose, or a drive velocity: linear_velocity / angular_velocity), swept
through each step so that it pushes FEM bodies instead of cutting into them. The handle keeps
its World alive.
)doc")
		.def("set_pose", &setPose, py::arg("position"), py::arg("orientation") = py::none(), py::arg("teleport") = false,
			 "Puts the body at `position` (m) with `orientation` (quaternion (x, y, z, w); None keeps it). A kinematic body moves "
			 "there over the next step (swept through its substeps) unless teleport=True.")
		.def_property_readonly("orientation", [](const PyRigid& r) {
			const btQuaternion q = r.get("RigidBody.orientation").getWorldTransform().getRotation();
			return py::make_tuple(double(q.x()), double(q.y()), double(q.z()), double(q.w())); }, "Orientation as a quaternion (x, y, z, w).")
		.def_property_readonly("kinematic", [](const PyRigid& r) { return r.m_entry->m_kinematic; }, "True for a body the application moves.")
		.def_property(
			"angular_velocity",
			[](const PyRigid& r) { return r.m_entry->m_kinematic ? tupleOf(r.m_entry->m_driveAngular) : tupleOf(r.get("RigidBody.angular_velocity").getAngularVelocity()); },
			[](const PyRigid& r, py::object v) {
				btRigidBody& body = r.get("RigidBody.angular_velocity");
				if (r.m_entry->m_kinematic)
					r.m_entry->m_driveAngular = toBtVector3(v, "RigidBody.angular_velocity");
				else
					body.setAngularVelocity(toBtVector3(v, "RigidBody.angular_velocity"));
				body.activate(true);
			},
			"Angular velocity (rad/s). For a kinematic body: the drive World.step turns it at.")
		.def_property(
			"position", [](const PyRigid& r) { return tupleOf(r.get("RigidBody.position").getWorldTransform().getOrigin()); },
			[](const PyRigid& r, py::object p) {
				btRigidBody& body = r.get("RigidBody.position");
				btTransform t = body.getWorldTransform();
				t.setOrigin(toBtVector3(p, "RigidBody.position"));
				body.setWorldTransform(t);
				body.activate(true);
			},
			"Origin of the body's frame (m), as (x, y, z); settable (teleports the body).")
		.def_property(
			"linear_velocity",
			[](const PyRigid& r) { return r.m_entry->m_kinematic ? tupleOf(r.m_entry->m_driveLinear) : tupleOf(r.get("RigidBody.linear_velocity").getLinearVelocity()); },
			[](const PyRigid& r, py::object v) {
				btRigidBody& body = r.get("RigidBody.linear_velocity");
				if (r.m_entry->m_kinematic)
					r.m_entry->m_driveLinear = toBtVector3(v, "RigidBody.linear_velocity");
				else
					body.setLinearVelocity(toBtVector3(v, "RigidBody.linear_velocity"));
				body.activate(true);
			},
			"Linear velocity (m/s). For a kinematic body: the drive World.step moves it at (each step puts it v dt further).")
		.def_property_readonly("mass", [](const PyRigid& r) {
			const btScalar inverse = r.get("RigidBody.mass").getInvMass();
			return inverse > 0 ? 1.0 / double(inverse) : 0.0; }, "Mass (kg); 0 for a static body.")
		.def_property(
			"friction", [](const PyRigid& r) { return double(r.get("RigidBody.friction").getFriction()); },
			[](const PyRigid& r, double f) { r.get("RigidBody.friction").setFriction(btScalar(f)); }, "Coulomb friction coefficient.")
		.def_property_readonly("name", [](const PyRigid& r) { return r.m_entry->m_name; }, "Name given when it was added.")
		.def("__repr__", [](const PyRigid& r) { return "<bulletfem.RigidBody '" + r.m_entry->m_name + "'>"; });
}

void bindFollower(py::module_& m)
{
	py::class_<PyFollower>(m, "Follower", R"doc(
A path follower (paper section III.B) driving a robot body along a guide path: every substep it
applies one acceleration to every robot node so that the control node (the node nearest the
robot's geometric centre) follows the path within max_distance at up to max_speed. Made by
World.add_path_follower; removed with its robot.
)doc")
		.def_property_readonly("goal_reached", [](const PyFollower& f) { return f.get("Follower.goal_reached").goalReached(); },
							   "True once the control node came within the goal tolerance of the path's end.")
		.def_property_readonly("control_node", [](const PyFollower& f) { return f.get("Follower.control_node").getControlNode(); },
							   "Index of the robot node that follows the path.")
		.def_property_readonly("progress", [](const PyFollower& f) { return f.get("Follower.progress").getProgress(); },
							   "Arc-length progress along the path (m), monotone.")
		.def_property_readonly("distance_to_path", [](const PyFollower& f) { return f.get("Follower.distance_to_path").getDistanceToPath(); },
							   "Distance from the control node to the path at the last update (m).")
		.def_property_readonly("path_length", [](const PyFollower& f) { return f.get("Follower.path_length").getPath().getLength(); },
							   "Length of the guide path (m).")
		.def_property_readonly("last_acceleration", [](const PyFollower& f) { return tupleOf(f.get("Follower.last_acceleration").getLastAcceleration()); },
							   "The acceleration applied in the last substep (m/s^2).")
		.def_property_readonly("valid", [](const PyFollower& f) { return f.m_entry->m_follower != nullptr; }, "False once its robot was removed.");
}
}  // namespace

void bindWorld(py::module_& m)
{
	bindRigid(m);
	bindFollower(m);
	py::class_<PyWorldCore, std::shared_ptr<PyWorldCore>>(m, "World", R"doc(
A Bullet dynamics world with FEM bodies (btFemDynamicsWorld): Bullet's rigid pipeline, then the
actions (path followers), then every FEM body's implicit corotational step with barrier contact
(FEM-FEM and FEM-rigid), each fixed substep. Units: metres, seconds, kilograms, pascals.

The World owns every body, rigid body and follower added to it; handles keep it alive.
World.step releases the GIL; while it runs, using the same world from another thread raises
bulletfem.Error (other worlds are independent).

    world = bulletfem.World(gravity=(0, 0, -9.81))
    body = world.add_body(bulletfem.TetMesh.box((0.1, 0.1, 0.1), 3),
                          bulletfem.Material(5e4, 0.3, 1000), name="cube", position=(0, 0, 0.3))
    world.add_static_plane((0, 0, 1), 0)
    for _ in range(120):
        world.step(1 / 60)
    print(body.center_of_mass)
)doc")
		.def(py::init(&makeWorld), py::arg("gravity") = py::make_tuple(0.0, 0.0, -9.81), "A new empty world; gravity in m/s^2.")
		.def_static("from_scene", &loadSceneWorld, py::arg("path"),
					"A world built from a scene file (docs/scene-format.md) by femplan's own loader: its FEM bodies (placed, "
					"clamped, materials, friction, volume constraint, solver tolerances) and rigid bodies, gravity from the scene. "
					"No planning, no follower (see run_scene for a whole run). Scene bodies cannot be removed.")
		.def("add_body", &addBody, py::arg("mesh"), py::arg("material"), py::arg("name") = "", py::arg("position") = py::none(),
			 py::arg("volume_constraint") = false,
			 "Builds an FEM body from a TetMesh (copied) and a Material, moves it by `position` (m) if given, optionally with "
			 "the volume constraint (1e-3 relative), and adds it. Returns its Body handle.")
		.def("remove_body", &removeBody, py::arg("body"),
			 "Removes and destroys a body (and any follower driving it). The handle then raises bulletfem.Error on use.")
		.def("add_static_plane", &addStaticPlane, py::arg("normal"), py::arg("offset"), py::arg("name") = "plane",
			 "Adds a static plane normal . x = offset (normal normalised; the solid is on the other side). Returns a RigidBody.")
		.def("add_rigid_box", &addRigidBox, py::arg("half_extents"), py::arg("mass"), py::arg("position"), py::arg("name") = "box",
			 py::arg("kinematic") = false,
			 "Adds a box of `half_extents` (m) and `mass` (kg; 0: static) centred at `position` (m); kinematic=True (mass 0): moved "
			 "by the application. Returns a RigidBody.")
		.def("add_rigid_sphere", &addRigidSphere, py::arg("radius"), py::arg("mass"), py::arg("position"), py::arg("name") = "sphere",
			 py::arg("kinematic") = false,
			 "Adds a sphere of `radius` (m) and `mass` (kg; 0: static) centred at `position` (m); kinematic as for add_rigid_box.")
		.def("add_rigid_capsule", &addRigidCapsule, py::arg("radius"), py::arg("height"), py::arg("mass"), py::arg("position"),
			 py::arg("name") = "capsule", py::arg("kinematic") = false,
			 "Adds a capsule (Bullet's btCapsuleShape: its axis along the body's y, `height` (m) between the cap centres) of "
			 "`radius` (m) and `mass` (kg) centred at `position`; orient it with RigidBody.set_pose. kinematic as for add_rigid_box.")
		.def("add_rigid_mesh", &addRigidMesh, py::arg("points"), py::arg("mass"), py::arg("position"), py::arg("name") = "mesh",
			 py::arg("kinematic") = false,
			 "Adds the convex hull of `points` ((K, 3) float64, m, in the body's frame; e.g. TetMesh.nodes or a surface's vertices) "
			 "as a btConvexHullShape of `mass` (kg), its frame at `position`, with a collision margin of 2 % of its smallest extent "
			 "(Bullet's default 0.04 m grows a hull outward by that much). kinematic as for add_rigid_box.")
		.def("add_hinge", &addHinge, py::arg("rigid_body"), py::arg("pivot"), py::arg("axis"),
			 "Joins a dynamic rigid body to the world by a btHingeConstraint about `axis` through `pivot` (world coordinates, m). "
			 "It is solved with the FEM bodies attached to the rigid body (Body.attach_nodes_in_aabb), at any mass ratio.")
		.def("add_path_follower", &addPathFollower, py::arg("robot"), py::arg("path"), py::arg("max_distance"), py::arg("acceleration"),
			 py::arg("max_speed"), py::arg("goal_tolerance") = 0.0,
			 "Drives `robot` along `path` ((K, 3) float64 waypoints in m, e.g. plan_guide_path(...)['path']): max_distance d_max (m), "
			 "acceleration (m/s^2), max_speed (m/s), goal_tolerance (m, 0: d_max / 2). Returns a Follower.")
		.def("step", &step, py::arg("time_step"), py::arg("max_substeps") = 1, py::arg("fixed_time_step") = 1.0 / 60.0,
			 "Advances the world by `time_step` seconds in fixed substeps of `fixed_time_step` (at most `max_substeps`; 0: one "
			 "substep of time_step), like Bullet's stepSimulation. Returns the number of substeps taken. Releases the GIL. "
			 "A non-finite state raises bulletfem.Error naming the body and substep.")
		.def_property_readonly("bodies", &bodyList, "The FEM bodies of the world (Body handles), in the order added.")
		.def_property_readonly("rigid_bodies", &rigidList, "The rigid bodies of the world (RigidBody handles), in the order added.")
		.def("max_penetration", [](const WorldPtr& w) { return penetration(w)["depth"].cast<double>(); },
			 "Deepest surface node of any FEM body inside another body (FEM or rigid) right now (m); 0 when nothing penetrates.")
		.def("penetration", &penetration, "The penetration measure as a dict: depth (m), body, node, point, num_penetrating_nodes.")
		.def_property(
			"gravity", [](const WorldPtr& w) { return tupleOf(w->world().getGravity()); },
			[](const WorldPtr& w, py::object g) { w->requireIdle("World.gravity"); w->world().setGravity(toBtVector3(g, "World.gravity")); },
			"Gravity (m/s^2).")
		.def_property_readonly("num_substeps", [](const WorldPtr& w) { return w->world().getNumSubsteps(); }, "Substeps taken since construction.")
		.def_property_readonly("last_step_seconds", [](const WorldPtr& w) { return w->m_lastStepSeconds; },
							   "Wall time of the C++ stepSimulation inside the last World.step (s), without the binding's own cost.")
		.def_property_readonly("last_fem_solve_seconds", [](const WorldPtr& w) { return w->world().getLastFemSolveSeconds(); },
							   "Wall time of the last substep's FEM step, all bodies, contact included (s).")
		.def_property(
			"contact_enabled", [](const WorldPtr& w) { return w->world().getContactSettings().m_enabled; },
			[](const WorldPtr& w, bool on) { w->requireIdle("World.contact_enabled"); w->world().getContactSettings().m_enabled = on; },
			"FEM contact (FEM-FEM and FEM-rigid) on or off.");
}

}  // namespace bulletfem_py
