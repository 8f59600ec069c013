// btFemMultiRobotPlanner (issue 17): prioritized planning, wait and yield, determinism; and the
// follower's limits (max force) and waits.
#include "PlannerTestScenes.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>

namespace
{
/// Rigid plates (100 times the robots' E) with a gap 0.5 wide, robots of radius 0.2: one robot
/// fits through at a time. Robot a starts below left, robot b above right; each goal is on the
/// other side.
struct SwapScene
{
	SwapScene()
	{
		const btFemMaterial robot(btScalar(1e5), btScalar(0.3), btScalar(1000));
		const btFemMaterial plate(btScalar(1e7), btScalar(0.3), btScalar(1000));
		m_a = m_scene.add(btFemTetMesh::sphere(btScalar(0.2), 2), robot, btVector3(-0.7f, 0, 0), "a");
		m_b = m_scene.add(btFemTetMesh::sphere(btScalar(0.2), 2), robot, btVector3(0.7f, 2.0f, 0), "b");
		m_scene.m_obstacles.clear();  // the robots are not obstacles of the multi-robot planner
		m_scene.add(plannerPlateMesh(), plate, btVector3(-0.75f, 1.0f, 0), "left plate");
		m_scene.add(plannerPlateMesh(), plate, btVector3(0.75f, 1.0f, 0), "right plate");
		m_scene.m_boundsMin = btVector3(-1.3f, -0.4f, -0.3f);
		m_scene.m_boundsMax = btVector3(1.3f, 2.4f, 0.3f);
	}
	btFemMultiRobotResult plan(unsigned seed = 1)
	{
		btFemMultiRobotSettings settings;
		settings.m_guide = heuristicSettings();
		settings.m_guide.m_seed = seed;
		btFemMultiRobotPlanner planner(m_scene.m_obstacles, m_scene.m_boundsMin, m_scene.m_boundsMax, settings);
		planner.addRobot(m_a, btVector3(-0.7f, 2.0f, 0), 0.3);
		planner.addRobot(m_b, btVector3(0.7f, 0, 0), 0.3);
		m_settings = planner.getSettings();
		return planner.plan();
	}
	PlannerScene m_scene;
	btFemBody *m_a, *m_b;
	btFemMultiRobotSettings m_settings;
};
}  // namespace

TEST(PlannerMultiRobot, TwoRobotsSwappingThroughOneGapGetNonOverlappingSchedules)
{
	SwapScene scene;
	const btFemMultiRobotResult result = scene.plan();
	ASSERT_TRUE(result.m_found) << result.m_error;
	ASSERT_EQ(result.m_robots.size(), 2u);
	const btFemRobotPlan &a = result.m_robots[0], &b = result.m_robots[1];
	EXPECT_EQ(a.m_name, "a");
	EXPECT_EQ(a.m_startDelay, 0);  // first in the order: no one to wait for
	EXPECT_GT(b.m_startDelay, 0);  // the gap is taken when b would get there: b waits
	ASSERT_EQ(b.m_waits.size(), 1u);
	EXPECT_EQ(b.m_waits[0].m_s, 0);
	EXPECT_EQ(b.m_waits[0].m_until, b.m_startDelay);
	// Both paths go through the gap (|x| < 0.25 at the plates' height).
	for (const btFemRobotPlan* p : {&a, &b})
	{
		bool throughGap = false;
		for (size_t i = 1; i < p->m_path.size(); ++i)
			throughGap = throughGap || ((p->m_path[i - 1].y() - 1) * (p->m_path[i].y() - 1) <= 0 && std::abs(p->m_path[i].x()) < 0.25f);
		EXPECT_TRUE(throughGap) << p->m_name;
	}
	// The timed schedules keep the robots apart, sampled finer than the planner did.
	const btFemMultiRobotSettings& s = scene.m_settings;
	EXPECT_GE(btFemMultiRobotPlanner::scheduleClearance(a, b, s.m_margin, 0.01, s.m_timeSlack), 0);
	// Without the delay they would meet in the gap.
	btFemRobotPlan eager = b;
	eager.m_startDelay = 0;
	eager.m_arrivalTime = eager.m_length / eager.m_speed;
	EXPECT_LT(btFemMultiRobotPlanner::scheduleClearance(a, eager, s.m_margin, 0.01, 0), 0);
}

