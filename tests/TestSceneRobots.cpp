// Several robots in one deformable world (issue 17): the shipped scenes arrive without
// penetrating, the lower-priority robot waits, and a run is deterministic.
#include "scene/SceneRunner.h"
#include "ReleasePassOnly.h"

#include <gtest/gtest.h>
#include <string>

namespace
{
nlohmann::json run(const SceneDescription& scene)
{
	SceneRunOptions options;
	options.m_render = false;
	options.m_quiet = true;
	return runScene(scene, options);
}

SceneDescription shipped(const std::string& name) { return loadSceneFile(std::string(BULLETFEM_SOURCE_DIR) + "/data/scenes/" + name + ".json"); }

/// Every robot arrives, nothing penetrates beyond the limit, and every check passed.
void expectAllArrived(const nlohmann::json& m, size_t robots)
{
	ASSERT_TRUE(m["planning"]["found"].get<bool>()) << m["planning"]["error"];
	ASSERT_EQ(m["outcome"]["robots"].size(), robots);
	for (const auto& r : m["outcome"]["robots"].items())
	{
		EXPECT_TRUE(r.value()["goal_reached"].get<bool>()) << r.key();
		EXPECT_LE(r.value()["final_distance_m"].get<double>(), 0.05) << r.key();
	}
	EXPECT_TRUE(m["outcome"]["goal_reached"].get<bool>());
	const double limit = m["checks"]["penetration_limit_m"].get<double>();
	EXPECT_LE(m["contact"]["max_penetration_m"].get<double>(), limit);
	EXPECT_LE(m["contact"]["robot_robot_max_penetration_m"].get<double>(), limit);
	EXPECT_TRUE(m["passed"].get<bool>()) << m["failures"];
}

/// metrics.json without the wall-clock numbers.
nlohmann::json withoutTimes(nlohmann::json m)
{
	for (const char* key : {"wall_s", "steps_per_s", "frames_per_s", "realtime_factor", "fem_solve_s", "contact_s"}) m["simulation"].erase(key);
	m["planning"].erase("time_s");
	return m;
}
}  // namespace

TEST(SceneRobots, TwoRobotsSwapThroughOneGapAndBothArrive)
{
	const nlohmann::json m = run(shipped("two_robots_swap"));
	expectAllArrived(m, 2);
	// The gap takes one robot at a time: the second in scene order waits for the first.
	EXPECT_EQ(m["planning"]["robots"]["robot_a"]["start_delay_s"].get<double>(), 0);
	EXPECT_GT(m["planning"]["robots"]["robot_b"]["start_delay_s"].get<double>(), 0);
	EXPECT_LT(m["outcome"]["robots"]["robot_a"]["time_to_goal_s"].get<double>(), m["outcome"]["robots"]["robot_b"]["time_to_goal_s"].get<double>());
}

// Issue 31, robots in space and time: each goal exactly where the other robot starts, one gap,
// the default (physical) planner. The other's start is not a wall for ever: one robot steps aside,
// waits there until the other is by, and both arrive without touching.
TEST(SceneRobots, TwoRobotsTradePlacesThroughOneGapAndBothArrive)
{
	const nlohmann::json m = run(shipped("two_robots_trade"));
	expectAllArrived(m, 2);
	const nlohmann::json& plans = m["planning"]["robots"];
	const bool aParks = !plans["robot_a"]["parking"].is_null(), bParks = !plans["robot_b"]["parking"].is_null();
	ASSERT_NE(aParks, bParks);  // exactly one makes room
	const std::string parked = aParks ? "robot_a" : "robot_b", other = aParks ? "robot_b" : "robot_a";
	ASSERT_FALSE(plans[parked]["waits_aside_for"].empty());
	EXPECT_EQ(plans[parked]["waits_aside_for"][0]["robot"], other);
	const nlohmann::json& outcome = m["outcome"]["robots"];
	EXPECT_LT(outcome[other]["time_to_goal_s"].get<double>(), outcome[parked]["time_to_goal_s"].get<double>());
}

// The schedule is nominal; the robot that goes first may be far slower (capped at 0.3 N against
// its damping, about a third of its planned speed). The parked robot waits for its progress
// (btFemRobotHoldGate), not for its planned time, so they still never touch.
TEST(SceneRobots, AParkedRobotWaitsForALateOne)
{
	SceneDescription scene = shipped("two_robots_trade");
	const nlohmann::json planned = run(scene)["planning"]["robots"];
	const std::string first = planned["robot_a"]["parking"].is_null() ? "robot_a" : "robot_b";
	for (SceneBody& b : scene.m_bodies)
		if (b.m_name == first) b.m_limits.m_maxForce = 0.3;
	scene.m_duration = 60;
	const nlohmann::json m = run(scene);
	expectAllArrived(m, 2);
	const nlohmann::json& outcome = m["outcome"]["robots"];
	const std::string parked = first == "robot_a" ? "robot_b" : "robot_a";
	EXPECT_GT(outcome[first]["time_to_goal_s"].get<double>(), m["planning"]["robots"][first]["length_m"].get<double>() / 0.3 + 2);  // late
	EXPECT_LT(outcome[first]["time_to_goal_s"].get<double>(), outcome[parked]["time_to_goal_s"].get<double>());
}

