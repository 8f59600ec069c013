// Closed loop (issue 14): femplan re-plans when the robot stalls. staggered_plates planned with the
// paper's heuristic shrink (its path goes straight up through the plates' tips) stalls for good
// without re-planning and reaches its goal with it; the planner.replan keys are checked. (With the
// default physical shrink the path keeps off the plates' edges and needs no re-plan, issue 31.)
#include "scene/SceneRunner.h"
#include "ReleasePassOnly.h"

#include <BulletFEM/btFemError.h>

#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

namespace
{
std::string shipped(const std::string& name) { return std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/" + name + ".json"; }

nlohmann::json run(const SceneDescription& scene, double duration = -1)
{
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	options.m_duration = duration;
	return runScene(scene, options);
}

std::string readText(const std::string& path)
{
	std::ifstream in(path);
	std::ostringstream text;
	text << in.rdbuf();
	return text.str();
}

/// The shipped staggered_plates.json with one planner.replan key changed.
std::string withReplanKey(const std::string& key, const nlohmann::json& value)
{
	nlohmann::json scene = nlohmann::json::parse(readText(shipped("staggered_plates")));
	scene["planner"]["replan"][key] = value;
	return scene.dump();
}

std::string parseError(const std::string& text)
{
	try
	{
		parseScene(text, "x.json");
	}
	catch (const btFemError& e)
	{
		return e.what();
	}
	return "";
}

/// Nearest approach of a metrics path ([[x, y, z], ...]) to a point.
double nearestApproach(const nlohmann::json& path, const Eigen::Vector3d& c)
{
	double best = HUGE_VAL;
	for (size_t i = 1; i < path.size(); ++i)
	{
		const Eigen::Vector3d a(path[i - 1][0].get<double>(), path[i - 1][1].get<double>(), path[i - 1][2].get<double>());
		const Eigen::Vector3d b(path[i][0].get<double>(), path[i][1].get<double>(), path[i][2].get<double>());
		const double t = std::clamp((c - a).dot(b - a) / std::max(1e-30, (b - a).squaredNorm()), 0.0, 1.0);
		best = std::min(best, (a + t * (b - a) - c).norm());
	}
	return best;
}

Eigen::Vector3d vec(const nlohmann::json& v) { return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()); }
}  // namespace

// The whole scene twice (about a minute in Release); under AddressSanitizer (5-10x slower) it is
// left to the Release pass, like the fine scenes of TestSceneRuns.
TEST(SceneReplan, StaggeredPlatesStallWithoutReplanningAndReachTheGoalWithIt)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRuns' coarse scenes (the same scene runner)");
	SceneDescription scene = loadSceneFile(shipped("staggered_plates"));
	ASSERT_TRUE(scene.m_planner.m_replan.m_enabled);
	scene.m_planner.m_shrinkMethod = "heuristic";  // the straight path that stalls

	// Closed loop (the default): stalls, re-plans, arrives.
	const nlohmann::json with = run(scene);
	ASSERT_TRUE(with["planning"]["found"].get<bool>()) << with["planning"]["error"];
	EXPECT_TRUE(with["outcome"]["goal_reached"].get<bool>()) << with["outcome"].dump(1) << with["planning"]["paths"].dump();
	EXPECT_TRUE(with["passed"].get<bool>()) << with["failures"];
	const int replans = with["outcome"]["replans"].get<int>();
	EXPECT_GE(replans, 1);
	EXPECT_FALSE(with["outcome"]["stalled"].get<bool>());
	const nlohmann::json& paths = with["planning"]["paths"];
	ASSERT_EQ(paths.size(), size_t(replans) + 1);
	EXPECT_EQ(paths[0]["reason"], "initial");
	EXPECT_EQ(paths[0]["path"], with["planning"]["path"]);  // planning.path: the first plan, as before
	for (size_t i = 1; i < paths.size(); ++i)
	{
		const nlohmann::json& p = paths[i];
		EXPECT_EQ(p["reason"].get<std::string>().rfind("stalled at", 0), 0u) << p["reason"];
		EXPECT_GE(p["time_s"].get<double>(), scene.m_planner.m_replan.m_stallTime);
		if (!p["found"].get<bool>()) continue;
		// The new path starts where the robot was and keeps out of every penalty ball, except as
		// deep as its start or the goal lies in one (such a ball is clipped to keep them outside).
		const Eigen::Vector3d start = vec(p["start"]), goal(scene.m_goal.x(), scene.m_goal.y(), scene.m_goal.z());
		EXPECT_LT((vec(p["path"][0]) - start).norm(), 1e-6);
		ASSERT_GE(p["penalties"].size(), 2 * i);  // two a re-plan, accumulated
		for (const nlohmann::json& ball : p["penalties"])
		{
			const Eigen::Vector3d c = vec(ball["center"]);
			const double r = std::min({ball["radius_m"].get<double>(), (start - c).norm(), (goal - c).norm()});
			EXPECT_GE(nearestApproach(p["path"], c), r - 1e-4) << "path " << i << " enters the penalty at " << c.transpose();
		}
	}
	// The last path is the one it arrived on: it ends at the goal.
	const nlohmann::json& last = paths.back()["found"].get<bool>() ? paths.back()["path"] : paths[0]["path"];
	EXPECT_LT((vec(last.back()) - Eigen::Vector3d(scene.m_goal.x(), scene.m_goal.y(), scene.m_goal.z())).norm(), 1e-6);

	// Open loop: the same start stalls for good. Only as long as it takes to see the stall and
	// the stall time again past the time the closed loop re-planned (it is stuck, not slow).
	scene.m_planner.m_replan.m_enabled = false;
	const double firstReplan = paths[1]["time_s"].get<double>();
	const nlohmann::json without = run(scene, firstReplan + 2 * scene.m_planner.m_replan.m_stallTime);
	EXPECT_FALSE(without["outcome"]["goal_reached"].get<bool>());
	EXPECT_TRUE(without["outcome"]["stalled"].get<bool>());
	EXPECT_EQ(without["outcome"]["replans"].get<int>(), 0);
	EXPECT_EQ(without["planning"]["paths"].size(), 1u);
	EXPECT_FALSE(without["planning"]["replan"]["enabled"].get<bool>());
	// It stalled where the closed loop did: the first stall is the moment the closed loop re-planned.
	EXPECT_NEAR(without["outcome"]["first_stall_s"].get<double>(), firstReplan, 1e-9);
}

