// btFemMultiRobotPlanner (issue 17): prioritized planning, wait and yield, determinism; and the
// follower's limits (max force) and waits.
#include "PlannerTestScenes.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>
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
