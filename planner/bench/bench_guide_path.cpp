// Planning time of the guide path for the paper's scenes (section IV, table I: 0.7-3.4 s there).
// Each iteration is one complete plan() (shrinking, PRM search, simplification, interpolation)
// with a different seed; the counters give the median and the worst of those single calls.
#include "PlannerTestScenes.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

namespace
{
void planScene(benchmark::State& state, PlannerScene (*make)(), const char* plannerName)
{
	PlannerScene scene = make();
	btFemGuidePathSettings settings = heuristicSettings();
	settings.m_plannerName = plannerName;
	auto planner = scene.makePlanner(settings);
	std::vector<double> times;
	unsigned int seed = 1;
	int failures = 0;
	double length = 0;
	for (auto _ : state)
	{
		planner.setSeed(seed++);
		const btFemGuidePathResult r = planner.plan(scene.m_goal);
		times.push_back(r.planningTime);
		failures += r.found ? 0 : 1;
		length += r.length;
	}
	std::sort(times.begin(), times.end());
	state.counters["median_ms"] = 1e3 * times[times.size() / 2];
	state.counters["max_ms"] = 1e3 * times.back();
	state.counters["tets"] = scene.totalTets();
	state.counters["failures"] = failures;
	state.counters["path_m"] = length / double(times.size());
}

/// The physical shrink (issue 14): each iteration is one plan(). Cached: the probes were computed
/// by the constructor, so plan() only places the cores and searches. Uncached: the cache is emptied
/// first, so plan() computes every obstacle's probes again.
void planScenePhysical(benchmark::State& state, PlannerScene (*make)(), bool cached)
{
	PlannerScene scene = make();
	btFemGuidePathSettings settings;
	settings.m_shrinkMethod = btFemShrinkMethod::Physical;
	auto planner = scene.makePlanner(settings);
	std::vector<double> times;
	unsigned int seed = 1;
	int failures = 0;
	for (auto _ : state)
	{
		if (!cached) btFemObstacleProbes::clearCache();
		planner.setSeed(seed++);
		const btFemGuidePathResult r = planner.plan(scene.m_goal);
		times.push_back(r.planningTime);
		failures += r.found ? 0 : 1;
	}
	std::sort(times.begin(), times.end());
	state.counters["median_ms"] = 1e3 * times[times.size() / 2];
	state.counters["max_ms"] = 1e3 * times.back();
	state.counters["tets"] = scene.totalTets();
	state.counters["failures"] = failures;
}

PlannerScene parallelPlates() { return makeParallelPlates(0.01); }
PlannerScene parallelPlatesStiff() { return makeParallelPlates(100); }
PlannerScene offsetPlates() { return makeOffsetPlates(0.01); }
PlannerScene spheres() { return makeSpheres(); }
PlannerScene closedRigidPlates() { return makeClosedRigidPlates(); }
}  // namespace

BENCHMARK_CAPTURE(planScene, ParallelPlates_PRM, parallelPlates, "PRM")->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScene, ParallelPlatesStiff_PRM, parallelPlatesStiff, "PRM")->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScene, OffsetPlates_PRM, offsetPlates, "PRM")->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScene, Spheres_PRM, spheres, "PRM")->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScene, ClosedRigidPlates_PRM, closedRigidPlates, "PRM")->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScene, ParallelPlates_RRTConnect, parallelPlates, "RRTConnect")->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScene, Spheres_RRTConnect, spheres, "RRTConnect")->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScene, ClosedRigidPlates_RRTConnect, closedRigidPlates, "RRTConnect")->Iterations(101)->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(planScenePhysical, ParallelPlates_Physical_Cached, parallelPlates, true)->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScenePhysical, OffsetPlates_Physical_Cached, offsetPlates, true)->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScenePhysical, Spheres_Physical_Cached, spheres, true)->Iterations(101)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScenePhysical, ParallelPlates_Physical_Uncached, parallelPlates, false)->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScenePhysical, OffsetPlates_Physical_Uncached, offsetPlates, false)->Iterations(5)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(planScenePhysical, Spheres_Physical_Uncached, spheres, false)->Iterations(5)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
