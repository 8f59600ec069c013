// bulletfem.Material and bulletfem.Body.
#include "PyArrays.h"
#include "PyBindings.h"
#include "PyWorld.h"

#include <pybind11/stl.h>
#include <functional>

namespace bulletfem_py
{
namespace
{
/// IndexError for a node index out of range (btFemBody would raise bulletfem.Error; Python code
/// expects IndexError for an index).
int checkedNode(const btFemBody& body, long node, const char* what)
{
	if (node < 0 || node >= body.getNumNodes())
		throw py::index_error(std::string(what) + ": node " + std::to_string(node) + " out of range (the body has " +
							  std::to_string(body.getNumNodes()) + " nodes)");
	return int(node);
}

std::string stateExpectation(const btFemBody& body)
{
	return "an (N, 3) float64 array with N = " + std::to_string(body.getNumNodes()) + " nodes";
}

void setPositions(const PyBody& handle, py::object a)
{
	btFemBody& body = handle.get("Body.set_positions");
	body.setPositions(flatten(toRowsOf3(a, body.getNumNodes(), "set_positions: a", stateExpectation(body))));
}

void setVelocities(const PyBody& handle, py::object a)
{
	btFemBody& body = handle.get("Body.set_velocities");
	body.setVelocities(flatten(toRowsOf3(a, body.getNumNodes(), "set_velocities: a", stateExpectation(body))));
}

py::dict solveStatic(const PyBody& handle, py::object gravity, bool corotational, int loadSteps, double tolerance, int maxIterations)
{
	btFemBody& body = handle.get("Body.solve_static");
	btFemStaticSettings settings;
	settings.m_corotational = corotational;
	settings.m_loadSteps = loadSteps;
	settings.m_tolerance = tolerance;
	settings.m_maxIterations = maxIterations;
	const btVector3 g = toBtVector3(gravity, "Body.solve_static: gravity");
	btFemStaticResult result;
	PyBusyScope busy(*handle.m_world, "Body.solve_static");
	{
		py::gil_scoped_release release;  // the world is marked busy: no other thread touches the body
		result = body.solveStatic(g, settings);
	}
	py::dict out;
	out["converged"] = result.m_converged;
	out["iterations"] = result.m_iterations;
	out["cg_iterations"] = result.m_cgIterations;
	out["residual"] = result.m_residual;
	return out;
}

py::dict lastStepStats(const PyBody& handle)
{
	const btFemStepStats& s = handle.get("Body.last_step_stats").getLastStepStats();
	py::dict out;
	out["cg_iterations"] = s.m_cgIterations;
	out["cg_residual"] = s.m_cgResidual;
	out["cg_converged"] = s.m_cgConverged;
	out["direct_fallback"] = s.m_directFallback;
	out["inverted_tets"] = s.m_numInvertedTets;
	out["volume_error"] = s.m_volumeError;
	return out;
}

void bindBodyState(py::class_<PyBody>& c)
{
	c.def_property_readonly("positions", [](const PyBody& b) { return rowsFromFlat(b.get("Body.positions").getPositions()); },
							"Current node positions, an (N, 3) float64 array in metres. A copy (O(N) per read): "
							"writing into it does not move the body; use set_positions.")
		.def_property_readonly("velocities", [](const PyBody& b) { return rowsFromFlat(b.get("Body.velocities").getVelocities()); },
							   "Current node velocities, an (N, 3) float64 array in m/s. A copy (O(N) per read).")
		.def("set_positions", &setPositions, py::arg("a"),
			 "Sets every node position from an (N, 3) float64 array (m), copied in (O(N)). Wrong shape or dtype: "
			 "ValueError; a non-finite entry: ValueError.")
		.def("set_velocities", &setVelocities, py::arg("a"), "Sets every node velocity from an (N, 3) float64 array (m/s), copied in (O(N)).")
		.def(
			"node_position", [](const PyBody& b, long i) { const btFemBody& body = b.get("Body.node_position"); return tupleOf(body.getNodePosition(checkedNode(body, i, "Body.node_position"))); },
			py::arg("i"), "Position of node i (m), as (x, y, z).")
		.def("set_linear_velocity", [](const PyBody& b, py::object v) { b.get("Body.set_linear_velocity").setLinearVelocity(toBtVector3(v, "Body.set_linear_velocity: velocity")); },
			 py::arg("velocity"), "Sets every node's velocity to `velocity` (m/s): a rigid launch.")
		.def(
			"translate",
			[](const PyBody& b, py::object offset) {
				b.get("Body.translate").transform(btTransform(btQuaternion::getIdentity(), toBtVector3(offset, "Body.translate: offset")));
			},
			py::arg("offset"), "Moves the body rigidly by `offset` (m), without straining it.")
		.def(
			"rotate",
			[](const PyBody& b, py::object axis, double angle) {
				btVector3 a = toBtVector3(axis, "Body.rotate: axis");
				if (a.length2() <= 0) throw py::value_error("Body.rotate: axis must not be zero");
				b.get("Body.rotate").transform(btTransform(btQuaternion(a.normalized(), btScalar(angle))));
			},
			py::arg("axis"), py::arg("angle"), "Rotates the body rigidly about the world origin, `angle` radians about `axis`.");
}

void bindBodyConditions(py::class_<PyBody>& c)
{
	c.def(
		 "fix_nodes_in_aabb",
		 [](const PyBody& b, py::object lo, py::object hi) {
			 return b.get("Body.fix_nodes_in_aabb").fixNodesInAabb(toBtVector3(lo, "fix_nodes_in_aabb: lo"), toBtVector3(hi, "fix_nodes_in_aabb: hi"));
		 },
		 py::arg("lo"), py::arg("hi"),
		 "Fixes (clamps) every node whose current position is inside the box [lo, hi] (m); returns how many. "
		 "Fixed nodes are kinematic: the solver never moves them.")
		.def("fix_node", [](const PyBody& b, long i) { btFemBody& body = b.get("Body.fix_node"); body.fixNode(checkedNode(body, i, "Body.fix_node")); }, py::arg("i"),
			 "Fixes node i (IndexError when out of range).")
		.def("unfix_node", [](const PyBody& b, long i) { btFemBody& body = b.get("Body.unfix_node"); body.unfixNode(checkedNode(body, i, "Body.unfix_node")); }, py::arg("i"),
			 "Frees node i again.")
		.def("is_node_fixed", [](const PyBody& b, long i) { const btFemBody& body = b.get("Body.is_node_fixed"); return body.isNodeFixed(checkedNode(body, i, "Body.is_node_fixed")); },
			 py::arg("i"), "True when node i is fixed.")
		.def_property_readonly("num_fixed_nodes", [](const PyBody& b) { return b.get("Body.num_fixed_nodes").getNumFixedNodes(); }, "Number of fixed nodes.")
		.def("attach_nodes_in_aabb", [](const PyBody& b, py::object lo, py::object hi, const PyRigid& rigid) {
				if (rigid.m_world != b.m_world) throw btFemError("Body.attach_nodes_in_aabb: the rigid body belongs to another world");
				return b.get("Body.attach_nodes_in_aabb").attachNodesInAabbToRigidBody(toBtVector3(lo, "Body.attach_nodes_in_aabb: min"),
																					  toBtVector3(hi, "Body.attach_nodes_in_aabb: max"), &rigid.get("Body.attach_nodes_in_aabb")); },
			py::arg("min"), py::arg("max"), py::arg("rigid_body"),
			"Attaches every node inside the box (current positions, m) to `rigid_body`: they move with it and it feels this body, "
			"two-way inside the implicit solve (btFemBody::attachNodesInAabbToRigidBody). The two then do not collide. Returns how "
			"many; raises bulletfem.Error when the box holds no node or a fixed one.")
		.def("attach_node", [](const PyBody& b, long i, const PyRigid& rigid) {
				if (rigid.m_world != b.m_world) throw btFemError("Body.attach_node: the rigid body belongs to another world");
				btFemBody& body = b.get("Body.attach_node");
				body.attachNodeToRigidBody(checkedNode(body, i, "Body.attach_node"), &rigid.get("Body.attach_node")); },
			py::arg("i"), py::arg("rigid_body"), "Attaches node i where it is now to `rigid_body` (see attach_nodes_in_aabb).")
		.def("detach", [](const PyBody& b, const PyRigid& rigid) { return b.get("Body.detach").detachFromRigidBody(&rigid.get("Body.detach")); },
			py::arg("rigid_body"), "Removes every attachment to `rigid_body`; returns how many.")
		.def_property_readonly("num_attachments", [](const PyBody& b) { return int(b.get("Body.num_attachments").getAttachments().size()); },
							   "Number of nodes attached to rigid bodies.")
		.def(
			"add_node_force",
			[](const PyBody& b, long i, py::object f) {
				btFemBody& body = b.get("Body.add_node_force");
				body.addNodeForce(checkedNode(body, i, "Body.add_node_force"), toBtVector3(f, "add_node_force: f"));
			},
			py::arg("i"), py::arg("f"),
			"Adds a force f (N) on node i that acts in every substep of the next World.step, then is cleared (like btRigidBody.applyForce).")
		.def("clear_forces", [](const PyBody& b) { b.get("Body.clear_forces").clearForces(); }, "Removes the forces added with add_node_force.")
		.def(
			"set_volume_constraint",
			[](const PyBody& b, bool enabled, int regions, double tolerance) { b.get("Body.set_volume_constraint").setVolumeConstraint(enabled, regions, tolerance); },
			py::arg("enabled"), py::arg("regions") = 1, py::arg("tolerance") = 1e-3,
			"Keeps the volume of `regions` compact tet groups within `tolerance` (relative) of rest after every substep.")
		.def("solve_static", &solveStatic, py::arg("gravity") = py::make_tuple(0, 0, 0), py::arg("corotational") = true, py::arg("load_steps") = 1,
			 py::arg("tolerance") = 1e-8, py::arg("max_iterations") = 100,
			 "Moves the body to static equilibrium under `gravity` (m/s^2) plus the forces added with add_node_force, fixed nodes held "
			 "(quasi-Newton on the warped stiffness; corotational=False: linear FEM). Returns a dict: converged, iterations, "
			 "cg_iterations, residual. Runs with the GIL released.");
}

void bindBodyMeasures(py::class_<PyBody>& c)
{
	c.def_property_readonly("volume", [](const PyBody& b) { return double(b.get("Body.volume").getVolume()); }, "Current volume (m^3).")
		.def_property_readonly("rest_volume", [](const PyBody& b) { return double(b.get("Body.rest_volume").getRestVolume()); }, "Rest volume (m^3).")
		.def_property_readonly("elastic_energy", [](const PyBody& b) { return double(b.get("Body.elastic_energy").getElasticEnergy()); },
							   "Corotated strain energy at the current positions (J).")
		.def_property_readonly("kinetic_energy", [](const PyBody& b) { return double(b.get("Body.kinetic_energy").getKineticEnergy()); },
							   "Kinetic energy 1/2 sum m_i v_i^2 with lumped masses (J).")
		.def_property_readonly("center_of_mass", [](const PyBody& b) { return tupleOf(b.get("Body.center_of_mass").getCenterOfMass()); },
							   "Centre of mass (m), as (x, y, z).")
		.def_property_readonly("mass", [](const PyBody& b) { return double(b.get("Body.mass").getTotalMass()); }, "Total mass (kg).")
		.def_property_readonly("num_nodes", [](const PyBody& b) { return b.get("Body.num_nodes").getNumNodes(); }, "Number of nodes.")
		.def_property_readonly("num_tets", [](const PyBody& b) { return b.get("Body.num_tets").getNumTets(); }, "Number of tetrahedra.")
		.def_property_readonly("num_fractures", [](const PyBody& b) { return b.get("Body.num_fractures").getNumFractures(); },
							   "Separations this body has had (fracture, Material(toughness=...)).")
		.def_property_readonly("num_components", [](const PyBody& b) { return b.get("Body.num_components").getNumComponents(); },
							   "Connected pieces of this body (1 until a crack goes right through).")
		.def_property_readonly("rest_positions", [](const PyBody& b) { return rowsFromVectors(b.get("Body.rest_positions").getMesh().getNodes()); },
							   "Rest node positions of the mesh the body was built from, (N, 3) float64 (m), a copy.")
		.def_property_readonly("mesh", [](const PyBody& b) { return b.get("Body.mesh").getMesh(); }, "A copy of the body's rest TetMesh.")
		.def_property("name", [](const PyBody& b) { return b.get("Body.name").getName(); },
					  [](const PyBody& b, const std::string& name) { b.get("Body.name").setName(name); }, "Name used in messages and metrics.")
		.def_property("friction", [](const PyBody& b) { return double(b.get("Body.friction").getFriction()); },
					  [](const PyBody& b, double f) { b.get("Body.friction").setFriction(btScalar(f)); }, "Coulomb friction coefficient of contact.")
		.def_property("restitution", [](const PyBody& b) { return double(b.get("Body.restitution").getRestitution()); },
					  [](const PyBody& b, double r) { b.get("Body.restitution").setRestitution(btScalar(r)); }, "Contact restitution in [0, 1].")
		.def_property_readonly("last_step_stats", &lastStepStats,
							   "Statistics of the last substep: cg_iterations, cg_residual, cg_converged, direct_fallback, inverted_tets, volume_error.")
		.def_property_readonly("valid", [](const PyBody& b) { return b.m_entry->m_body != nullptr; }, "False once the body was removed from its world.")
		.def("__repr__", [](const PyBody& b) {
			if (!b.m_entry->m_body) return std::string("<bulletfem.Body (removed)>");
			return "<bulletfem.Body '" + b.m_entry->m_body->getName() + "' " + std::to_string(b.m_entry->m_body->getNumNodes()) + " nodes>";
		})
		.def("__eq__", [](const PyBody& a, const PyBody& b) { return a.m_entry == b.m_entry; })
		.def("__hash__", [](const PyBody& b) { return std::hash<const void*>()(b.m_entry.get()); });
}
}  // namespace

void bindMaterial(py::module_& m)
{
	py::class_<btFemMaterial>(m, "Material", R"doc(
Isotropic elastic material of an FEM body, with Rayleigh damping C = alpha M + beta K.

youngs_modulus: E in pascals, > 0. poisson_ratio: nu in (-1, 0.5) (0.5 is incompressible and
singular). density: rho in kg/m^3, > 0. mass_damping: alpha in 1/s, >= 0 (drag on absolute
velocity). stiffness_damping: beta in seconds, >= 0 (damps the strain rate). model: the strain
energy, "corotational" (the paper's, default), "stable_neo_hookean" or "fixed_corotated"; all
three have the small-strain moduli E and nu. toughness: the largest principal stress (Pa) at
which a tet separates from its neighbours along a face (fracture, docs/fracture.md); 0, the
default, never breaks. Out-of-range or non-finite values, or an unknown
model, raise bulletfem.Error naming the field.
)doc")
		.def(py::init([](double e, double nu, double rho, double alpha, double beta, const std::string& model, double toughness) {
				 btFemMaterial material{btScalar(e), btScalar(nu), btScalar(rho), btScalar(alpha), btScalar(beta)};
				 material.m_toughness = btScalar(toughness);
				 if (!btFemMaterialModelFromName(model, material.m_model))
					 throw btFemError("Material: model \"" + model + "\" is not a material model (expected one of " + btFemMaterialModelNames() + ")");
				 material.validate("Material");
				 return material;
			 }),
			 py::arg("youngs_modulus"), py::arg("poisson_ratio"), py::arg("density"), py::arg("mass_damping") = 0.0, py::arg("stiffness_damping") = 0.0,
			 py::arg("model") = "corotational", py::arg("toughness") = 0.0)
		.def_property_readonly("toughness", [](const btFemMaterial& mat) { return double(mat.m_toughness); },
							   "Principal stress at which a tet fractures (Pa); 0: never.")
		.def_property_readonly("model", [](const btFemMaterial& mat) { return std::string(btFemMaterialModelName(mat.m_model)); },
							   "The strain energy: \"corotational\", \"stable_neo_hookean\" or \"fixed_corotated\".")
		.def_property_readonly("youngs_modulus", [](const btFemMaterial& mat) { return double(mat.m_youngsModulus); }, "Young's modulus E (Pa).")
		.def_property_readonly("poisson_ratio", [](const btFemMaterial& mat) { return double(mat.m_poissonRatio); }, "Poisson's ratio nu.")
		.def_property_readonly("density", [](const btFemMaterial& mat) { return double(mat.m_density); }, "Density rho (kg/m^3).")
		.def_property_readonly("mass_damping", [](const btFemMaterial& mat) { return double(mat.m_massDamping); }, "Rayleigh mass damping alpha (1/s).")
		.def_property_readonly("stiffness_damping", [](const btFemMaterial& mat) { return double(mat.m_stiffnessDamping); }, "Rayleigh stiffness damping beta (s).")
		.def_property_readonly("lame_lambda", &btFemMaterial::lameLambda, "Lame's first parameter lambda = E nu / ((1 + nu)(1 - 2 nu)) (Pa).")
		.def_property_readonly("lame_mu", &btFemMaterial::lameMu, "Shear modulus mu = E / (2 (1 + nu)) (Pa).")
		.def("__repr__", [](const btFemMaterial& mat) {
			return "bulletfem.Material(youngs_modulus=" + std::to_string(mat.m_youngsModulus) + ", poisson_ratio=" + std::to_string(mat.m_poissonRatio) +
				   ", density=" + std::to_string(mat.m_density) + ", mass_damping=" + std::to_string(mat.m_massDamping) +
				   ", stiffness_damping=" + std::to_string(mat.m_stiffnessDamping) + ", model=\"" + btFemMaterialModelName(mat.m_model) + "\", toughness=" + std::to_string(mat.m_toughness) + ")";
		});
}

void bindBody(py::module_& m)
{
	py::class_<PyBody> c(m, "Body", R"doc(
A corotational tetrahedral FEM body in a World (World.add_body returns one). The handle keeps
its World alive. State is double precision; positions and velocities are (N, 3) float64
copies (O(N) per access). After World.remove_body every use of the handle raises bulletfem.Error.
)doc");
	bindBodyState(c);
	bindBodyConditions(c);
	bindBodyMeasures(c);
}

}  // namespace bulletfem_py
