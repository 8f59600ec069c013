// Issue 14: the energy-aware objective on data/scenes/two_routes.json, run end to end; its scene
// keys and metrics, and their errors.
#include "scene/SceneRunner.h"
#include "ReleasePassOnly.h"

#include <BulletFEM/btFemError.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

namespace
{
nlohmann::json run(SceneDescription scene)
{
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	return runScene(scene, options);
}

SceneDescription twoRoutes() { return loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/two_routes.json"); }

/// The obstacles' summed peak elastic energy (energy.peak_elastic_J without the robot).
double obstaclesPeakEnergy(const nlohmann::json& m)
{
	double sum = 0;
	for (const auto& e : m["energy"]["peak_elastic_J"].items())
		if (e.key() != "robot") sum += e.value().get<double>();
	return sum;
}

void expectError(std::string text, const std::string& from, const std::string& to, const std::string& fragment)
{
	text.replace(text.find(from), from.size(), to);
	try
	{
		parseScene(text, "mini.json");
		ADD_FAILURE() << "no error for " << to;
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
	}
}

const char* kMinimal = R"({
  "name": "mini", "bounds": {"min": [-1, -1, -1], "max": [1, 1, 1]},
  "bodies": [{"name": "r", "robot": true, "mesh": {"generator": "sphere", "radius": 0.1, "resolution": 2},
              "material": {"youngs_modulus": 1e5, "poisson_ratio": 0.3, "density": 1000}}],
  "goal": [0, 0.5, 0],
  "planner": {"name": "PRMstar", "objective": "length", "energy_weight": 1, "shrink": {"method": "heuristic"}}
})";
}  // namespace

// Length takes the short way, pushing the stiff plate; energy (weight 100 m/J, the scene's) the
// longer one past the soft plate. Acceptance of issue 14: both arrive; with energy the obstacles'
// summed peak elastic energy and the followers' work are at least 30 % lower, and the time to goal
// at most twice as long.
TEST(SceneEnergy, TwoRoutesEnergyObjectiveCostsLessDeformation)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRuns' coarse scenes (the same scene runner)");
	SceneDescription scene = twoRoutes();
	ASSERT_EQ(scene.m_planner.m_objective, "length");
	const nlohmann::json length = run(scene);
	scene.m_planner.m_objective = "energy";
	const nlohmann::json energy = run(scene);
	for (const nlohmann::json* m : {&length, &energy})
	{
		ASSERT_TRUE((*m)["planning"]["found"].get<bool>()) << (*m)["planning"]["error"];
		EXPECT_TRUE((*m)["outcome"]["goal_reached"].get<bool>()) << (*m)["failures"];
		EXPECT_TRUE((*m)["passed"].get<bool>()) << (*m)["failures"];
		EXPECT_EQ((*m)["planning"]["method"], "heuristic");
	}
	EXPECT_EQ(length["planning"]["objective"], "length");
	EXPECT_EQ(energy["planning"]["objective"], "energy");
	EXPECT_LT(energy["planning"]["predicted_energy_J"].get<double>(), 0.5 * length["planning"]["predicted_energy_J"].get<double>());
	EXPECT_LE(obstaclesPeakEnergy(energy), 0.7 * obstaclesPeakEnergy(length));
	EXPECT_GT(length["energy"]["total_work_J"].get<double>(), 0);
	EXPECT_LE(energy["energy"]["total_work_J"].get<double>(), 0.7 * length["energy"]["total_work_J"].get<double>());
	EXPECT_LE(energy["outcome"]["time_to_goal_s"].get<double>(), 2 * length["outcome"]["time_to_goal_s"].get<double>());
	EXPECT_DOUBLE_EQ(energy["energy"]["work_J"]["robot"].get<double>(), energy["energy"]["total_work_J"].get<double>());
}

TEST(SceneEnergy, KeysAreReadAndBadValuesNameTheKey)
{
	const SceneDescription s = parseScene(kMinimal, "mini.json");
	EXPECT_EQ(s.m_planner.m_objective, "length");
	EXPECT_EQ(s.m_planner.m_shrinkMethod, "heuristic");
	EXPECT_EQ(s.m_planner.m_clearance, 0);  // absent: none, the paper's point robot
	expectError(kMinimal, "\"objective\": \"length\"", "\"objective\": \"work\"", "planner.objective: unknown objective 'work'");
	expectError(kMinimal, "\"energy_weight\": 1", "\"energy_weight\": -2", "planner.energy_weight");
	expectError(kMinimal, "\"method\": \"heuristic\"", "\"method\": \"magic\"", "planner.shrink.method: unknown shrink method 'magic'");
	expectError(kMinimal, "\"energy_weight\": 1", "\"energy_weight\": 1, \"clearance\": -0.1", "planner.clearance");
	expectError(kMinimal, "\"energy_weight\": 1", "\"energy_weight\": 1, \"energy_milestones\": 0", "planner.energy_milestones");
}

// Objective energy with a planner that stops at its first path is refused before anything runs,
// naming the planner.
TEST(SceneEnergy, EnergyWithANonOptimizingPlannerIsAnError)
{
	SceneDescription scene = twoRoutes();
	scene.m_planner.m_objective = "energy";
	scene.m_planner.m_name = "RRTConnect";
	try
	{
		run(scene);
		ADD_FAILURE() << "no error";
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find("'RRTConnect'"), std::string::npos) << e.what();
		EXPECT_NE(std::string(e.what()).find("optimizing planner"), std::string::npos) << e.what();
	}
}