namespace
{
/// The plates of SwapScene (gap 0.5, robots of radius 0.2: one at a time) and robots that trade
/// places: each robot's goal is where another one starts (issue 31, "robots in space and time").
struct TradeScene
{
	explicit TradeScene(const std::vector<btVector3>& places)
	{
		const btFemMaterial robot(btScalar(1e5), btScalar(0.3), btScalar(1000));
		const btFemMaterial plate(btScalar(1e7), btScalar(0.3), btScalar(1000));
		for (size_t k = 0; k < places.size(); ++k)
			m_robots.push_back(m_scene.add(btFemTetMesh::sphere(btScalar(0.2), 2), robot, places[k], std::string(1, char('a' + k))));
		m_scene.m_obstacles.clear();
		m_scene.add(plannerPlateMesh(), plate, btVector3(-0.75f, 1.0f, 0), "left plate");
		m_scene.add(plannerPlateMesh(), plate, btVector3(0.75f, 1.0f, 0), "right plate");
		m_scene.m_boundsMin = btVector3(-1.3f, -0.8f, -0.3f);
		m_scene.m_boundsMax = btVector3(1.3f, 2.4f, 0.3f);
		m_places = places;
	}
	/// Robot k goes to place k + 1 (the last to place 0).
	btFemMultiRobotResult plan()
	{
		btFemMultiRobotSettings settings;
		settings.m_guide = heuristicSettings();
		settings.m_guide.m_seed = 1;
		btFemMultiRobotPlanner planner(m_scene.m_obstacles, m_scene.m_boundsMin, m_scene.m_boundsMax, settings);
		for (size_t k = 0; k < m_robots.size(); ++k) planner.addRobot(m_robots[k], m_places[(k + 1) % m_places.size()], 0.3);
		m_settings = planner.getSettings();
		return planner.plan();
	}
	PlannerScene m_scene;
	std::vector<btFemBody*> m_robots;
	std::vector<btVector3> m_places;
	btFemMultiRobotSettings m_settings;
};

/// Distance of a point from a polyline, written here (not the planner's).
double distanceToPolyline(const btVector3& p, const std::vector<btVector3>& path)
{
	double best = double((p - path.front()).length());
	for (size_t i = 1; i < path.size(); ++i)
	{
		const btVector3 d = path[i] - path[i - 1];
		const double t = std::clamp(double((p - path[i - 1]).dot(d) / d.length2()), 0.0, 1.0);
		best = std::min(best, double((p - path[i - 1] - btScalar(t) * d).length()));
	}
	return best;
}

/// The point at arc length s of a polyline.
btVector3 pointAlong(const std::vector<btVector3>& path, double s)
{
	for (size_t i = 1; i < path.size(); ++i)
	{
		const double len = double((path[i] - path[i - 1]).length());
		if (s <= len && len > 0) return path[i - 1] + btScalar(s / len) * (path[i] - path[i - 1]);
		s -= len;
	}
	return path.back();
}

/// Every pair of schedules keeps its robots apart, sampled five times finer than the planner did;
/// every path ends at its robot's goal.
void expectTradeIsSafe(const TradeScene& scene, const btFemMultiRobotResult& result)
{
	ASSERT_TRUE(result.m_found) << result.m_error;
	const btFemMultiRobotSettings& s = scene.m_settings;
	for (size_t k = 0; k < result.m_robots.size(); ++k)
	{
		const btVector3 goal = scene.m_places[(k + 1) % scene.m_places.size()];
		EXPECT_LT((result.m_robots[k].m_path.back() - goal).length(), 1e-4f) << result.m_robots[k].m_name;
		for (size_t j = k + 1; j < result.m_robots.size(); ++j)
			EXPECT_GE(btFemMultiRobotPlanner::scheduleClearance(result.m_robots[k], result.m_robots[j], s.m_margin, s.m_timeStep / 5, s.m_timeSlack), 0)
				<< result.m_robots[k].m_name << " and " << result.m_robots[j].m_name;
	}
}
}  // namespace

