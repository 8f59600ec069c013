// Planning time of the physical shrink (issue 14, docs/results.md): plan() with the probes cached
// (the constructor computed them: plan() places the cores and searches) and uncached (the cache
// emptied before every plan(), so plan() runs every obstacle's FEM probes again), beside the
// heuristic, for the scene files given.
//
//   bench_physical_shrink data/scenes/parallel_plates.json data/scenes/ring.json ...
//   -> one markdown table row per scene and method
#include "scene/SceneRunner.h"
#include "scene/SceneWorld.h"

#include <BulletFEM/BulletFEMPlanner.h>
#include <BulletFEM/btFemProbeDeformationField.h>

#include <algorithm>
#include <cstdio>
#include <vector>

namespace
{
btFemGuidePathSettings settingsOf(const ScenePlanner& p, btFemShrinkMethod method)
{
	btFemGuidePathSettings s = scenePlannerSettings(p);
	s.m_shrinkMethod = method;
	return s;
}

/// Median and largest of `runs` plan() calls (ms); `cached` false empties the probe cache first.
void timePlans(btFemGuidePathPlanner& planner, const btVector3& goal, int runs, bool cached, double& median, double& largest, int& failures)
{
	std::vector<double> times;
	for (int i = 0; i < runs; ++i)
	{
		if (!cached) btFemObstacleProbes::clearCache();
		const btFemGuidePathResult r = planner.plan(goal);
		times.push_back(1e3 * r.planningTime);
		failures += r.found ? 0 : 1;
	}
	std::sort(times.begin(), times.end());
	median = times[times.size() / 2];
	largest = times.back();
}
}  // namespace

int main(int argc, char** argv)
{
	std::printf("| scene | method | FEM tets | probes (solved) | plan() cached, median / max of 51 (ms) | plan() uncached, median of 5 (ms) | failures |\n");
	std::printf("|---|---|---|---|---|---|---|\n");
	for (int a = 1; a < argc; ++a)
	{
		const SceneDescription scene = loadSceneFile(argv[a]);
		SceneWorld world(scene);
		const int tets = world.totalTets();
		for (btFemShrinkMethod method : {btFemShrinkMethod::Heuristic, btFemShrinkMethod::Physical})
		{
			btFemGuidePathPlanner planner(&world.robot(), world.obstacles(), scene.m_boundsMin, scene.m_boundsMax, settingsOf(scene.m_planner, method));
			for (int i = 0; i < world.getNumRigidBodies(); ++i) planner.addRigidObstacle(&world.rigidBody(i), world.rigidDescription(i).m_name);
			int probes = 0, solved = 0;
			for (int i = 0; i < planner.getNumObstacles() && method == btFemShrinkMethod::Physical; ++i)
			{
				const auto& field = dynamic_cast<const btFemProbeDeformationField&>(planner.getDeformationField(i));
				probes += field.getProbes().getNumProbes();
				solved += field.getProbes().getNumSolved();
			}
			double cachedMedian, cachedMax, uncachedMedian, uncachedMax;
			int failures = 0;
			timePlans(planner, scene.goalOf(world.robotIndex()), 51, true, cachedMedian, cachedMax, failures);
			const bool physical = method == btFemShrinkMethod::Physical;
			if (physical) timePlans(planner, scene.goalOf(world.robotIndex()), 5, false, uncachedMedian, uncachedMax, failures);
			char probeText[64] = "-", uncachedText[64] = "-";
			if (physical)
			{
				std::snprintf(probeText, sizeof probeText, "%d (%d)", probes, solved);
				std::snprintf(uncachedText, sizeof uncachedText, "%.0f", uncachedMedian);
			}
			std::printf("| %s | %s | %d | %s | %.2f / %.2f | %s | %d |\n", scene.m_name.c_str(), physical ? "physical" : "heuristic", tets, probeText,
						cachedMedian, cachedMax, uncachedText, failures);
			std::fflush(stdout);
		}
	}
	return 0;
}
