// Scene JSON: strict parsing with key paths, and the shipped scenes' sizes.
#include "scene/SceneDescription.h"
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
  "goal": [0, 0.5, 0]
})";

void expectError(std::string text, const std::string& from, const std::string& to, const std::string& fragment)
{
	const size_t at = text.find(from);
	ASSERT_NE(at, std::string::npos) << from;
	text.replace(at, from.size(), to);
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
}  // namespace

TEST(SceneFiles, MinimalSceneParses)
{
	const SceneDescription s = parseScene(kMinimal, "mini.json");
	EXPECT_EQ(s.m_bodies.size(), 1u);
	EXPECT_EQ(s.robot().m_name, "robot");
	EXPECT_NEAR(s.m_timeStep, 1.0 / 60, 1e-12);
}

TEST(SceneFiles, ErrorsNameTheKeyPath)
{
	expectError(kMinimal, "\"poisson_ratio\": 0.3", "\"poisson_ratio\": 0.5", "bodies[0].material");
	expectError(kMinimal, "\"poisson_ratio\": 0.3", "\"poisson_ratio\": 0.3, \"youngs\": 1", "bodies[0].material.youngs: unknown key");
	expectError(kMinimal, "\"youngs_modulus\": 1e5", "\"youngs_modulus\": -3", "bodies[0].material.youngs_modulus: must be > 0");
	expectError(kMinimal, "\"radius\": 0.1", "\"radius\": \"big\"", "bodies[0].mesh.radius: expected a number");
	expectError(kMinimal, "\"generator\": \"sphere\"", "\"generator\": \"torus\"", "bodies[0].mesh.generator: unknown generator");
	expectError(kMinimal, "\"goal\": [0, 0.5, 0]", "\"goal\": [0, 0.5]", "goal: expected an array of 3 numbers");
	expectError(kMinimal, "\"max\": [1, 1, 1]", "\"max\": [1, -2, 1]", "bounds: min must be below max");
	expectError(kMinimal, "\"goal\"", "\"gaol\"", "missing required key");
	expectError("[1, 2]", "1, 2", "1", "top level: expected a JSON object");
	expectError(kMinimal, "\"name\": \"t\",", "\"name\": \"t\", \"time_step\": 0,", "time_step: must be > 0");
	expectError(kMinimal, "}]", "}, {\"name\": \"robot\", \"mesh\": {\"generator\": \"box\", \"half_extents\": [1,1,1], \"cells\": [1,1,1]}, "
								"\"material\": {\"youngs_modulus\": 1e5, \"poisson_ratio\": 0.3, \"density\": 1000}}]",
				"duplicate body name 'robot'");
	expectError(kMinimal, "\"goal\": [0, 0.5, 0]", "\"goal\": [0, 0.5, 0", "not valid JSON");
	expectError(kMinimal, "\"goal\": [0, 0.5, 0]", "\"goal\": [0, 1e999, 0]", "not valid JSON");  // found by the fuzzer
}

// Defect 9 (issue 13): a value btScalar cannot hold reached btFemBody::transform, whose message
// named neither the file nor the key; material errors named the object, not the key.
TEST(SceneFiles, OutOfRangeNumbersAndMaterialErrorsNameTheKey)
{
	expectError(kMinimal, "\"goal\": [0, 0.5, 0]", "\"goal\": [0, 0.5, 0], \"gravity\": [0, -1e39, 0]", "gravity: ");
	std::string placed = kMinimal;
	placed.replace(placed.find("\"material\""), 0, "\"position\": [1e39, 0, 0], ");
	expectError(placed, "\"radius\": 0.1", "\"radius\": 0.1", "bodies[0].position: ");
	expectError(kMinimal, "\"poisson_ratio\": 0.3", "\"poisson_ratio\": 0.5", "bodies[0].material.poisson_ratio: Poisson ratio = 0.5 is invalid");
	expectError(kMinimal, "\"density\": 1000", "\"density\": 1000, \"mass_damping\": 1e39", "bodies[0].material.mass_damping: ");
}

