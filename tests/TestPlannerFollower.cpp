// Path follower (paper III.B): a free FEM ball driven along a guide path by an action.
#include "PlannerTestScenes.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace
{
/// A complete Bullet world with the FEM extension, no gravity.
struct FollowerWorld
{
	btDefaultCollisionConfiguration m_configuration;
	btCollisionDispatcher m_dispatcher{&m_configuration};
	btDbvtBroadphase m_broadphase;
	btSequentialImpulseConstraintSolver m_solver;
	btFemDynamicsWorld m_world{&m_dispatcher, &m_broadphase, &m_solver, &m_configuration};
	btFemBody m_ball{btFemTetMesh::sphere(btScalar(0.1), 3), btFemMaterial(btScalar(1e5), btScalar(0.3), btScalar(1000))};

	explicit FollowerWorld(bool withBall = true) : m_withBall(withBall)
	{
		m_world.setGravity(btVector3(0, 0, 0));
		m_ball.setName("ball");
		if (m_withBall) m_world.addFemBody(&m_ball);
	}
	~FollowerWorld()
	{
		if (m_withBall) m_world.removeFemBody(&m_ball);
	}
	bool m_withBall;
};

/// What one run measured, every substep.
struct FollowerRun
{
	double m_maxDistance = 0;     ///< control point to the path (independent polyline distance)
	double m_maxSpeed = 0;        ///< control point speed
	double m_maxComSpeed = 0;     ///< centre-of-mass speed
	double m_timeToGoal = -1;     ///< when goalReached() first held (s)
	bool m_progressMonotone = true;
	std::vector<btVector3> m_trace; ///< control point positions
};

const btScalar kSubstep = btScalar(1.0 / 240);

FollowerRun run(FollowerWorld& w, btFemPathFollower& follower, const std::vector<btVector3>& path, double seconds)
{
	FollowerRun out;
	const int control = follower.getControlNode();
	double progress = 0;
	const int steps = int(seconds / double(kSubstep));
	for (int i = 0; i < steps; ++i)
	{
		w.m_world.stepSimulation(kSubstep, 1, kSubstep);
		const btVector3 x = w.m_ball.getNodePosition(control);
		out.m_trace.push_back(x);
		out.m_maxDistance = std::max(out.m_maxDistance, pointPolylineDistance(x, path));
		out.m_maxSpeed = std::max(out.m_maxSpeed, double(w.m_ball.getNodeVelocity(control).length()));
		out.m_maxComSpeed = std::max(out.m_maxComSpeed, double((w.m_ball.getLinearMomentum() / w.m_ball.getTotalMass()).length()));
		if (follower.getProgress() < progress) out.m_progressMonotone = false;
		progress = follower.getProgress();
		if (out.m_timeToGoal < 0 && follower.goalReached()) out.m_timeToGoal = (i + 1) * double(kSubstep);
	}
	return out;
}
}  // namespace

TEST(PlannerFollower, ControlNodeIsTheNodeNearestTheCentre)
{
	FollowerWorld w;
	w.m_ball.transform(btTransform(btQuaternion::getIdentity(), btVector3(0.3f, -0.2f, 0.5f)));
	const int control = btFemControlNode::find(w.m_ball);
	for (int i = 0; i < w.m_ball.getNumNodes(); ++i)
		EXPECT_LE((w.m_ball.getNodePosition(control) - btVector3(0.3f, -0.2f, 0.5f)).length(),
				  (w.m_ball.getNodePosition(i) - btVector3(0.3f, -0.2f, 0.5f)).length() + 1e-6);
	btFemPathFollower follower(&w.m_ball, {btVector3(0, 0, 0), btVector3(1, 0, 0)}, btScalar(0.05), 2, btScalar(0.5));
	EXPECT_EQ(follower.getControlNode(), control);
}

TEST(PlannerFollower, FreeBallFollowsAnLShapedPathAndStopsAtTheGoal)
{
	FollowerWorld w;
	const btScalar dMax = btScalar(0.05), accel = 2, vMax = btScalar(0.5);
	const int control = btFemControlNode::find(w.m_ball);
	const btVector3 c = w.m_ball.getNodePosition(control);
	const std::vector<btVector3> path = {c, c + btVector3(1, 0, 0), c + btVector3(1, 0.8f, 0)};
	btFemPathFollower follower(&w.m_ball, path, dMax, accel, vMax);
	w.m_world.addAction(&follower);
	const FollowerRun r = run(w, follower, path, 8.0);
	w.m_world.removeAction(&follower);

	std::printf("L path: max distance %.4f m (d_max %.3f), max speed %.4f m/s (v_max %.2f), goal after %.2f s\n", r.m_maxDistance,
				double(dMax), r.m_maxSpeed, double(vMax), r.m_timeToGoal);
	EXPECT_LE(r.m_maxDistance, double(dMax));
	EXPECT_LE(r.m_maxSpeed, 1.05 * double(vMax));
	EXPECT_LE(r.m_maxComSpeed, 1.05 * double(vMax));
	EXPECT_TRUE(r.m_progressMonotone);
	ASSERT_TRUE(follower.goalReached());
	// It went round the corner, not across: the trace passes close to it.
	double nearCorner = 1e9;
	for (const btVector3& x : r.m_trace) nearCorner = std::min(nearCorner, double((x - path[1]).length()));
	EXPECT_LT(nearCorner, double(dMax));
	// A lower bound on the time: 1.8 m at no more than 1.05 v_max.
	EXPECT_GT(r.m_timeToGoal, 1.8 / (1.05 * double(vMax)));
	// Stopped at the goal: at rest, within the tolerance (d_max / 2), and it stays there.
	const btVector3 end = w.m_ball.getNodePosition(control);
	EXPECT_LT((end - path.back()).length(), 0.5 * double(dMax));
	EXPECT_LT(w.m_ball.getNodeVelocity(control).length(), 1e-3);
	EXPECT_LT((w.m_ball.getLinearMomentum() / w.m_ball.getTotalMass()).length(), 1e-3);
	EXPECT_LT((r.m_trace[size_t(r.m_timeToGoal / double(kSubstep))] - end).length(), 0.5 * double(dMax));
}

