// Issue 14, physical shrinking through the scene files: the shrink keys and their errors, and the
// two scenes that tell the physical shrink from the heuristic one (ring.json, glued_plates.json),
// each checked by its outcome.
#include "scene/SceneRunner.h"
#include "ReleasePassOnly.h"
#include "scene/SceneWorld.h"

#include <gtest/gtest.h>
#include <cmath>
#include <string>

namespace
{
const std::string kScenes = std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/";

const char* kMinimal = R"({
  "name": "t", "bounds": {"min": [-1, -1, -1], "max": [1, 1, 1]},
  "bodies": [{"name": "robot", "robot": true, "mesh": {"generator": "sphere", "radius": 0.1, "resolution": 3},
              "material": {"youngs_modulus": 1e5, "poisson_ratio": 0.3, "density": 1000}}],
  "goal": [0, 0.5, 0],
  "planner": {"shrink": {"method": "physical"}}
})";

void expectShrinkError(const std::string& shrink, const std::string& fragment)
{
	std::string text = kMinimal;
	const std::string from = "\"shrink\": {\"method\": \"physical\"}";
	text.replace(text.find(from), from.size(), "\"shrink\": {" + shrink + "}");
	try
	{
		parseScene(text, "mini.json");
		FAIL() << "expected an error containing: " << fragment;
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
		EXPECT_NE(std::string(e.what()).find("mini.json"), std::string::npos) << e.what();
	}
}

nlohmann::json run(SceneDescription scene, double duration = 0)
{
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	if (duration > 0) options.m_duration = duration;
	return runScene(scene, options);
}

/// The point where the path crosses the plane y = height (linear between waypoints).
btVector3 crossing(const nlohmann::json& path, double height)
{
	for (size_t i = 1; i < path.size(); ++i)
	{
		const double y0 = path[i - 1][1].get<double>(), y1 = path[i][1].get<double>();
		if ((y0 - height) * (y1 - height) > 0) continue;
		const double t = y1 == y0 ? 0 : (height - y0) / (y1 - y0);
		btVector3 p;
		for (int k = 0; k < 3; ++k) p[k] = btScalar(path[i - 1][size_t(k)].get<double>() * (1 - t) + path[i][size_t(k)].get<double>() * t);
		return p;
	}
	ADD_FAILURE() << "the path never crosses y = " << height;
	return btVector3(0, 0, 0);
}

}  // namespace

TEST(SceneShrink, MethodAndLimitsAreRead)
{
	std::string text = kMinimal;
	const SceneDescription defaults = parseScene(text, "mini.json");
	EXPECT_EQ(defaults.m_planner.m_shrinkMethod, "physical");
	EXPECT_EQ(defaults.m_planner.m_probeRadius, 0.0);  // the robot's bounding radius
	const std::string from = "\"shrink\": {\"method\": \"physical\"}";
	text.replace(text.find(from), from.size(),
				 "\"shrink\": {\"method\": \"heuristic\", \"max_strain\": 0.3, \"max_volume_change\": 0.2, \"probe_radius\": 0.15, \"max_force\": 40, "
				 "\"probe_spacing\": 0.02}");
	const ScenePlanner p = parseScene(text, "mini.json").m_planner;
	EXPECT_EQ(p.m_shrinkMethod, "heuristic");
	EXPECT_EQ(p.m_maxStrain, 0.3);
	EXPECT_EQ(p.m_maxVolumeChange, 0.2);
	EXPECT_EQ(p.m_probeRadius, 0.15);
	EXPECT_EQ(p.m_maxForce, 40.0);
	EXPECT_EQ(p.m_probeSpacing, 0.02);
	// Every shipped scene of the paper says which method it uses; Table I stays the heuristic.
	for (const char* name : {"parallel_plates", "offset_plates", "spheres", "parallel_plates_soft_robot", "organs", "helper_robot", "two_robots_swap", "crowd"})
		EXPECT_EQ(loadSceneFile(kScenes + name + ".json").m_planner.m_shrinkMethod, "heuristic") << name;
}

TEST(SceneShrink, BadShrinkKeysNameTheKey)
{
	expectShrinkError("\"method\": \"magic\"", "planner.shrink.method: unknown shrink method 'magic'");
	expectShrinkError("\"max_strain\": -0.1", "planner.shrink.max_strain: must be > 0");
	expectShrinkError("\"max_volume_change\": -1", "planner.shrink.max_volume_change: must be > 0");
	expectShrinkError("\"probe_radius\": 0", "planner.shrink.probe_radius: must be > 0");
	expectShrinkError("\"probe_radius\": -0.1", "planner.shrink.probe_radius: must be > 0");
	expectShrinkError("\"max_force\": -5", "planner.shrink.max_force: must be > 0");
	expectShrinkError("\"probe_spacing\": 0", "planner.shrink.probe_spacing: must be > 0");
	expectShrinkError("\"probe_radiuss\": 0.1", "planner.shrink.probe_radiuss: unknown key");
}

