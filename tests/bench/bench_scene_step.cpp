// The C++ side of the Python binding overhead benchmark (issue 15,
// tests/bench/python/bench_binding_overhead.py): a scene world from femplan's loader, its guide
// path planned and followed as `femplan run` does, and the wall time of every stepSimulation.
//
//   bench_scene_step SCENE STEPS   -> one JSON line: {"scene": ..., "steps_s": [...]}
#include "scene/SceneWorld.h"

#include <BulletFEM/BulletFEMPlanner.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv)
{
	if (argc != 3)
	{
		std::fprintf(stderr, "usage: %s SCENE STEPS\n", argv[0]);
		return 2;
	}
	try
	{
		const SceneDescription scene = loadSceneFile(argv[1]);
		const int steps = std::atoi(argv[2]);
		SceneWorld world(scene);
		// The planner settings plan_guide_path passes (name, seed, time limit; default shrink and
		// interpolation), so both sides follow the same path; both name the heuristic shrink.
		btFemGuidePathSettings settings;
		settings.m_shrinkMethod = btFemShrinkMethod::Heuristic;
		settings.m_plannerName = scene.m_planner.m_name;
		settings.m_seed = scene.m_planner.m_seed;
		settings.m_timeLimit = scene.m_planner.m_timeLimit;
		btFemGuidePathPlanner planner(&world.robot(), world.obstacles(), scene.m_boundsMin, scene.m_boundsMax, settings);
		const btFemGuidePathResult plan = planner.plan(scene.m_goal);
		if (!plan.found) throw btFemError("no guide path: " + plan.error);
		btFemPathFollowerSettings followerSettings;
		followerSettings.m_goalTolerance = scene.m_follower.m_goalTolerance;
		btFemPathFollower follower(&world.robot(), plan.path, btScalar(scene.m_follower.m_maxDistance), btScalar(scene.m_follower.m_acceleration),
								   btScalar(scene.m_follower.m_maxSpeed), followerSettings);
		world.world().addAction(&follower);
		nlohmann::json times = nlohmann::json::array();
		const btScalar h = btScalar(scene.m_timeStep);
		for (int i = 0; i < steps; ++i)
		{
			const auto start = std::chrono::steady_clock::now();
			world.world().stepSimulation(h, 1, h);
			times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
		}
		world.world().removeAction(&follower);
		std::printf("%s\n", nlohmann::json{{"scene", scene.m_name}, {"goal_reached", follower.goalReached()}, {"steps_s", times}}.dump().c_str());
		return 0;
	}
	catch (const btFemError& e)
	{
		std::fprintf(stderr, "error: %s\n", e.what());
		return 1;
	}
}