TEST(PlannerFollower, AwayFromThePathItAcceleratesStraightBack)
{
	FollowerWorld w;
	const int control = btFemControlNode::find(w.m_ball);
	const btVector3 c = w.m_ball.getNodePosition(control);
	// The path runs along x, 0.2 (four times d_max) below the ball.
	const std::vector<btVector3> path = {c + btVector3(0, -0.2f, 0), c + btVector3(2, -0.2f, 0)};
	btFemPathFollower follower(&w.m_ball, path, btScalar(0.05), 2, btScalar(0.5));
	w.m_world.addAction(&follower);
	w.m_world.stepSimulation(kSubstep, 1, kSubstep);
	const btVector3 a = follower.getLastAcceleration();
	EXPECT_NEAR(a.length(), 2.0, 1e-4);
	EXPECT_GT(a.normalized().dot(btVector3(0, -1, 0)), 0.9999);
	// Then it joins the path and runs along it, within d_max once it has arrived.
	FollowerRun r = run(w, follower, path, 1.5);
	const btVector3 v = w.m_ball.getNodeVelocity(control);
	EXPECT_LT(follower.getDistanceToPath(), 0.05);
	EXPECT_GT(v.x(), 0.3);  // moving toward the goal
	EXPECT_LT(std::abs(double(v.y())), 0.1);
	EXPECT_LE(r.m_maxSpeed, 1.05 * 0.5);
	w.m_world.removeAction(&follower);
}

TEST(PlannerFollower, ProgressIsMonotoneOnAPathThatDoublesBack)
{
	// A hairpin: the return leg passes 0.15 from the outgoing one. Nearest-vertex tracking would jump
	// to the return leg; the arc-length window keeps the robot on the outgoing leg until the turn.
	FollowerWorld w;
	const int control = btFemControlNode::find(w.m_ball);
	const btVector3 c = w.m_ball.getNodePosition(control);
	const std::vector<btVector3> path = {c, c + btVector3(1, 0, 0), c + btVector3(1, 0.15f, 0), c + btVector3(0, 0.15f, 0)};
	btFemPathFollower follower(&w.m_ball, path, btScalar(0.05), 2, btScalar(0.5));
	w.m_world.addAction(&follower);
	const FollowerRun r = run(w, follower, path, 10.0);
	w.m_world.removeAction(&follower);
	EXPECT_TRUE(r.m_progressMonotone);
	ASSERT_TRUE(follower.goalReached());
	double farthest = -1e9;
	for (const btVector3& x : r.m_trace) farthest = std::max(farthest, double((x - c).x()));
	EXPECT_GT(farthest, 0.95);  // it reached the hairpin instead of cutting across
	EXPECT_LE(r.m_maxDistance, 0.05);
	EXPECT_LE(r.m_maxSpeed, 1.05 * 0.5);
}

TEST(PlannerFollower, FollowsAPlannedGuidePath)
{
	// The whole pipeline on the paper's parallel plates: plan, then follow the path with the robot
	// alone in the world (contact is issue 3's); it reaches the goal within d_max of the path.
	PlannerScene scene = makeParallelPlates();
	auto planner = scene.makePlanner();
	const btFemGuidePathResult plan = planner.plan(scene.m_goal);
	ASSERT_TRUE(plan.found) << plan.error;

	FollowerWorld w(false);  // only its world is used: the scene's robot is the one body in it
	btFemBody* robot = scene.m_robot;
	w.m_world.addFemBody(robot);
	btFemPathFollower follower(robot, plan.path, btScalar(0.05), 3, btScalar(0.6));
	EXPECT_EQ(follower.getControlNode(), planner.getControlNode());
	w.m_world.addAction(&follower);
	double maxDistance = 0, maxSpeed = 0;
	for (int i = 0; i < 240 * 12 && !follower.goalReached(); ++i)
	{
		w.m_world.stepSimulation(kSubstep, 1, kSubstep);
		const btVector3 x = robot->getNodePosition(follower.getControlNode());
		maxDistance = std::max(maxDistance, pointPolylineDistance(x, plan.path));
		maxSpeed = std::max(maxSpeed, double(robot->getNodeVelocity(follower.getControlNode()).length()));
	}
	w.m_world.removeAction(&follower);
	w.m_world.removeFemBody(robot);
	EXPECT_TRUE(follower.goalReached());
	EXPECT_LE(maxDistance, 0.05);
	EXPECT_LE(maxSpeed, 1.05 * 0.6);
}