TEST(SceneFiles, MaterialModelIsReadAndAnUnknownOneNamesTheKey)
{
	EXPECT_EQ(parseScene(kMinimal, "mini.json").robot().m_material.m_model, btFemMaterialModel::Corotational);
	std::string text = kMinimal;
	text.replace(text.find("\"density\": 1000"), 0, "\"model\": \"stable_neo_hookean\", ");
	EXPECT_EQ(parseScene(text, "mini.json").robot().m_material.m_model, btFemMaterialModel::StableNeoHookean);
	expectError(kMinimal, "\"density\": 1000", "\"density\": 1000, \"model\": \"mooney_rivlin\"",
				"bodies[0].material.model: \"mooney_rivlin\" is not a material model (expected one of corotational, stable_neo_hookean, fixed_corotated)");
	expectError(kMinimal, "\"density\": 1000", "\"density\": 1000, \"model\": 3", "bodies[0].material.model");
}

TEST(SceneFiles, ToughnessIsReadAndANegativeOneNamesTheKey)
{
	EXPECT_EQ(parseScene(kMinimal, "mini.json").robot().m_material.m_toughness, 0);
	std::string text = kMinimal;
	text.replace(text.find("\"density\": 1000"), 0, "\"toughness\": 2500, ");
	EXPECT_EQ(parseScene(text, "mini.json").robot().m_material.m_toughness, btScalar(2500));
	expectError(kMinimal, "\"density\": 1000", "\"density\": 1000, \"toughness\": -1", "bodies[0].material.toughness");
}

TEST(SceneFiles, AFixedRegionWithoutNodesIsAnError)
{
	std::string text = kMinimal;
	text.replace(text.find("\"material\""), 0, "\"fixed\": [{\"min\": [5, 5, 5], \"max\": [6, 6, 6]}], ");
	const SceneDescription s = parseScene(text, "mini.json");
	EXPECT_THROW(SceneWorld world(s), btFemError);
}

TEST(SceneFiles, OrgansSceneHasTwoMeshOrgansOnAGroundPlane)
{
	const SceneDescription s = loadSceneFile(kScenes + "organs.json");
	ASSERT_EQ(s.m_bodies.size(), 3u);
	ASSERT_EQ(s.m_rigidBodies.size(), 1u);
	EXPECT_EQ(s.m_rigidBodies[0].m_shape.m_type, "plane");
	EXPECT_EQ(s.m_rigidBodies[0].m_mass, 0);
	EXPECT_LT(s.m_gravity.y(), -9);
	const SceneWorld world(s);
	for (int i = 0; i < world.getNumBodies(); ++i)
		if (i != world.robotIndex()) EXPECT_FALSE(world.bodyDescription(i).m_mesh.m_file.empty()) << "organs are Bullet meshes";
	EXPECT_LT(world.totalTets(), 2000);  // a quick scene: it runs in the default test suite
}

namespace
{
// Issue 17: two robots, each with its own goal; `EXTRA` is replaced by the test.
const char* kTwoRobots = R"({
  "name": "two", "bounds": {"min": [-1, -1, -1], "max": [1, 1, 1]},
  "bodies": [{"name": "a", "robot": true, "mesh": {"generator": "sphere", "radius": 0.1, "resolution": 2}, "position": [-0.5, 0, 0],
              "material": {"youngs_modulus": 1e5, "poisson_ratio": 0.3, "density": 1000}, "goal": [-0.5, 0.5, 0],
              "limits": {"max_force": 2, "max_strain": 0.1}, "follower": {"max_speed": 0.2}},
             {"name": "b", "robot": true, "mesh": {"generator": "sphere", "radius": 0.1, "resolution": 2}, "position": [0.5, 0, 0],
              "material": {"youngs_modulus": 1e5, "poisson_ratio": 0.3, "density": 1000}, "goal": [0.5, 0.5, 0]}]
})";
}  // namespace

