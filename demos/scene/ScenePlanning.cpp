// A scene's guide paths and metrics.json's "planning" section (femplan run, femplan plan).
#include "ScenePlanning.h"

#include <algorithm>
#include <cmath>

btFemGuidePathSettings scenePlannerSettings(const ScenePlanner& p)
{
	const std::vector<std::string> optimizing = btFemGuidePathPlanner::getOptimizingPlanners();
	if (p.m_objective == "energy" && std::find(optimizing.begin(), optimizing.end(), p.m_name) == optimizing.end())
	{
		std::string names;
		for (const std::string& n : optimizing) names += (names.empty() ? "" : ", ") + n;
		throw btFemError("planner.objective: \"energy\" needs an optimizing planner, and planner.name '" + p.m_name +
						 "' stops at its first path (use one of: " + names + ")");
	}
	btFemGuidePathSettings s;
	s.m_plannerName = p.m_name;
	s.m_seed = p.m_seed;
	s.m_timeLimit = p.m_timeLimit;
	s.m_simplify = p.m_simplify;
	s.m_interpolationStep = p.m_interpolationStep;
	s.m_shrink.m_maxShrink = p.m_maxShrink;
	s.m_shrink.m_extentExponent = p.m_extentExponent;
	s.m_shrink.m_halfShrinkStiffnessRatio = p.m_halfShrinkStiffnessRatio;
	s.m_shrink.m_rigidStiffnessRatio = p.m_rigidStiffnessRatio;
	s.m_objective = p.m_objective == "energy" ? btFemPlanningObjective::Energy : btFemPlanningObjective::Length;
	s.m_energyWeight = p.m_energyWeight;
	s.m_energyMilestones = p.m_energyMilestones;
	s.m_clearance = p.m_clearance;
	s.m_shrinkMethod = p.m_shrinkMethod == "heuristic" ? btFemShrinkMethod::Heuristic : btFemShrinkMethod::Physical;
	s.m_physical.m_maxStrain = p.m_maxStrain;
	s.m_physical.m_maxVolumeChange = p.m_maxVolumeChange;
	s.m_physical.m_probeRadius = p.m_probeRadius;
	s.m_physical.m_maxForce = p.m_maxForce;
	s.m_physical.m_probeSpacing = p.m_probeSpacing;
	s.m_physical.m_supportDistance = p.m_supportDistance;
	return s;
}

