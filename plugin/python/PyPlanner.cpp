// bulletfem.plan_guide_path: btFemGuidePathPlanner (OMPL) for Python.
#include "PyArrays.h"
#include "PyBindings.h"
#include "PyWorld.h"

#include <BulletFEM/btFemGuidePathPlanner.h>

#include <pybind11/stl.h>
#include <algorithm>
#include <memory>

namespace bulletfem_py
{
namespace
{
const char* statusName(btFemGuidePathStatus status)
{
	switch (status)
	{
		case btFemGuidePathStatus::Found: return "found";
		case btFemGuidePathStatus::InvalidStart: return "invalid_start";
		case btFemGuidePathStatus::InvalidGoal: return "invalid_goal";
		case btFemGuidePathStatus::NoPath: return "no_path";
	}
	return "unknown";
}

/// The obstacles argument split into FEM bodies and rigid bodies (both may be given).
struct ObstacleLists
{
	std::vector<btFemBody*> m_fem;
	std::vector<std::pair<const btCollisionObject*, std::string>> m_rigid;
	std::vector<PyWorldCore*> m_worlds;  ///< every world an obstacle is in (usually the robot's)

	void addWorld(PyWorldCore* world)
	{
		if (std::find(m_worlds.begin(), m_worlds.end(), world) == m_worlds.end()) m_worlds.push_back(world);
	}
};

ObstacleLists toObstacles(const py::iterable& obstacles)
{
	ObstacleLists out;
	for (const py::handle item : obstacles)
	{
		if (py::isinstance<PyBody>(item))
		{
			const PyBody& body = item.cast<const PyBody&>();
			out.m_fem.push_back(&body.get("plan_guide_path: obstacles"));
			out.addWorld(body.m_world.get());
		}
		else if (py::isinstance<PyRigid>(item))
		{
			const PyRigid& rigid = item.cast<const PyRigid&>();
			out.m_rigid.emplace_back(&rigid.get("plan_guide_path: obstacles"), rigid.m_entry->m_name);
			out.addWorld(rigid.m_world.get());
		}
		else
			throw py::type_error("plan_guide_path: obstacles must be Body or RigidBody handles, got " + describeShape(item));
	}
	return out;
}

py::dict toDict(const btFemGuidePathResult& result, int controlNode)
{
	py::dict out;
	out["found"] = result.found;
	out["status"] = statusName(result.status);
	out["path"] = rowsFromVectors(result.path);
	out["length"] = result.length;
	out["planning_time"] = result.planningTime;
	out["error"] = result.error;
	out["control_node"] = controlNode;
	out["predicted_energy"] = result.predictedEnergy;
	out["cost"] = result.cost;
	out["clearance"] = result.clearance;
	return out;
}

py::dict planGuidePath(const PyBody& robot, const py::iterable& obstacles, py::object boundsMin, py::object boundsMax, py::object goal,
					   const std::string& plannerName, unsigned int seed, double timeLimit, bool simplify, double interpolationStep,
					   const std::string& shrinkMethod, const std::string& objective, double energyWeight, double clearance)
{
	btFemGuidePathSettings settings;
	if (shrinkMethod != "heuristic" && shrinkMethod != "physical")
		throw btFemError("plan_guide_path: shrink_method '" + shrinkMethod + "' is unknown (expected \"heuristic\" or \"physical\")");
	settings.m_shrinkMethod = shrinkMethod == "heuristic" ? btFemShrinkMethod::Heuristic : btFemShrinkMethod::Physical;
	if (objective != "length" && objective != "energy")
		throw btFemError("plan_guide_path: objective '" + objective + "' is unknown (expected \"length\" or \"energy\")");
	settings.m_objective = objective == "energy" ? btFemPlanningObjective::Energy : btFemPlanningObjective::Length;
	settings.m_energyWeight = energyWeight;
	settings.m_clearance = clearance;
	settings.m_plannerName = plannerName;
	settings.m_seed = seed;
	settings.m_timeLimit = timeLimit;
	settings.m_simplify = simplify;
	settings.m_interpolationStep = interpolationStep;
	// Everything Python is read here, with the GIL held; the search below sees only C++ data.
	btFemBody& robotBody = robot.get("plan_guide_path: robot");
	ObstacleLists lists = toObstacles(obstacles);
	lists.addWorld(robot.m_world.get());
	const btVector3 lo = toBtVector3(boundsMin, "plan_guide_path: bounds_min");
	const btVector3 hi = toBtVector3(boundsMax, "plan_guide_path: bounds_max");
	const btVector3 target = toBtVector3(goal, "plan_guide_path: goal");
	// Every world involved is busy while the search reads its bodies without the GIL.
	std::vector<std::unique_ptr<PyBusyScope>> busy;
	for (PyWorldCore* world : lists.m_worlds) busy.push_back(std::make_unique<PyBusyScope>(*world, "plan_guide_path"));
	btFemGuidePathResult result;
	int controlNode = -1;
	{
		py::gil_scoped_release release;
		const std::lock_guard<std::mutex> serialised(plannerMutex());
		btFemGuidePathPlanner planner(&robotBody, lists.m_fem, lo, hi, settings);
		for (const auto& rigid : lists.m_rigid) planner.addRigidObstacle(rigid.first, rigid.second);
		controlNode = planner.getControlNode();
		result = planner.plan(target);
	}
	return toDict(result, controlNode);
}
}  // namespace

std::mutex& plannerMutex()
{
	static std::mutex mutex;
	return mutex;
}

void bindPlanner(py::module_& m)
{
	m.def("plan_guide_path", &planGuidePath, py::arg("robot"), py::arg("obstacles"), py::arg("bounds_min"), py::arg("bounds_max"), py::arg("goal"),
		  py::arg("planner") = "PRM", py::arg("seed") = 1u, py::arg("time_limit") = 1.0, py::arg("simplify") = true, py::arg("interpolation_step") = 0.0,
		  py::arg("shrink_method") = "physical", py::arg("objective") = "length", py::arg("energy_weight") = 1.0, py::arg("clearance") = 0.0,
		  R"doc(Plans a guide path for a deformable robot among deformable obstacles (paper section III.A).

robot: the Body that moves; it starts from its control node (the node nearest its geometric
centre). obstacles: Body handles (shrunk by stiffness relative to the robot: softer and longer
shrinks more; the robot itself is skipped, so world.bodies may be passed) and RigidBody handles
(solid, never shrunk). bounds_min, bounds_max: the planning box (m). goal: (x, y, z) in m.
planner: an OMPL geometric planner by name ("PRM", "RRTConnect", "RRTstar", ...). seed > 0 makes
the result reproducible. time_limit: seconds of search. interpolation_step: waypoint spacing (m;
0: 1/100 of the bounds diagonal). shrink_method: "physical" (FEM probes of robot-sized pushes, the
default) or "heuristic" (the paper's shrink toward the centroid); docs/planner.md. objective:
"length" (the paper) or "energy" (length + energy_weight (m/J) x the deformation energy the path is
predicted to cause; needs an optimizing planner such as "PRMstar"). clearance: distance (m) kept
from rigid and unshrinkable obstacles where the free space allows it (< 0: the robot's radius;
with the physical shrink at least the robot's radius from rigid obstacles).

Returns a dict: found (bool), status ("found", "invalid_start", "invalid_goal", "no_path"), path
((K, 3) float64 array from the control point to the goal, empty when not found), length (m),
planning_time (s), error (empty when found, else what went wrong), control_node,
predicted_energy (J), cost (the objective's, m), clearance (m, the one the path kept). Releases the
GIL while planning; plans in several threads run one after the other (OMPL's seed and log level
are process-global). Bad arguments (planner name, bounds, seed) raise bulletfem.Error.)doc");
	m.def("available_planners", &btFemGuidePathPlanner::getAvailablePlanners, "The OMPL planner names plan_guide_path accepts.");
}

}  // namespace bulletfem_py
