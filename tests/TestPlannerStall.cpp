// btFemPathFollower::isStalled (issue 14): no progress along the path beyond the stall distance
// for the stall time. A ball pinned against a fixed wall stalls, a free one never does, nor one
// that is held or waits on purpose.
#include "PlannerTestScenes.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace
{
const btScalar kSubstep = btScalar(1.0 / 240);
const btScalar kDMax = btScalar(0.05), kAccel = 2, kVMax = btScalar(0.5);

/// A Bullet world with the FEM extension, no gravity, a free ball (radius 0.1) and, optionally, a
/// wall: a box with every node fixed, 0.1 thick, its near face at x = wallFace.
struct StallWorld
{
	btDefaultCollisionConfiguration m_configuration;
	btCollisionDispatcher m_dispatcher{&m_configuration};
	btDbvtBroadphase m_broadphase;
	btSequentialImpulseConstraintSolver m_solver;
	btFemDynamicsWorld m_world{&m_dispatcher, &m_broadphase, &m_solver, &m_configuration};
	btFemBody m_ball{btFemTetMesh::sphere(btScalar(0.1), 3), btFemMaterial(btScalar(1e5), btScalar(0.3), btScalar(1000))};
	btFemBody m_wall{btFemTetMesh::box(btVector3(0.05f, 0.3f, 0.3f), {1, 3, 3}), btFemMaterial(btScalar(1e6), btScalar(0.3), btScalar(1000))};
	bool m_withWall;

	explicit StallWorld(bool withWall, double wallFace = 0.4) : m_withWall(withWall)
	{
		m_world.setGravity(btVector3(0, 0, 0));
		m_ball.setName("ball");
		m_wall.setName("wall");
		m_world.addFemBody(&m_ball);
		if (m_withWall)
		{
			m_wall.transform(btTransform(btQuaternion::getIdentity(), btVector3(btScalar(wallFace + 0.05), 0, 0)));
			for (int i = 0; i < m_wall.getNumNodes(); ++i) m_wall.fixNode(i);
			m_world.addFemBody(&m_wall);
		}
	}
	~StallWorld()
	{
		if (m_withWall) m_world.removeFemBody(&m_wall);
		m_world.removeFemBody(&m_ball);
	}
};

/// Every substep of a run: time, progress, stalled.
struct StallSample
{
	double m_time, m_progress;
	bool m_stalled;
};

std::vector<StallSample> run(StallWorld& w, btFemPathFollower& follower, double seconds)
{
	std::vector<StallSample> out;
	w.m_world.addAction(&follower);
	const int steps = int(std::lround(seconds / double(kSubstep)));
	for (int i = 0; i < steps; ++i)
	{
		w.m_world.stepSimulation(kSubstep, 1, kSubstep);
		out.push_back({(i + 1) * double(kSubstep), follower.getProgress(), follower.isStalled()});
	}
	w.m_world.removeAction(&follower);
	return out;
}

/// Progress at time t (the last sample at or before it; 0 before the first).
double progressAt(const std::vector<StallSample>& samples, double t)
{
	double s = 0;
	for (const StallSample& x : samples)
		if (x.m_time <= t + 1e-9) s = x.m_progress;
	return s;
}

btFemPathFollowerSettings stallSettings(double stallTime)
{
	btFemPathFollowerSettings s;
	s.m_stallTime = stallTime;
	s.m_stallDistance = 0.01;
	return s;
}
}  // namespace

TEST(PlannerStall, PinnedAgainstAFixedWallItStallsAfterTheStallTimeAndNotBefore)
{
	StallWorld w(true, 0.4);
	const btVector3 c = w.m_ball.getNodePosition(btFemControlNode::find(w.m_ball));
	const std::vector<btVector3> path = {c, c + btVector3(1.2f, 0, 0)};  // straight through the wall
	const double stallTime = 1.0, stallDistance = 0.01;
	btFemPathFollower follower(&w.m_ball, path, kDMax, kAccel, kVMax, stallSettings(stallTime));
	const std::vector<StallSample> samples = run(w, follower, 5.0);

	// The wall stops it: the control point ends about one ball radius short of the wall's face.
	const double x = double(w.m_ball.getNodePosition(follower.getControlNode()).x());
	EXPECT_NEAR(x, 0.4 - 0.1, 0.02);
	EXPECT_FALSE(follower.goalReached());

	// Never stalled while it still made more than the stall distance of progress within the last
	// stall time (the definition, checked on the recorded progress).
	for (const StallSample& s : samples)
		if (s.m_progress - progressAt(samples, s.m_time - stallTime) > stallDistance + 1e-12)
			EXPECT_FALSE(s.m_stalled) << "stalled at t = " << s.m_time << " while still moving on";
	// Pinned: from the moment its progress came within the stall distance of where it ends, one
	// stall time later (and one substep for the clock) it is stalled, and stays so.
	const double final = samples.back().m_progress;
	double pinned = -1;
	for (const StallSample& s : samples)
		if (pinned < 0 && s.m_progress >= final - stallDistance) pinned = s.m_time;
	ASSERT_GT(pinned, 0);
	EXPECT_GT(pinned, 0.4);  // it had to travel first (about 0.3 m at up to 0.5 m/s)
	for (const StallSample& s : samples)
	{
		if (s.m_time < stallTime - 1e-9) EXPECT_FALSE(s.m_stalled) << "stalled at t = " << s.m_time << " < the stall time";
		if (s.m_time >= pinned + stallTime + double(kSubstep)) EXPECT_TRUE(s.m_stalled) << "not stalled at t = " << s.m_time;
	}
	EXPECT_TRUE(follower.isStalled());
	EXPECT_GE(follower.getTimeWithoutProgress(), stallTime);
}