// ring.json: start and goal 0.15 m off the axis, over the ring's material. The physical shrink
// opens the hole (0.09 m, robot 0.1 m) and keeps the material: the path crosses the ring's plane
// inside the hole and the robot squeezes through to the goal. The heuristic shrinks the ring to a
// fifth about its centre: its path crosses where the ring really is, and the robot stalls on it.
TEST(SceneShrink, RingPhysicalGoesThroughTheHole)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRuns' coarse scenes (the same scene runner)");
	const nlohmann::json m = run(loadSceneFile(kScenes + "ring.json"), 4.0);
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	EXPECT_EQ(m["planning"]["shrink_method"], "physical");
	const btVector3 at = crossing(m["planning"]["path"], 0);
	EXPECT_LT(std::hypot(double(at.x()), double(at.z())), 0.09 - 0.1 / 4) << "crosses the ring at (" << at.x() << ", " << at.z() << ")";
	EXPECT_TRUE(m["outcome"]["goal_reached"].get<bool>()) << m["outcome"].dump();
	EXPECT_FALSE(m["stability"]["nan"].get<bool>());
	EXPECT_LT(m["contact"]["max_penetration_m"].get<double>(), m["checks"]["penetration_limit_m"].get<double>());
}

TEST(SceneShrink, RingHeuristicGoesThroughTheMaterialAndStalls)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRuns' coarse scenes (the same scene runner)");
	SceneDescription scene = loadSceneFile(kScenes + "ring.json");
	scene.m_planner.m_shrinkMethod = "heuristic";
	const nlohmann::json m = run(scene, 3.0);
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	const btVector3 at = crossing(m["planning"]["path"], 0);
	EXPECT_GT(std::hypot(double(at.x()), double(at.z())), 0.09 + 0.03) << "crosses the ring at (" << at.x() << ", " << at.z() << ")";
	EXPECT_FALSE(m["outcome"]["goal_reached"].get<bool>());
	EXPECT_GT(m["outcome"]["final_distance_m"].get<double>(), 0.25);  // held at the ring (goal 0.35 m past it)
}

// glued_plates.json: the centre gap (0.12 m) is narrower than the robot (0.2 m) and the plates are
// fixed everywhere. Physical: every probe that touches a plate holds fixed nodes, so the plates and
// the robot's sphere around them are core, the gap is closed, and the path goes round (it crosses
// the plates' height outside the gap). Heuristic: the soft plates are shrunk as if they could bend,
// the path goes through the gap, and the robot stalls there.
TEST(SceneShrink, GluedPlatesPhysicalPlansAroundAndReachesTheGoal)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRuns' coarse scenes (the same scene runner)");
	const nlohmann::json m = run(loadSceneFile(kScenes + "glued_plates.json"), 6.0);
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	const btVector3 at = crossing(m["planning"]["path"], 0.3);
	EXPECT_TRUE(std::abs(at.x()) > 0.56 || std::abs(at.z()) > 0.15) << "crosses the plates' height at (" << at.x() << ", " << at.z() << ")";
	EXPECT_TRUE(m["outcome"]["goal_reached"].get<bool>()) << m["outcome"].dump();
	EXPECT_FALSE(m["stability"]["nan"].get<bool>());
}

TEST(SceneShrink, GluedPlatesHeuristicPlansIntoTheGapAndStalls)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRuns' coarse scenes (the same scene runner)");
	SceneDescription scene = loadSceneFile(kScenes + "glued_plates.json");
	scene.m_planner.m_shrinkMethod = "heuristic";
	const nlohmann::json m = run(scene, 3.0);
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	const btVector3 at = crossing(m["planning"]["path"], 0.3);
	EXPECT_LT(std::abs(at.x()), 0.06) << "crosses the plates' height at (" << at.x() << ", " << at.z() << ")";
	EXPECT_LT(std::abs(at.z()), 0.15);
	EXPECT_FALSE(m["outcome"]["goal_reached"].get<bool>());
	EXPECT_GT(m["outcome"]["final_distance_m"].get<double>(), 0.3);  // below the gap (goal 0.35 m above it)
}
