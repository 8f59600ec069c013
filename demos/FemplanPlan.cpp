// femplan plan: a scene's guide paths without the simulation (issue 31, "see the plan").
#include "FemplanCommands.h"
#include "FemplanSceneSearch.h"

#include "scene/SceneFrameRenderer.h"
#include "scene/SceneOutputFolder.h"
#include "scene/ScenePlanning.h"
#include "scene/SceneStartCheck.h"
#include "scene/SceneVtkOutput.h"

#include <BulletFEM/btFemError.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

namespace
{
const int kBadScene = 2;  ///< as a usage error: nothing was planned

struct PlanArguments
{
	std::string m_scene, m_outDir;
	bool m_noRender = false, m_quiet = false;
};

/// The scene as `femplan run` has it before it plans: loaded, built, its robots' starts checked.
struct LoadedScene
{
	SceneDescription m_scene;
	std::unique_ptr<SceneWorld> m_world;
};

LoadedScene loadScene(const std::string& nameOrPath)
{
	LoadedScene loaded{loadSceneFile(femplanFindScene(nameOrPath)), nullptr};
	loaded.m_world = std::make_unique<SceneWorld>(loaded.m_scene);
	checkRobotStartsFree(*loaded.m_world, scenePenetrationLimit(*loaded.m_world));
	return loaded;
}

/// plan.png: the scene at its start as `femplan run` draws frame 0, with the planner's solids and
/// every robot's path.
void renderPlan(LoadedScene& loaded, const ScenePlan& plan, const std::vector<SceneSolid>& solids, const std::string& pngPath)
{
	SceneWorld& world = *loaded.m_world;
	const std::vector<std::vector<Eigen::Vector3d>> noShrunk;  // the solids show the shrink
	SceneFrameRenderer renderer(loaded.m_scene, world, plan.m_paths, noShrunk);
	renderer.showSolids(solids);
	btFemBody& robot = world.robot();
	const btVector3 controlPoint = robot.getNodePosition(btFemControlNode::find(robot));
	std::vector<double> elastic;
	for (int i = 0; i < world.getNumBodies(); ++i) elastic.push_back(double(world.body(i).getElasticEnergy()));
	renderer.renderFrame({0, 0, double((controlPoint - loaded.m_scene.goalOf(world.robotIndex())).length()), elastic, {}}, pngPath);
}

void printSummary(const LoadedScene& loaded, const ScenePlan& plan, const PlanArguments& arguments)
{
	const nlohmann::json& p = plan.m_metrics;
	char found[64] = "no path";
	if (plan.m_found) std::snprintf(found, sizeof found, "found, %.3f m", p["length_m"].get<double>());
	std::printf("%s: %zu robot(s), planning %.1f ms (%s shrink): %s\n", loaded.m_scene.m_name.c_str(), loaded.m_world->robotIndices().size(),
				1000 * p["time_s"].get<double>(), p["method"].get<std::string>().c_str(), found);
	std::printf("outputs in %s (metrics.json%s, vtk/plan.vtu)\n", arguments.m_outDir.c_str(), arguments.m_noRender ? "" : ", plan.png");
}

int planSceneCommand(const PlanArguments& arguments)
{
	// What fails before a plan exists (the scene, its planner settings, the output folder) is a
	// bad invocation, exit 2, so that exit 1 means "no path" (or an output that failed after it).
	LoadedScene loaded;
	ScenePlan plan;
	try
	{
		loaded = loadScene(arguments.m_scene);
		prepareSceneOutputFolder(arguments.m_outDir);
		plan = planScene(loaded.m_scene, *loaded.m_world);
	}
	catch (const btFemError& e)
	{
		std::fprintf(stderr, "femplan plan: %s\n", e.what());
		return kBadScene;
	}
	SceneWorld& world = *loaded.m_world;
	writeSceneMetrics(arguments.m_outDir, {{"scene", loaded.m_scene.m_name}, {"tets_total", world.totalTets()}, {"nodes_total", world.totalNodes()},
										   {"planning", plan.m_metrics}});
	const std::vector<SceneSolid> solids = scenePlanSolids(plan);
	writeScenePlanVtu(arguments.m_outDir + "/vtk/plan.vtu", world, solids, plan.m_paths);
	if (!arguments.m_noRender) renderPlan(loaded, plan, solids, arguments.m_outDir + "/plan.png");  // last: it needs OpenGL
	if (!arguments.m_quiet) printSummary(loaded, plan, arguments);
	if (plan.m_found) return 0;
	std::fflush(stdout);
	std::fprintf(stderr, "femplan plan: %s\n", plan.m_metrics["error"].get<std::string>().c_str());
	return 1;
}
}  // namespace

FemplanCommand addPlanCommand(CLI::App& app)
{
	auto arguments = std::make_shared<PlanArguments>();
	CLI::App* command = app.add_subcommand("plan", "plan a scene's guide paths without simulating it; exit 0 when every robot has a path, "
												   "1 when not, 2 for a bad scene");
	command->add_option("SCENE", arguments->m_scene, "a scene file, or the name of a shipped scene (as for femplan run)")->required();
	command->add_option("--out", arguments->m_outDir,
						"output folder: metrics.json (its planning section), plan.png (the obstacles, the planner's solids, the paths), "
						"vtk/plan.vtu; the previous run's or plan's outputs there are deleted first")
		->required();
	command->add_flag("--no-render", arguments->m_noRender, "no plan.png");
	command->add_flag("--quiet", arguments->m_quiet, "no summary");
	return {command, [arguments] { return planSceneCommand(*arguments); }};
}