TEST(PlannerStall, AFreeBallIsNeverStalledNotEvenRestingAtItsGoal)
{
	StallWorld w(false);
	const btVector3 c = w.m_ball.getNodePosition(btFemControlNode::find(w.m_ball));
	// The L path of TestPlannerFollower: a corner slows it down, the goal stops it (about 4 s),
	// then it rests at the goal for 3 more stall times.
	const std::vector<btVector3> path = {c, c + btVector3(1, 0, 0), c + btVector3(1, 0.8f, 0)};
	btFemPathFollower follower(&w.m_ball, path, kDMax, kAccel, kVMax, stallSettings(1.0));
	const std::vector<StallSample> samples = run(w, follower, 7.0);
	ASSERT_TRUE(follower.goalReached());
	for (const StallSample& s : samples) EXPECT_FALSE(s.m_stalled) << "stalled at t = " << s.m_time;
}

TEST(PlannerStall, AHeldOrWaitingRobotIsNotStalled)
{
	// Held for 3 stall times, then released: never stalled, and it moves on afterwards.
	{
		StallWorld w(false);
		const btVector3 c = w.m_ball.getNodePosition(btFemControlNode::find(w.m_ball));
		btFemPathFollower follower(&w.m_ball, {c, c + btVector3(2, 0, 0)}, kDMax, kAccel, kVMax, stallSettings(0.5));
		follower.setHeld(true);
		for (const StallSample& s : run(w, follower, 1.5)) EXPECT_FALSE(s.m_stalled) << "held, stalled at t = " << s.m_time;
		EXPECT_LT(follower.getProgress(), 0.01);  // it did stay
		follower.setHeld(false);
		for (const StallSample& s : run(w, follower, 1.0)) EXPECT_FALSE(s.m_stalled) << "released, stalled at t = " << s.m_time;
		EXPECT_GT(follower.getProgress(), 0.1);
	}
	// A start delay (a wait at s = 0) of 3 stall times, and a wait on the way: not stalled either.
	{
		StallWorld w(false);
		const btVector3 c = w.m_ball.getNodePosition(btFemControlNode::find(w.m_ball));
		btFemPathFollowerSettings settings = stallSettings(0.5);
		settings.m_waits = {{0.0, 1.5}, {0.3, 4.0}};
		btFemPathFollower follower(&w.m_ball, {c, c + btVector3(1, 0, 0)}, kDMax, kAccel, kVMax, settings);
		const std::vector<StallSample> samples = run(w, follower, 4.5);
		for (const StallSample& s : samples) EXPECT_FALSE(s.m_stalled) << "waiting, stalled at t = " << s.m_time;
		EXPECT_LT(progressAt(samples, 1.4), 0.01);                 // held at the start
		EXPECT_NEAR(progressAt(samples, 3.9), 0.3, 2 * double(kDMax)); // stopped at the second wait
	}
}

TEST(PlannerStall, BadStallSettingsNameTheField)
{
	StallWorld w(false);
	const std::vector<btVector3> path = {btVector3(0, 0, 0), btVector3(1, 0, 0)};
	auto message = [&](const btFemPathFollowerSettings& s) {
		try
		{
			btFemPathFollower follower(&w.m_ball, path, kDMax, kAccel, kVMax, s);
		}
		catch (const btFemError& e)
		{
			return std::string(e.what());
		}
		return std::string();
	};
	for (double bad : {0.0, -1.0, double(NAN)})
	{
		btFemPathFollowerSettings s;
		s.m_stallTime = bad;
		EXPECT_NE(message(s).find("m_stallTime"), std::string::npos) << bad;
	}
	for (double bad : {-0.1, double(NAN), double(INFINITY)})
	{
		btFemPathFollowerSettings s;
		s.m_stallDistance = bad;
		EXPECT_NE(message(s).find("m_stallDistance"), std::string::npos) << bad;
	}
	btFemPathFollowerSettings never;
	never.m_stallTime = HUGE_VAL;  // never stalled: allowed
	EXPECT_EQ(message(never), "");
}
