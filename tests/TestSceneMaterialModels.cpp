// The material models in the paper's squeeze (issue 35): the soft robot of
// parallel_plates_soft_robot.json pushed through a gap half its width (g = 0.10 m between the
// stiff plates' inner edges, as docs/results.md's squeeze grid sets it) as a stable neo-Hookean
// body with no volume term. The corotational robot needs the volume term there, which then
// holds a material that cannot hold its own volume (it stalls at pushes 3, 10 and 15).
#include "scene/SceneRunner.h"
#include "scene/SceneWorld.h"

#include <gtest/gtest.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace
{
/// The shipped squeeze with gap g, the robot's model, Poisson ratio and push, and no volume term.
nlohmann::json squeeze(double gap, const char* model, double poissonRatio, double push)
{
	const std::string path = std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/parallel_plates_soft_robot.json";
	std::ifstream in(path);
	nlohmann::json scene = nlohmann::json::parse(in);
	for (nlohmann::json& body : scene["bodies"])
	{
		const double side = body["name"] == "left_plate" ? -1 : body["name"] == "right_plate" ? 1 : 0;
		if (side != 0)
		{
			// As squeeze_grid.json: each plate and its clamp move by (g - 0.18) / 2 away from x = 0.
			body["position"][0] = side * (0.5 * gap + 0.27);
			body["fixed"][0]["min"][0] = side * (0.5 * gap + (side < 0 ? 0.55 : 0.53));
			body["fixed"][0]["max"][0] = side * (0.5 * gap + (side < 0 ? 0.53 : 0.55));
			continue;
		}
		body["material"]["model"] = model;
		body["material"]["poisson_ratio"] = poissonRatio;
		body["volume_constraint"] = false;
	}
	scene["follower"]["acceleration"] = push;
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	return runScene(parseScene(scene.dump(), path), options);
}

void expectThrough(const nlohmann::json& m)
{
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	EXPECT_TRUE(m["outcome"]["goal_reached"].get<bool>()) << m["outcome"].dump(1);
	EXPECT_EQ(m["contact"]["max_penetration_m"].get<double>(), 0.0);
	EXPECT_FALSE(m["stability"]["nan"].get<bool>());
}
}  // namespace

TEST(SceneMaterialModels, NeoHookeanRobotSqueezesThroughHalfItsWidthWithoutAVolumeTerm)
{
	// The shipped robot's material (nu = 0.3) is compressible: it gives up volume in the gap as
	// such a material does (23-37 % at the narrowest point).
	for (double push : {6.0, 10.0, 15.0})
	{
		const nlohmann::json m = squeeze(0.10, "stable_neo_hookean", 0.3, push);
		std::printf("nu 0.30 push %4.1f: goal %d at %.2f s, volume change %.3f\n", push, int(m["outcome"]["goal_reached"].get<bool>()),
					m["outcome"]["robots"]["robot"]["time_to_goal_s"].is_number() ? m["outcome"]["robots"]["robot"]["time_to_goal_s"].get<double>() : -1.0,
					m["volume"]["max_relative_change"]["robot"].get<double>());
		SCOPED_TRACE("push " + std::to_string(push));
		expectThrough(m);
	}
}

TEST(SceneMaterialModels, NearlyIncompressibleNeoHookeanRobotKeepsItsVolumeThroughTheSqueeze)
{
	// nu = 0.49 and no volume term: the energy itself holds the volume (1.5 % at most) while the
	// robot passes a gap half its width. (At push 6 such a robot stalls: too weak to squeeze it.)
	for (double push : {10.0, 15.0})
	{
		const nlohmann::json m = squeeze(0.10, "stable_neo_hookean", 0.49, push);
		SCOPED_TRACE("push " + std::to_string(push));
		expectThrough(m);
		EXPECT_LT(m["volume"]["max_relative_change"]["robot"].get<double>(), 0.02);
	}
}
