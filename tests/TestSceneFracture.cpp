// Fracture in the shipped scenes (issue 36): tear.json's ball goes through the membrane it tears,
// and stalls against the same membrane without a toughness; the guide path is planned again when
// the membrane's topology changes. cut.json's blade cuts a taut strip in two.
#include "scene/SceneRunner.h"
#include "scene/SceneWorld.h"

#include <gtest/gtest.h>
#include <fstream>
#include <nlohmann/json.hpp>

namespace
{
nlohmann::json sceneJson(const std::string& name)
{
	std::ifstream in(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/" + name + ".json");
	return nlohmann::json::parse(in);
}

nlohmann::json run(const nlohmann::json& scene)
{
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	return runScene(parseScene(scene.dump(), scene["name"].get<std::string>() + ".json"), options);
}
}  // namespace

TEST(SceneFracture, BallTearsThroughTheMembraneAndStallsWithoutToughness)
{
	const nlohmann::json torn = run(sceneJson("tear"));
	const nlohmann::json& f = torn["fracture"];
	std::printf("tear: goal %d at %s s, %d separations, %.4f m^2 new surface, %d topology re-plans, penetration %.3g m\n",
				int(torn["outcome"]["goal_reached"].get<bool>()), torn["outcome"]["time_to_goal_s"].dump().c_str(), f["separations"]["membrane"].get<int>(),
				f["new_surface_area_m2"]["membrane"].get<double>(), f["topology_replans"].get<int>(), torn["contact"]["max_penetration_m"].get<double>());
	EXPECT_TRUE(torn["passed"].get<bool>()) << torn["failures"].dump();
	EXPECT_TRUE(torn["outcome"]["goal_reached"].get<bool>());
	EXPECT_LE(torn["contact"]["max_penetration_m"].get<double>(), torn["checks"]["penetration_limit_m"].get<double>());
	EXPECT_GT(f["separations"]["membrane"].get<int>(), 0);
	EXPECT_GT(f["new_surface_area_m2"]["membrane"].get<double>(), 0);
	ASSERT_GT(f["topology_replans"].get<int>(), 0);
	bool topologyReason = false;
	for (const nlohmann::json& p : torn["planning"]["paths"]) topologyReason = topologyReason || p["reason"].get<std::string>().find("topology of 'membrane'") == 0;
	EXPECT_TRUE(topologyReason) << torn["planning"]["paths"].dump(1);
	for (const nlohmann::json& e : f["events"])
	{
		EXPECT_EQ(e["body"], "membrane");
		EXPECT_GE(e["stress_Pa"].get<double>(), e["toughness_Pa"].get<double>());
	}

	nlohmann::json tough = sceneJson("tear");
	for (nlohmann::json& b : tough["bodies"]) b["material"].erase("toughness");
	const nlohmann::json whole = run(tough);
	EXPECT_FALSE(whole["outcome"]["goal_reached"].get<bool>()) << "the ball got through a membrane that cannot tear";
	EXPECT_TRUE(whole["fracture"]["events"].empty());
	EXPECT_LE(whole["contact"]["max_penetration_m"].get<double>(), whole["checks"]["penetration_limit_m"].get<double>());
}

TEST(SceneFracture, BladeCutsTheTautStripInTwo)
{
	const nlohmann::json m = run(sceneJson("cut"));
	const nlohmann::json& f = m["fracture"];
	const std::vector<int> pieces = f["piece_tets"]["block"].get<std::vector<int>>();
	std::printf("cut: %d separations, pieces of %s tets, %.4f m^2 new surface, penetration %.3g m (limit %.3g)\n", f["separations"]["block"].get<int>(),
				f["piece_tets"]["block"].dump().c_str(), f["new_surface_area_m2"]["block"].get<double>(), m["contact"]["max_penetration_m"].get<double>(),
				m["checks"]["penetration_limit_m"].get<double>());
	ASSERT_GE(pieces.size(), 2u);
	int total = 0;
	for (int n : pieces) total += n;
	// In two, not chipped: each of the two largest pieces holds over a third of the strip.
	EXPECT_GT(pieces[0], total / 3);
	EXPECT_GT(pieces[1], total / 3);
	// No chip below what the mesh resolves (btFemSolverSettings::m_minFractureFragmentTets, 6).
	EXPECT_GE(pieces.back(), 6) << f["piece_tets"].dump();
	EXPECT_TRUE(m["passed"].get<bool>()) << m["failures"].dump();
	EXPECT_LE(m["contact"]["max_penetration_m"].get<double>(), m["checks"]["penetration_limit_m"].get<double>());
	EXPECT_FALSE(m["stability"]["nan"].get<bool>());
}