TEST(SceneFiles, SeveralRobotsWithTheirOwnGoalsFollowersAndLimits)
{
	const SceneDescription s = parseScene(kTwoRobots, "mini.json");
	ASSERT_EQ(s.robotIndices(), (std::vector<int>{0, 1}));
	EXPECT_EQ(s.goalOf(0), btVector3(-0.5f, 0.5f, 0));
	EXPECT_EQ(s.goalOf(1), btVector3(0.5f, 0.5f, 0));
	EXPECT_DOUBLE_EQ(s.m_bodies[0].m_limits.m_maxForce, 2);
	EXPECT_DOUBLE_EQ(s.m_bodies[0].m_limits.m_maxStrain, 0.1);
	EXPECT_FALSE(std::isfinite(s.m_bodies[1].m_limits.m_maxForce));  // unlimited unless given
	EXPECT_DOUBLE_EQ(s.followerOf(0).m_maxSpeed, 0.2);
	EXPECT_DOUBLE_EQ(s.followerOf(1).m_maxSpeed, SceneFollower().m_maxSpeed);  // the top-level follower
	// One robot: the top-level goal, as before; or the robot's own.
	EXPECT_EQ(parseScene(kMinimal, "mini.json").goalOf(0), btVector3(0, 0.5f, 0));
}

TEST(SceneFiles, BadRobotsAreErrorsNamingTheKey)
{
	expectError(kTwoRobots, "\"name\": \"b\"", "\"name\": \"a\"", "bodies[1].name: duplicate robot name 'a'");
	expectError(kTwoRobots, ", \"goal\": [0.5, 0.5, 0]", "", "bodies[1].goal: missing required key");
	expectError(kTwoRobots, "\"max_force\": 2", "\"max_force\": 0", "bodies[0].limits.max_force: must be > 0");
	expectError(kTwoRobots, "\"max_force\": 2", "\"max_force\": -1", "bodies[0].limits.max_force: must be > 0");
	expectError(kTwoRobots, "\"max_strain\": 0.1", "\"max_strain\": 0", "bodies[0].limits.max_strain: must be > 0");
	expectError(kTwoRobots, "\"max_strain\": 0.1", "\"max_strain\": 0.1, \"max_torque\": 1", "bodies[0].limits.max_torque: unknown key");
	expectError(kTwoRobots, "\"follower\": {\"max_speed\": 0.2}", "\"follower\": {\"max_speed\": -1}", "bodies[0].follower.max_speed: must be > 0");
	// A goal on a body that is not a robot.
	expectError(kMinimal, "}]", "}, {\"name\": \"wall\", \"mesh\": {\"generator\": \"box\", \"half_extents\": [0.1,0.1,0.1], \"cells\": [1,1,1]}, "
								"\"position\": [0.5, 0, 0], \"goal\": [0, 0, 0], \"material\": {\"youngs_modulus\": 1e5, \"poisson_ratio\": 0.3, \"density\": 1000}}]",
				"bodies[1].goal: only a body with \"robot\": true");
}

TEST(SceneFiles, ShippedScenesMatchThePapersSizes)
{
	// Paper Table I: 376 tets for the plate scenes, 1,753 for spheres; within 15 %. The fine
	// variants have at least ten times as many.
	const struct
	{
		const char* m_name;
		int m_paperTets;
	} scenes[] = {{"parallel_plates", 376}, {"parallel_plates_soft_robot", 376}, {"offset_plates", 376}, {"spheres", 1753}};
	for (const auto& s : scenes)
	{
		const SceneWorld coarse(loadSceneFile(kScenes + s.m_name + ".json"));
		EXPECT_NEAR(coarse.totalTets(), s.m_paperTets, 0.15 * s.m_paperTets) << s.m_name;
		const SceneDescription fine = loadSceneFile(kScenes + s.m_name + "_fine.json");
		int tets = 0;
		for (size_t i = 0; i < fine.m_bodies.size(); ++i) tets += SceneWorld::buildMesh(fine, i).getNumTets();
		EXPECT_GE(tets, 10 * coarse.totalTets()) << s.m_name;
	}
}