TEST(PlannerFollower, BadArgumentsThrow)
{
	FollowerWorld w;
	const std::vector<btVector3> path = {btVector3(0, 0, 0), btVector3(1, 0, 0)};
	EXPECT_THROW(btFemPathFollower(nullptr, path, 1, 1, 1), btFemError);
	EXPECT_THROW(btFemPathFollower(&w.m_ball, {}, 1, 1, 1), btFemError);
	EXPECT_THROW(btFemPathFollower(&w.m_ball, path, 0, 1, 1), btFemError);
	EXPECT_THROW(btFemPathFollower(&w.m_ball, path, 1, -1, 1), btFemError);
	EXPECT_THROW(btFemPathFollower(&w.m_ball, path, 1, 1, NAN), btFemError);
}

namespace
{
/// A straight path from the ball's control point, `length` along +y, followed at (a, v_max) with
/// substeps of h; returns the largest body speed and the largest blocked push seen.
struct PushRun
{
	double m_maxComSpeed = 0, m_maxPush = 0, m_lastForce = 0;
};

PushRun pushAlong(FollowerWorld& w, double length, double accel, double vMax, double h, double seconds, double maxForce = HUGE_VAL)
{
	const int control = btFemControlNode::find(w.m_ball);
	const btVector3 c = w.m_ball.getNodePosition(control);
	btFemPathFollowerSettings settings;
	settings.m_maxForce = maxForce;
	btFemPathFollower follower(&w.m_ball, {c, c + btVector3(0, btScalar(length), 0)}, btScalar(0.05), btScalar(accel), btScalar(vMax), settings);
	w.m_world.addAction(&follower);
	PushRun out;
	for (int i = 0; i < int(seconds / h); ++i)
	{
		w.m_world.stepSimulation(btScalar(h), 1, btScalar(h));
		out.m_maxComSpeed = std::max(out.m_maxComSpeed, double((w.m_ball.getLinearMomentum() / w.m_ball.getTotalMass()).length()));
		out.m_maxPush = std::max(out.m_maxPush, follower.getBlockedPush());
		out.m_lastForce = follower.getLastForce();
	}
	w.m_world.removeAction(&follower);
	return out;
}
}  // namespace

// Issue 32: the speed cap predicts the next speed as if the robot moved freely. In free space that
// is right, and a hard push (40 m/s^2 at 60 Hz, 0.67 m/s a substep against v_max 0.15) must still
// not overshoot: the blocked push never starts.
TEST(PlannerFollower, AHardPushInFreeSpaceKeepsTheSpeedCap)
{
	FollowerWorld w;
	const PushRun r = pushAlong(w, 0.6, 40, 0.15, 1.0 / 60, 3.0);
	EXPECT_LE(r.m_maxComSpeed, 1.05 * 0.15);
	EXPECT_EQ(r.m_maxPush, 0);
}

// Held by contact (a fully fixed block 1000 times stiffer across the path), the robot pushes with
// its whole m a, not the m v_max / h that the predicted speed leaves (the paper's law: the full
// acceleration while the speed is below the cap); limits.max_force still caps it.
TEST(PlannerFollower, ARobotHeldByContactPushesWithItsWholeAcceleration)
{
	const double accel = 40, vMax = 0.15, h = 1.0 / 60;
	for (double maxForce : {HUGE_VAL, 5.0})
	{
		FollowerWorld w;
		btFemBody wall(btFemTetMesh::box(btVector3(0.4f, 0.05f, 0.4f), {4, 1, 4}), btFemMaterial(btScalar(1e8), btScalar(0.3), btScalar(1000)));
		wall.setName("wall");
		wall.transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.2f, 0)));  // 0.05 m above the ball's top
		for (int i = 0; i < wall.getNumNodes(); ++i) wall.fixNode(i);
		w.m_world.addFemBody(&wall);
		const PushRun r = pushAlong(w, 0.6, accel, vMax, h, 2.0, maxForce);
		w.m_world.removeFemBody(&wall);
		const double mass = double(w.m_ball.getTotalMass());
		if (std::isfinite(maxForce))
		{
			EXPECT_LE(r.m_lastForce, maxForce * (1 + 1e-9));
			EXPECT_GT(r.m_lastForce, 0.95 * maxForce);
		}
		else
		{
			EXPECT_GT(r.m_lastForce, 0.95 * mass * accel) << "the cap alone leaves " << mass * vMax / h << " N";
			EXPECT_GT(r.m_lastForce, 2 * mass * vMax / h);
		}
		EXPECT_LE(r.m_maxComSpeed, 1.05 * vMax);
	}
}
