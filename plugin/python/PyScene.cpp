// bulletfem.run_scene and bulletfem.load_scene: femplan's own scene loader and runner
// (demos/scene), so a run from Python is the run `femplan run` makes.
#include "PyArrays.h"
#include "PyBindings.h"

#include "scene/SceneRunner.h"

#include <BulletFEM/btFemError.h>

#include <cmath>

namespace bulletfem_py
{
namespace
{
/// metrics.json's content as Python objects: the runner's JSON text through Python's json
/// module, so the dict is exactly what the file holds.
py::object toPython(const nlohmann::json& value)
{
	return py::module_::import("json").attr("loads")(value.dump());
}

py::object runScenePy(py::object pathObject, py::object out, bool render, py::object duration, bool quiet, int threads, bool profile)
{
	const std::string path = toPath(pathObject);
	SceneRunOptions options;
	options.m_outDir = out.is_none() ? std::string() : toPath(out);
	options.m_render = render && !options.m_outDir.empty();  // frames need a folder to go to
	options.m_quiet = quiet;
	options.m_progress = !quiet;
	options.m_numThreads = threads;
	options.m_profile = profile;
	if (!duration.is_none())
	{
		options.m_duration = duration.cast<double>();
		if (!std::isfinite(options.m_duration) || options.m_duration <= 0)
			throw py::value_error("run_scene: duration must be finite and > 0 (s), got " + std::to_string(options.m_duration));
	}
	nlohmann::json metrics;
	{
		py::gil_scoped_release release;  // the scene is C++ only from here on
		const std::lock_guard<std::mutex> serialised(plannerMutex());  // it plans (OMPL's globals)
		metrics = runScene(loadSceneFile(path), options);
	}
	return toPython(metrics);
}

py::object describeScene(py::object path)
{
	const SceneDescription scene = loadSceneFile(toPath(path));
	py::dict out;
	out["name"] = scene.m_name;
	out["description"] = scene.m_description;
	py::list bodies;
	for (const SceneBody& b : scene.m_bodies) bodies.append(b.m_name);
	out["bodies"] = bodies;
	out["robot"] = scene.robotIndices().empty() ? py::object(py::none()) : py::object(py::str(scene.robot().m_name));  // none: simulation only
	out["bounds_min"] = py::make_tuple(scene.m_boundsMin.x(), scene.m_boundsMin.y(), scene.m_boundsMin.z());
	out["bounds_max"] = py::make_tuple(scene.m_boundsMax.x(), scene.m_boundsMax.y(), scene.m_boundsMax.z());
	out["goal"] = py::make_tuple(scene.m_goal.x(), scene.m_goal.y(), scene.m_goal.z());
	out["time_step"] = scene.m_timeStep;
	out["duration"] = scene.m_duration;
	py::dict planner;
	planner["name"] = scene.m_planner.m_name;
	planner["seed"] = scene.m_planner.m_seed;
	planner["time_limit"] = scene.m_planner.m_timeLimit;
	out["planner"] = planner;
	py::dict follower;
	follower["max_distance"] = scene.m_follower.m_maxDistance;
	follower["acceleration"] = scene.m_follower.m_acceleration;
	follower["max_speed"] = scene.m_follower.m_maxSpeed;
	follower["goal_tolerance"] = scene.m_follower.m_goalTolerance;
	out["follower"] = follower;
	return out;
}
}  // namespace

void bindScene(py::module_& m)
{
	m.def("run_scene", &runScenePy, py::arg("path"), py::arg("out") = py::none(), py::arg("render") = false, py::arg("duration") = py::none(),
		  py::arg("quiet") = true, py::arg("threads") = -1, py::arg("profile") = false,
		  R"doc(Runs a scene file exactly as `femplan run` does (the same C++ runner): plans the guide path,
simulates with the path follower until the goal or the duration, checks the acceptance criteria.

path: a scene JSON file (docs/scene-format.md). out: an output folder; when given, it gets the
files `femplan run` writes there (metrics.json, series.csv, plots.png, and frames/ when render is
True); the previous run's outputs there are deleted first. render: frames (needs out). duration:
simulated seconds at most instead of the scene's (s). quiet: no progress output. threads: solver
threads of every body (-1: the bodies' default, 0: all hardware threads). profile: the metrics'
"simulation" gets "stages", where the physics time went (`femplan run --profile`).

Returns metrics.json's content as a dict ("passed", "planning", "simulation", "outcome", ...).
A bad scene raises bulletfem.Error with the loader's message (file and key path). Releases the
GIL while it runs; runs in several threads (and plan_guide_path calls) go one at a time, since
the run plans and OMPL's seed and log level are process-global.)doc");
	m.def("describe_scene", &describeScene, py::arg("path"),
		  "Loads and validates a scene file (bulletfem.Error naming the file and key path if it is bad) and returns a short "
		  "summary dict: name, description, bodies, robot, bounds_min, bounds_max, goal, time_step, duration, planner (name, seed, "
		  "time_limit), follower (max_distance, acceleration, max_speed, goal_tolerance).");
}

}  // namespace bulletfem_py