namespace
{
using json = nlohmann::json;

json pathJson(const std::vector<btVector3>& path)
{
	json out = json::array();
	for (const btVector3& p : path) out.push_back({p.x(), p.y(), p.z()});
	return out;
}

/// Issue 31: the physical shrink lets the robot push with its follower's real force (mass x
/// follower.acceleration, capped by limits.max_force; planner.shrink.max_force overrides) and
/// squeezes it up to its limits.max_strain (0.2 when absent).
void applyRobotPush(const SceneDescription& scene, btFemGuidePathSettings& guide, int body)
{
	const SceneRobotLimits& limits = scene.m_bodies[size_t(body)].m_limits;
	guide.m_physical.m_pushAcceleration = scene.followerOf(body).m_acceleration;
	guide.m_physical.m_pushForceLimit = limits.m_maxForce;
	if (std::isfinite(limits.m_maxStrain)) guide.m_physical.m_robotMaxStrain = std::min(limits.m_maxStrain, 0.9);
}

/// One robot: btFemGuidePathPlanner, exactly as before issue 17.
ScenePlan planOne(const SceneDescription& scene, SceneWorld& world)
{
	ScenePlan out;
	btFemBody& robot = world.robot();
	btFemGuidePathSettings guide = scenePlannerSettings(scene.m_planner);
	applyRobotPush(scene, guide, world.robotIndex());
	out.m_planner = std::make_unique<btFemGuidePathPlanner>(&robot, world.obstacles(), scene.m_boundsMin, scene.m_boundsMax, guide);
	btFemGuidePathPlanner& planner = *out.m_planner;
	// Rigid bodies are solid for the guide path: never shrunk.
	for (int i = 0; i < world.getNumRigidBodies(); ++i) planner.addRigidObstacle(&world.rigidBody(i), world.rigidDescription(i).m_name);
	const btVector3 start = planner.getControlPoint();
	for (int n = 0; n < robot.getNumNodes(); ++n) out.m_robotRadius = std::max(out.m_robotRadius, double((robot.getNodePosition(n) - start).length()));
	const btFemGuidePathResult plan = planner.plan(scene.goalOf(world.robotIndex()));
	json& metrics = out.m_metrics;
	metrics = {{"found", plan.found}, {"time_s", plan.planningTime}, {"length_m", plan.length}, {"path", pathJson(plan.path)}, {"error", plan.error}};
	// Issue 14: how the path was planned and what it is predicted to cost.
	const btFemGuidePathSettings& used = planner.getSettings();
	metrics["method"] = used.m_shrinkMethod == btFemShrinkMethod::Physical ? "physical" : "heuristic";
	metrics["objective"] = used.m_objective == btFemPlanningObjective::Energy ? "energy" : "length";
	metrics["energy_weight"] = used.m_energyWeight;
	metrics["predicted_energy_J"] = plan.predictedEnergy;
	metrics["cost"] = plan.cost;
	metrics["clearance_m"] = plan.clearance;
	metrics["paths"] = json::array({scenePlannedPathJson(0, start, plan, "initial")});
	metrics["shrink_method"] = scene.m_planner.m_shrinkMethod;
	metrics["probe_time_s"] = planner.getProbeComputeTime();
	metrics["push_force_N"] = planner.getPushForce();
	metrics["robot_squeeze_m"] = planner.getRobotSqueeze();
	metrics["kept_off_sheet_edges"] = plan.keptOffSheetEdges;
	out.m_found = plan.found;
	if (plan.found) out.m_paths = {plan.path};
	return out;
}

/// Several robots: btFemMultiRobotPlanner (priority = scene order, wait and yield).
ScenePlan planSeveral(const SceneDescription& scene, SceneWorld& world)
{
	btFemMultiRobotSettings settings;
	settings.m_guide = scenePlannerSettings(scene.m_planner);
	settings.m_timeLimit = std::max(10.0, 2 * scene.m_planner.m_timeLimit * double(world.robotIndices().size()));
	btFemMultiRobotPlanner planner(world.obstacles(), scene.m_boundsMin, scene.m_boundsMax, settings);
	for (int i = 0; i < world.getNumRigidBodies(); ++i) planner.addRigidObstacle(&world.rigidBody(i), world.rigidDescription(i).m_name);
	for (int i : world.robotIndices())
		planner.addRobot(&world.body(i), scene.goalOf(i), scene.followerOf(i).m_maxSpeed, scene.m_bodies[size_t(i)].m_limits.m_maxForce,
						 scene.followerOf(i).m_acceleration);
	const btFemMultiRobotResult plan = planner.plan();
	json robots = json::object();
	double length = 0;
	for (const btFemRobotPlan& p : plan.m_robots)
	{
		robots[p.m_name] = {{"length_m", p.m_length}, {"start_delay_s", p.m_startDelay}, {"priority", p.m_priority},
							{"needed_force_N", p.m_neededForce},
							{"helper", p.m_helper >= 0 ? json(plan.m_robots[size_t(p.m_helper)].m_name) : json(nullptr)},
							{"helps", p.m_helps >= 0 ? json(plan.m_robots[size_t(p.m_helps)].m_name) : json(nullptr)},
							{"path", pathJson(p.m_path)}};
		// Issue 31: where a robot steps aside for another, and whom it waits for there.
		json waitsFor = json::array();
		for (const btFemRobotHoldGate& g : p.m_holdGates) waitsFor.push_back({{"robot", plan.m_robots[size_t(g.m_robot)].m_name}, {"progress_m", g.m_s}});
		robots[p.m_name]["parking"] = p.m_parkS >= 0 ? json({p.m_parking.x(), p.m_parking.y(), p.m_parking.z()}) : json(nullptr);
		robots[p.m_name]["parking_s_m"] = p.m_parkS >= 0 ? json(p.m_parkS) : json(nullptr);
		robots[p.m_name]["waits_aside_for"] = waitsFor;
		length += p.m_length;
	}
	ScenePlan out;
	out.m_metrics = {{"found", plan.m_found},
					 {"time_s", plan.m_planningTime},
					 {"length_m", length},
					 {"path", plan.m_robots.empty() ? json::array() : pathJson(plan.m_robots.front().m_path)},
					 {"error", plan.m_error},
					 {"robots", robots}};
	// Issue 14: every robot's guide path is planned with these settings.
	out.m_metrics["method"] = settings.m_guide.m_shrinkMethod == btFemShrinkMethod::Physical ? "physical" : "heuristic";
	out.m_metrics["objective"] = settings.m_guide.m_objective == btFemPlanningObjective::Energy ? "energy" : "length";
	out.m_found = plan.m_found;
	if (!plan.m_found) return out;
	out.m_robots = plan.m_robots;
	for (const btFemRobotPlan& p : plan.m_robots) out.m_paths.push_back(p.m_path);
	return out;
}
}  // namespace

ScenePlan planScene(const SceneDescription& scene, SceneWorld& world)
{
	if (world.robotIndices().empty())
		throw btFemError(scene.m_file + ": no body has \"robot\": true, so there is nothing to plan (femplan run simulates such a scene)");
	return world.robotIndices().size() == 1 ? planOne(scene, world) : planSeveral(scene, world);
}

json scenePlannedPathJson(double time, const btVector3& start, const btFemGuidePathResult& plan, const std::string& reason)
{
	return {{"time_s", time}, {"start", {start.x(), start.y(), start.z()}}, {"found", plan.found}, {"length_m", plan.length},
			{"path", pathJson(plan.path)}, {"reason", reason}, {"error", plan.error}};
}

std::vector<SceneSolid> scenePlanSolids(const ScenePlan& plan)
{
	std::vector<SceneSolid> solids;
	for (int i = 0; plan.m_planner && i < plan.m_planner->getNumObstacles(); ++i)
	{
		const btFemShrunkObstacle& shrunk = plan.m_planner->getShrunkObstacle(i);
		SceneSolid solid{shrunk.getName(), shrunk.getNodes(), {}, shrunk.getNumCentreSpaceTets()};
		for (int t = 0; t < shrunk.getNumTets(); ++t) solid.m_tets.push_back(shrunk.getTet(t));
		solids.push_back(std::move(solid));
	}
	return solids;
}