// A re-plan that finds no path is recorded and the run goes on. A tube-shaped planning box (0.1 m
// across) with a fully fixed soft wall in it: the heuristic shrinks the wall, so the point path
// passes it, and the robot stalls against it. The first re-plan finds a way round the two balls
// inside the tube; after the second stall the four balls close the tube and no path is left.
TEST(SceneReplan, AFailedReplanIsRecordedAndTheRunGoesOn)
{
	const std::string text = R"({
		"name": "tube_wall", "duration": 8,
		"bounds": {"min": [-0.3, -0.05, -0.05], "max": [1.2, 0.05, 0.05]},
		"bodies": [
			{"name": "robot", "robot": true, "mesh": {"generator": "sphere", "radius": 0.1, "resolution": 2},
			 "material": {"youngs_modulus": 1e6, "poisson_ratio": 0.3, "density": 1000, "mass_damping": 1.0}},
			{"name": "wall", "mesh": {"generator": "box", "half_extents": [0.05, 0.3, 0.3], "cells": [1, 2, 2]}, "position": [0.5, 0, 0],
			 "material": {"youngs_modulus": 1e4, "poisson_ratio": 0.3, "density": 1000, "mass_damping": 2.0},
			 "fixed": [{"min": [0.4, -0.4, -0.4], "max": [0.6, 0.4, 0.4]}]}],
		"goal": [1.0, 0, 0],
		"planner": {"time_limit": 0.5, "shrink": {"method": "heuristic", "max_shrink": 0.95}, "replan": {"stall_time": 1.0, "max_replans": 2}},
		"follower": {"max_distance": 0.05, "acceleration": 3.0, "max_speed": 0.3, "goal_tolerance": 0.03}})";
	const SceneDescription scene = parseScene(text, "tube_wall.json");
	const nlohmann::json m = run(scene);
	EXPECT_FALSE(m["outcome"]["goal_reached"].get<bool>());  // a fixed wall: nothing gets through
	EXPECT_TRUE(m["outcome"]["stalled"].get<bool>());
	EXPECT_EQ(m["outcome"]["replans"].get<int>(), 2);  // max_replans
	const nlohmann::json& paths = m["planning"]["paths"];
	ASSERT_EQ(paths.size(), 3u);
	EXPECT_TRUE(paths[1]["found"].get<bool>()) << paths[1]["error"];
	EXPECT_FALSE(paths[2]["found"].get<bool>());
	EXPECT_NE(paths[2]["error"].get<std::string>().find("penalty region"), std::string::npos) << paths[2]["error"];
	EXPECT_TRUE(paths[2]["path"].empty());
	// It ran to the end of its duration on the path it had, and said why it failed.
	EXPECT_NEAR(m["simulation"]["sim_time_s"].get<double>(), 8.0, 1e-9);
	EXPECT_FALSE(m["passed"].get<bool>());
	EXPECT_FALSE(m["stability"]["nan"].get<bool>());
}

TEST(SceneReplan, ReplanningIsOnByDefault)
{
	nlohmann::json scene = nlohmann::json::parse(readText(shipped("staggered_plates")));
	scene["planner"].erase("replan");
	const SceneDescription s = parseScene(scene.dump(), "x.json");
	EXPECT_TRUE(s.m_planner.m_replan.m_enabled);
	EXPECT_EQ(s.m_planner.m_replan.m_stallTime, 2.0);
	EXPECT_EQ(s.m_planner.m_replan.m_stallDistance, 0.0);
	EXPECT_EQ(s.m_planner.m_replan.m_maxReplans, 3);
}

TEST(SceneReplan, BadReplanKeysNameTheKey)
{
	auto expectError = [](const std::string& text, const std::string& key, const std::string& what) {
		const std::string e = parseError(text);
		EXPECT_NE(e.find(key), std::string::npos) << e;
		EXPECT_NE(e.find(what), std::string::npos) << e;
	};
	expectError(withReplanKey("stall_time", 0), "planner.replan.stall_time", "must be > 0");
	expectError(withReplanKey("stall_time", -1), "planner.replan.stall_time", "must be > 0");
	expectError(withReplanKey("stall_distance", -0.1), "planner.replan.stall_distance", "must be >= 0");
	expectError(withReplanKey("max_replans", -1), "planner.replan.max_replans", "must be in [0, 1000]");
	expectError(withReplanKey("max_replans", 1.5), "planner.replan.max_replans", "expected an integer");
	expectError(withReplanKey("enabled", "yes"), "planner.replan.enabled", "");
	expectError(withReplanKey("stall", 1), "planner.replan", "stall");
	EXPECT_EQ(parseError(withReplanKey("max_replans", 0)), "");
}