// Three robots rotate places (a to b's start, b to c's, c to a's): a cycle; all arrive.
TEST(SceneRobots, ThreeRobotsRotatePlacesAndAllArrive)
{
	const nlohmann::json m = run(shipped("three_robots_rotate"));
	expectAllArrived(m, 3);
	int parked = 0;
	for (const auto& r : m["planning"]["robots"].items()) parked += !r.value()["parking"].is_null();
	EXPECT_GE(parked, 1);
}

TEST(SceneRobots, SixRobotsCrossTheSoftFieldAndAllArrive)
{
	const SceneDescription scene = shipped("crowd");
	ASSERT_GE(scene.robotIndices().size(), 6u);
	expectAllArrived(run(scene), scene.robotIndices().size());
}

TEST(SceneRobots, SameSceneAndSeedGiveTheSamePathsAndMetrics)
{
	const SceneDescription scene = shipped("two_robots_swap");
	const nlohmann::json a = withoutTimes(run(scene)), b = withoutTimes(run(scene));
	EXPECT_EQ(a["planning"]["robots"].dump(), b["planning"]["robots"].dump());
	EXPECT_EQ(a.dump(), b.dump());
}

TEST(SceneRobots, OneRobotSceneKeepsItsMetricsAndGetsItsRobotEntry)
{
	const nlohmann::json m = run(shipped("parallel_plates"));
	ASSERT_TRUE(m["outcome"]["robots"].contains("robot"));
	const nlohmann::json& r = m["outcome"]["robots"]["robot"];
	EXPECT_EQ(r["goal_reached"], m["outcome"]["goal_reached"]);
	EXPECT_EQ(r["time_to_goal_s"], m["outcome"]["time_to_goal_s"]);
	EXPECT_EQ(r["final_distance_m"], m["outcome"]["final_distance_m"]);
	EXPECT_GT(r["peak_force_N"].get<double>(), 0);
	EXPECT_FALSE(m["contact"].contains("robot_robot_max_penetration_m"));  // one robot: the keys of before
	EXPECT_FALSE(m["planning"].contains("robots"));
}

// limits.max_force: capped at 0.5 N (half of what it takes: since the follower pushes with its whole
// force when blocked, issue 32, 1 N gets through), the robot of parallel_plates cannot
// bend the plates apart and stalls at the gap, never pushing harder than 0.5 N; at 3 N it gets through.
TEST(SceneRobots, AWeakRobotStallsAtTheGapAndNeverExceedsItsMaxForce)
{
	SceneDescription scene = shipped("parallel_plates");
	const std::vector<int> robots = scene.robotIndices();
	ASSERT_EQ(robots.size(), 1u);
	SceneBody& robot = scene.m_bodies[size_t(robots[0])];
	robot.m_limits.m_maxForce = 0.5;
	const nlohmann::json weak = run(scene)["outcome"]["robots"][robot.m_name];
	EXPECT_FALSE(weak["goal_reached"].get<bool>());
	EXPECT_LE(weak["peak_force_N"].get<double>(), 0.5);
	const double gapHeight = 0.3, goalHeight = scene.m_goal.y();
	EXPECT_GT(weak["final_distance_m"].get<double>(), 0.5 * (goalHeight - gapHeight));  // not past the plates
	robot.m_limits.m_maxForce = 3;
	const nlohmann::json strong = run(scene)["outcome"]["robots"][robot.m_name];
	EXPECT_TRUE(strong["goal_reached"].get<bool>());
	EXPECT_LE(strong["peak_force_N"].get<double>(), 3.0);
}

// The schedule is nominal; a robot that is late must not be run into. Capped at 0.3 N, robot_a
// takes far longer than planned to cross the gap; robot_b's start waits for robot_a's progress
// (btFemRobotStartGate), not only for its planned delay, so it still goes second.
TEST(SceneRobots, ALateRobotDelaysTheStartOfTheNextOne)
{
	SceneDescription scene = shipped("two_robots_swap");
	scene.m_bodies[0].m_limits.m_maxForce = 0.3;
	scene.m_duration = 30;
	const nlohmann::json m = run(scene);
	expectAllArrived(m, 2);
	const nlohmann::json& robots = m["outcome"]["robots"];
	const double planned = m["planning"]["robots"]["robot_b"]["start_delay_s"].get<double>();
	EXPECT_GT(robots["robot_a"]["time_to_goal_s"].get<double>(), planned + 2);  // late: its planned arrival is before b's start
	EXPECT_LT(robots["robot_a"]["time_to_goal_s"].get<double>(), robots["robot_b"]["time_to_goal_s"].get<double>());
}