// Each goal exactly where the other robot starts, one gap: the other's start is not a wall for
// ever. One robot steps aside off the other's way, waits there until it is by, and goes on.
TEST(PlannerMultiRobot, TwoRobotsTradingPlacesThroughOneGapOneStepsAside)
{
	TradeScene scene({btVector3(0, 0, 0), btVector3(0, 2.0f, 0)});
	const btFemMultiRobotResult result = scene.plan();
	expectTradeIsSafe(scene, result);
	ASSERT_TRUE(result.m_found);
	int parked = 0;
	for (size_t k = 0; k < 2; ++k)
	{
		const btFemRobotPlan &p = result.m_robots[k], &other = result.m_robots[1 - k];
		if (p.m_parkS < 0) continue;
		++parked;
		// Its parking point is on its path, off the other's whole way, and it waits there for it.
		EXPECT_GT(p.m_parkS, 0);
		EXPECT_LT(p.m_parkS, p.m_length);
		EXPECT_GE(distanceToPolyline(p.m_parking, other.m_path), p.m_radius + other.m_radius + scene.m_settings.m_margin);
		ASSERT_FALSE(p.m_holdGates.empty());
		EXPECT_EQ(p.m_holdGates[0].m_robot, int(1 - k));
		EXPECT_EQ(p.m_holdGates[0].m_holdS, p.m_parkS);
		// It goes on only once the other is past every place within reach of its way on, so that
		// no lateness brings them together: checked here along the other's path, finely.
		const double gate = p.m_holdGates[0].m_s, reach = p.m_radius + other.m_radius + scene.m_settings.m_margin;
		EXPECT_GT(gate, 0);
		EXPECT_LE(gate, other.m_length);
		std::vector<btVector3> wayOn;
		for (double s = p.m_parkS; s <= p.m_length; s += 0.01) wayOn.push_back(pointAlong(p.m_path, s));
		for (double s = gate; s <= other.m_length; s += 0.01) EXPECT_GE(distanceToPolyline(pointAlong(other.m_path, s), wayOn), reach - 0.02) << s;
		// Nominally, too, it leaves after the other has come that far.
		EXPECT_GE(p.timeAt(p.m_parkS + 1e-3), other.timeAt(gate) - 1e-9);
	}
	EXPECT_EQ(parked, 1);
}

// Three robots rotate places (a to b's, b to c's, c to a's): a cycle of starts and goals, two of
// the ways through the one gap in opposite directions.
TEST(PlannerMultiRobot, ThreeRobotsRotatingPlacesAllGetSafeSchedules)
{
	TradeScene scene({btVector3(-0.7f, 0, 0), btVector3(0.7f, 0, 0), btVector3(0, 2.0f, 0)});
	const btFemMultiRobotResult result = scene.plan();
	expectTradeIsSafe(scene, result);
	ASSERT_TRUE(result.m_found);
	int parked = 0;
	for (const btFemRobotPlan& p : result.m_robots) parked += p.m_parkS >= 0;
	EXPECT_GE(parked, 1);  // a cycle: someone has to make room
}

// What cannot be resolved in time is still an error that names it: two robots with one goal.
TEST(PlannerMultiRobot, TwoRobotsWithOneGoalIsAnError)
{
	TradeScene scene({btVector3(-0.7f, 0, 0), btVector3(0.7f, 0, 0)});
	btFemMultiRobotSettings settings;
	settings.m_guide = heuristicSettings();
	btFemMultiRobotPlanner planner(scene.m_scene.m_obstacles, scene.m_scene.m_boundsMin, scene.m_scene.m_boundsMax, settings);
	planner.addRobot(scene.m_robots[0], btVector3(0, 2.0f, 0), 0.3);
	planner.addRobot(scene.m_robots[1], btVector3(0, 2.0f, 0), 0.3);
	const btFemMultiRobotResult result = planner.plan();
	EXPECT_FALSE(result.m_found);
	EXPECT_NE(result.m_error.find("goal of robot 'a'"), std::string::npos) << result.m_error;
}

TEST(PlannerMultiRobot, SameSeedGivesTheSamePathsAndDelays)
{
	SwapScene one, two;
	const btFemMultiRobotResult r1 = one.plan(7), r2 = two.plan(7);
	ASSERT_TRUE(r1.m_found && r2.m_found) << r1.m_error << r2.m_error;
	for (size_t k = 0; k < 2; ++k)
	{
		EXPECT_EQ(r1.m_robots[k].m_path, r2.m_robots[k].m_path);
		EXPECT_EQ(r1.m_robots[k].m_startDelay, r2.m_robots[k].m_startDelay);
	}
}