// Cooperation (issue 17): in helper_robot.json 'weak' (listed first, max_force 1.2 N) cannot bend
// the plates apart; alone it stalls in the gap. With 'strong' (no limit) in the scene, the
// planner, from the force estimate and the limits, plans 'strong' first, holds it in the gap, and
// both arrive, 'weak' never pushing harder than its limit.
TEST(SceneRobots, AStrongRobotHoldsTheGapOpenForAWeakOne)
{
	BULLETFEM_RELEASE_PASS_ONLY("SceneRobots.TwoRobotsSwapThroughOneGapAndBothArrive and AWeakRobotStallsAtTheGap...");
	const SceneDescription scene = shipped("helper_robot");
	ASSERT_EQ(scene.m_bodies[size_t(scene.robotIndices()[0])].m_name, "weak");  // not ordered by the file
	const double limit = scene.m_bodies[size_t(scene.robotIndices()[0])].m_limits.m_maxForce;

	SceneDescription alone = scene;
	alone.m_bodies.erase(alone.m_bodies.begin() + scene.robotIndices()[1]);
	const nlohmann::json stalled = run(alone)["outcome"]["robots"]["weak"];
	EXPECT_FALSE(stalled["goal_reached"].get<bool>());
	EXPECT_LE(stalled["peak_force_N"].get<double>(), limit);

	const nlohmann::json m = run(scene);
	expectAllArrived(m, 2);
	EXPECT_LE(m["outcome"]["robots"]["weak"]["peak_force_N"].get<double>(), limit);
	const nlohmann::json& plan = m["planning"]["robots"];
	EXPECT_EQ(plan["weak"]["helper"], "strong");
	EXPECT_EQ(plan["strong"]["helps"], "weak");
	EXPECT_LT(plan["strong"]["priority"].get<int>(), plan["weak"]["priority"].get<int>());
	EXPECT_GT(plan["weak"]["needed_force_N"].get<double>(), limit);
}

// limits.max_strain: the soft robot of parallel_plates_soft_robot squeezes through the gap at an
// RMS strain of about 0.06; told to keep to 0.02 it backs off (pushes less while above it), so it
// is strained less, and still gets through. A back-off, not a bound: the plates strain it too.
TEST(SceneRobots, MaxStrainMakesTheRobotBackOff)
{
	SceneDescription scene = shipped("parallel_plates_soft_robot");
	SceneBody& robot = scene.m_bodies[size_t(scene.robotIndices()[0])];
	const nlohmann::json free = run(scene)["outcome"]["robots"][robot.m_name];
	robot.m_limits.m_maxStrain = 0.02;
	const nlohmann::json careful = run(scene)["outcome"]["robots"][robot.m_name];
	ASSERT_GT(free["peak_rms_strain"].get<double>(), 0.02);
	EXPECT_LT(careful["peak_rms_strain"].get<double>(), free["peak_rms_strain"].get<double>());
	EXPECT_TRUE(careful["goal_reached"].get<bool>());
}

// Issue 34: metrics.json "warnings" says what passed unremarked before. A robot that cannot push
// (max_force 1e-9 N) never moves; under gravity with nothing below it, it falls out of the bounds.
// A shipped scene that runs as meant has none.
TEST(SceneRobots, WarningsNameABodyThatLeavesTheBoundsAndARobotThatNeverMoves)
{
	EXPECT_TRUE(run(shipped("parallel_plates"))["warnings"].empty());
	SceneDescription scene = shipped("parallel_plates");
	SceneBody& robot = scene.m_bodies[size_t(scene.robotIndices()[0])];
	robot.m_limits.m_maxForce = 1e-9;
	scene.m_duration = 1.0;
	const nlohmann::json still = run(scene)["warnings"];
	ASSERT_EQ(still.size(), 1u) << still;
	EXPECT_NE(still[0].get<std::string>().find("robot '" + robot.m_name + "' never moved"), std::string::npos) << still;
	scene.m_gravity = btVector3(0, -9.81f, 0);
	const nlohmann::json fell = run(scene)["warnings"];
	bool left = false;
	for (const nlohmann::json& w : fell) left = left || w.get<std::string>().find("body '" + robot.m_name + "' left the scene's bounds") != std::string::npos;
	EXPECT_TRUE(left) << fell;
}