TEST(PlannerMultiRobot, BadInputIsAnError)
{
	SwapScene scene;
	btFemMultiRobotPlanner planner(scene.m_scene.m_obstacles, scene.m_scene.m_boundsMin, scene.m_scene.m_boundsMax);
	planner.addRobot(scene.m_a, btVector3(0, 2, 0), 0.3);
	EXPECT_THROW(planner.addRobot(scene.m_a, btVector3(0, 2, 0), 0.3), btFemError);  // twice
	EXPECT_THROW(planner.addRobot(nullptr, btVector3(0, 2, 0), 0.3), btFemError);
	EXPECT_THROW(planner.addRobot(scene.m_b, btVector3(0, 2, 0), 0), btFemError);
	btFemMultiRobotSettings settings;
	settings.m_timeStep = 0;
	EXPECT_THROW(btFemMultiRobotPlanner(scene.m_scene.m_obstacles, scene.m_scene.m_boundsMin, scene.m_scene.m_boundsMax, settings), btFemError);
}

TEST(PlannerFollower, MaxForceCapsTheSummedControlForce)
{
	btDefaultCollisionConfiguration configuration;
	btCollisionDispatcher dispatcher(&configuration);
	btDbvtBroadphase broadphase;
	btSequentialImpulseConstraintSolver solver;
	btFemDynamicsWorld worldObject(&dispatcher, &broadphase, &solver, &configuration);
	btFemDynamicsWorld* world = &worldObject;
	world->setGravity(btVector3(0, 0, 0));
	btFemBody robot(btFemTetMesh::sphere(btScalar(0.1), 2), btFemMaterial(btScalar(1e5), btScalar(0.3), btScalar(1000)));
	world->addFemBody(&robot);
	btFemPathFollowerSettings settings;
	settings.m_maxForce = 0.5;  // N; the robot weighs ~4 kg, so 0.5 N is ~0.12 m/s^2 of the 3 asked for
	btFemPathFollower follower(&robot, {robot.getNodePosition(0), btVector3(0, 1, 0)}, btScalar(0.05), btScalar(3), btScalar(0.3), settings);
	world->addAction(&follower);
	double peak = 0;
	for (int i = 0; i < 30; ++i)
	{
		world->stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
		peak = std::max(peak, follower.getLastForce());
	}
	EXPECT_GT(peak, 0.4);
	EXPECT_LE(peak, 0.5 * (1 + 1e-9));
	world->removeAction(&follower);
	world->removeFemBody(&robot);
}

TEST(PlannerFollower, AStartDelayHoldsTheRobotUntilItsTime)
{
	btDefaultCollisionConfiguration configuration;
	btCollisionDispatcher dispatcher(&configuration);
	btDbvtBroadphase broadphase;
	btSequentialImpulseConstraintSolver solver;
	btFemDynamicsWorld world(&dispatcher, &broadphase, &solver, &configuration);
	world.setGravity(btVector3(0, 0, 0));
	btFemBody robot(btFemTetMesh::sphere(btScalar(0.1), 2), btFemMaterial(btScalar(1e5), btScalar(0.3), btScalar(1000)));
	world.addFemBody(&robot);
	btFemPathFollowerSettings settings;
	settings.m_waits.push_back({0.0, 0.5});
	const int control = btFemControlNode::find(robot);
	const btVector3 start = robot.getNodePosition(control);
	btFemPathFollower follower(&robot, {start, start + btVector3(0, 1, 0)}, btScalar(0.05), btScalar(3), btScalar(0.3), settings);
	world.addAction(&follower);
	for (int i = 0; i < 27; ++i) world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));  // 0.45 s
	EXPECT_LT((robot.getNodePosition(control) - start).length(), 1e-3);
	for (int i = 0; i < 60; ++i) world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
	EXPECT_GT((robot.getNodePosition(control) - start).length(), 0.05);
	world.removeAction(&follower);
	world.removeFemBody(&robot);
}
