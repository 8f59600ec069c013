// Issue 31: the guide path agrees with the simulator. A region blocks the path exactly when the
// robot, pushing with its real force and squeezed within its limits, could not pass there.
// Every test checks the path against the geometry itself (an exact segment-in-tet test written
// here, not the planner's), and against the physics of the robot's size and softness.
#include <BulletFEM/BulletFEM.h>
#include <BulletFEM/BulletFEMPlanner.h>
#include <btBulletCollisionCommon.h>

#include <gtest/gtest.h>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

namespace
{
const double kRobotRadius = 0.1;

std::unique_ptr<btFemBody> makeRobot(double youngsModulus, const btVector3& at)
{
	// Even resolution: the control node is the centre node.
	auto robot = std::make_unique<btFemBody>(btFemTetMesh::sphere(btScalar(kRobotRadius), 4), btFemMaterial(btScalar(youngsModulus), 0.3f, 1000));
	robot->setName("robot");
	robot->transform(btTransform(btQuaternion::getIdentity(), at));
	return robot;
}

std::unique_ptr<btFemBody> makeBox(const std::string& name, const btVector3& half, const std::array<int, 3>& cells, const btVector3& at, double youngsModulus)
{
	auto box = std::make_unique<btFemBody>(btFemTetMesh::box(half, cells), btFemMaterial(btScalar(youngsModulus), 0.3f, 1000));
	box->setName(name);
	box->transform(btTransform(btQuaternion::getIdentity(), at));
	return box;
}

void fixAll(btFemBody& body)
{
	for (int i = 0; i < body.getNumNodes(); ++i) body.fixNode(i);
}

/// Does the segment a-b meet the closed tet (p0..p3)? Clip the segment against the tet's four
/// half-spaces (outward normals from the corners), independent of the planner's code.
bool segmentMeetsTet(const btVector3& a, const btVector3& b, const std::array<btVector3, 4>& p)
{
	double lo = 0, hi = 1;
	for (int i = 0; i < 4; ++i)
	{
		const btVector3 &u = p[size_t((i + 1) % 4)], &v = p[size_t((i + 2) % 4)], &w = p[size_t((i + 3) % 4)];
		btVector3 n = (v - u).cross(w - u);
		if (n.dot(p[size_t(i)] - u) > 0) n = -n;  // outward: away from the opposite corner
		const double room = -double(n.dot(a - u));     // n.(x - u) <= 0 inside
		const double rate = double(n.dot(b - a));
		if (std::abs(rate) < 1e-30)
		{
			if (room < 0) return false;
			continue;
		}
		const double t = room / rate;
		if (rate > 0) hi = std::min(hi, t);
		else lo = std::max(lo, t);
		if (lo > hi) return false;
	}
	return true;
}

/// True when some segment of the path meets some tet of the body (at its current nodes).
bool pathMeetsBody(const std::vector<btVector3>& path, const btFemBody& body)
{
	for (const btFemTetRestData& tet : body.getSharedSettings().m_tets)
	{
		std::array<btVector3, 4> p;
		for (int k = 0; k < 4; ++k) p[size_t(k)] = body.getNodePosition(tet.m_nodes[size_t(k)]);
		for (size_t i = 1; i < path.size(); ++i)
			if (segmentMeetsTet(path[i - 1], path[i], p)) return true;
	}
	return false;
}

/// Where the path crosses the plane coordinate[axis] = value (first crossing), or false.
bool crossing(const std::vector<btVector3>& path, int axis, double value, btVector3& at)
{
	for (size_t i = 1; i < path.size(); ++i)
	{
		const double a = path[i - 1][axis] - value, b = path[i][axis] - value;
		if ((a <= 0 && b >= 0) || (a >= 0 && b <= 0))
		{
			const double t = a == b ? 0 : a / (a - b);
			at = path[i - 1] + btScalar(t) * (path[i] - path[i - 1]);
			return true;
		}
	}
	return false;
}

/// The default method (issue 31 is about the default). A search that must succeed gets a generous
/// limit (the deterministic PRM stops at its first connection, so it costs nothing when found, and
/// the sanitizer build is several times slower); one that must fail gets 1 s.
btFemGuidePathSettings physicalSettings(double pushAcceleration = 10, double timeLimit = 10)
{
	btFemGuidePathSettings settings;
	settings.m_physical.m_pushAcceleration = pushAcceleration;
	settings.m_timeLimit = timeLimit;
	return settings;
}
}  // namespace

// A fully fixed wall 1e5 times stiffer than the robot, one tet layer thick, that spans the whole
// planning box: nothing can pass, at any thickness.
TEST(PlannerPassage, AFullyFixedStiffWallSpanningTheBoxLeavesNoPathAtAnyThickness)
{
	for (double thickness : {0.01, 0.02, 0.05})
	{
		auto robot = makeRobot(1e5, btVector3(0, -0.4f, 0));
		auto wall = makeBox("wall", btVector3(1.2f, btScalar(thickness / 2), 0.7f), {12, 1, 7}, btVector3(0, 0, 0), 1e10);
		fixAll(*wall);
		btFemGuidePathPlanner planner(robot.get(), {wall.get()}, btVector3(-1, -0.6f, -0.5f), btVector3(1, 0.6f, 0.5f), physicalSettings(10, 1));
		const btFemGuidePathResult plan = planner.plan(btVector3(0, 0.4f, 0));
		EXPECT_FALSE(plan.found) << "thickness " << thickness << ": path of length " << plan.length;
		EXPECT_EQ(plan.status, btFemGuidePathStatus::NoPath) << plan.error;
		if (plan.found) EXPECT_FALSE(pathMeetsBody(plan.path, *wall));
	}
}

// The same walls leaving one side of the box open: the path goes round that side, never through
// the material, and its centre keeps at least the robot's squeezed half-width from the wall's end.
TEST(PlannerPassage, AFullyFixedStiffWallWithOneSideOpenIsPassedRoundItsEnd)
{
	for (double thickness : {0.01, 0.02, 0.05})
	{
		auto robot = makeRobot(1e5, btVector3(0, -0.4f, 0));
		// x from -1.2 to 0.5: the box is open for x in (0.5, 1].
		auto wall = makeBox("wall", btVector3(0.85f, btScalar(thickness / 2), 0.7f), {9, 1, 7}, btVector3(-0.35f, 0, 0), 1e10);
		fixAll(*wall);
		btFemGuidePathPlanner planner(robot.get(), {wall.get()}, btVector3(-1, -0.6f, -0.5f), btVector3(1, 0.6f, 0.5f), physicalSettings());
		const btFemGuidePathResult plan = planner.plan(btVector3(0, 0.4f, 0));
		ASSERT_TRUE(plan.found) << "thickness " << thickness << ": " << plan.error;
		EXPECT_FALSE(pathMeetsBody(plan.path, *wall)) << "thickness " << thickness;
		btVector3 at;
		ASSERT_TRUE(crossing(plan.path, 1, 0, at));
		// The wall is far stiffer than the robot: only the robot's own squeeze lets it come closer
		// than its radius, and that is at most its strain limit (0.2) of its radius.
		EXPECT_GE(at.x(), 0.5 + (1 - 0.2) * planner.getBodyRadius() - 1e-6) << "thickness " << thickness;
	}
}

// Paper Fig. 2: a soft robot squeezes between stiff plates with a gap 10 % narrower than itself.
// The same plates in front of a stiff robot are a wall: it could not squeeze through.
TEST(PlannerPassage, ASoftRobotGetsThePathBetweenStiffPlatesAndAStiffRobotDoesNot)
{
	const double gap = 0.9 * 2 * kRobotRadius;
	for (double robotE : {2e3, 1e7})
	{
		auto robot = makeRobot(robotE, btVector3(0, 0, 0));
		const btScalar half = 0.27f;
		auto left = makeBox("left", btVector3(half, 0.02f, 0.15f), {6, 1, 3}, btVector3(-btScalar(gap / 2) - half, 0.3f, 0), 1e8);
		auto right = makeBox("right", btVector3(half, 0.02f, 0.15f), {6, 1, 3}, btVector3(btScalar(gap / 2) + half, 0.3f, 0), 1e8);
		for (btFemBody* plate : {left.get(), right.get()})
			for (int i = 0; i < plate->getNumNodes(); ++i)
				if (std::abs(plate->getNodePosition(i).x()) > gap / 2 + 2 * half - 1e-4) plate->fixNode(i);
		btFemGuidePathPlanner planner(robot.get(), {left.get(), right.get()}, btVector3(-0.7f, -0.3f, -0.4f), btVector3(0.7f, 0.9f, 0.4f),
									  physicalSettings());
		const btFemGuidePathResult plan = planner.plan(btVector3(0, 0.65f, 0));
		ASSERT_TRUE(plan.found) << "robot E " << robotE << ": " << plan.error;
		EXPECT_FALSE(pathMeetsBody(plan.path, *left));
		EXPECT_FALSE(pathMeetsBody(plan.path, *right));
		btVector3 at;
		ASSERT_TRUE(crossing(plan.path, 1, 0.3, at));
		const bool between = std::abs(at.x()) < gap / 2 && std::abs(at.z()) < 0.15;
		if (robotE < 1e4)
		{
			EXPECT_TRUE(between) << "the soft robot's path crosses the plates' plane at " << at.x() << ", " << at.z();
			EXPECT_LT(plan.length, 0.8);
		}
		else
			EXPECT_FALSE(between) << "the stiff robot cannot squeeze through a gap 10 % narrower than itself";
	}
}

// A 3 kPa robot in front of a 1.5 kPa ring whose hole is 70 % of the robot's width, the ring's rim
// fixed: both give way, and the path goes through the hole. A stiff robot and a stiff ring leave
// the hole closed (the planning box allows no way round).
TEST(PlannerPassage, ASoftRobotPassesASoftRingsHoleNarrowerThanItself)
{
	const double hole = 0.7 * kRobotRadius;
	for (double ringE : {1.5e3, 1e9})
	{
		auto robot = makeRobot(ringE < 1e4 ? 3e3 : 1e7, btVector3(0, 0, -0.3f));
		auto ring = std::make_unique<btFemBody>(btFemTetMesh::ring(btScalar(hole), 0.3f, 0.03f, 32, 6, 2), btFemMaterial(btScalar(ringE), 0.3f, 1000));
		ring->setName("ring");
		for (int i = 0; i < ring->getNumNodes(); ++i)
		{
			const btVector3 x = ring->getNodePosition(i);
			if (std::sqrt(double(x.x() * x.x() + x.y() * x.y())) > 0.3 - 1e-4) ring->fixNode(i);
		}
		btFemGuidePathPlanner planner(robot.get(), {ring.get()}, btVector3(-0.2f, -0.2f, -0.4f), btVector3(0.2f, 0.2f, 0.4f),
									  physicalSettings(10, ringE < 1e4 ? 10 : 1));
		const btFemGuidePathResult plan = planner.plan(btVector3(0, 0, 0.3f));
		if (ringE < 1e4)
		{
			ASSERT_TRUE(plan.found) << plan.error;
			btVector3 at;
			ASSERT_TRUE(crossing(plan.path, 2, 0, at));
			EXPECT_LT(std::sqrt(double(at.x() * at.x() + at.y() * at.y())), hole) << "the path crosses the ring's plane outside its hole";
		}
		else
			EXPECT_FALSE(plan.found) << "a stiff robot through a stiff ring's hole 70 % of its width";
	}
}

// A robot resting on a fully fixed stiff FEM floor (touching it, nothing penetrating) plans along
// it; so does one resting on a rigid plane. The path never enters the floor's material.
TEST(PlannerPassage, ARobotRestingOnAStiffFloorPlans)
{
	auto robot = makeRobot(1e5, btVector3(-0.5f, 0, btScalar(kRobotRadius)));
	auto floor = makeBox("ground", btVector3(1.2f, 1.2f, 0.05f), {12, 12, 1}, btVector3(0, 0, -0.05f), 1e10);
	fixAll(*floor);
	{
		btFemGuidePathPlanner planner(robot.get(), {floor.get()}, btVector3(-1, -1, -0.2f), btVector3(1, 1, 0.6f), physicalSettings());
		EXPECT_TRUE(planner.robotFitsAt(planner.getControlPoint()));
		const btFemGuidePathResult plan = planner.plan(btVector3(0.5f, 0, btScalar(kRobotRadius)));
		ASSERT_TRUE(plan.found) << plan.error;
		EXPECT_FALSE(pathMeetsBody(plan.path, *floor));
		// A goal whose body would sink into the floor is not in contact but in penetration: refused.
		const btFemGuidePathResult sunk = planner.plan(btVector3(0.5f, 0, 0.03f));
		EXPECT_EQ(sunk.status, btFemGuidePathStatus::InvalidGoal) << sunk.error;
	}
	{
		btStaticPlaneShape plane(btVector3(0, 0, 1), 0);
		btCollisionObject ground;
		ground.setCollisionShape(&plane);
		btFemGuidePathPlanner planner(robot.get(), {}, btVector3(-1, -1, -0.2f), btVector3(1, 1, 0.6f), physicalSettings());
		planner.addRigidObstacle(&ground, "plane");
		const btFemGuidePathResult plan = planner.plan(btVector3(0.5f, 0, btScalar(kRobotRadius)));
		ASSERT_TRUE(plan.found) << plan.error;
		for (const btVector3& p : plan.path) EXPECT_GT(p.z(), 0);
	}
}

// The push the planner allows is the follower's m a, capped by the robot's force limit, and
// planner.shrink.max_force overrides it; the squeeze follows from it (Hertz) up to the strain limit.
TEST(PlannerPassage, ThePushForceIsTheFollowersMassTimesAcceleration)
{
	auto robot = makeRobot(1e5, btVector3(0, 0, 0));
	btFemGuidePathSettings settings = physicalSettings(3);
	{
		btFemGuidePathPlanner planner(robot.get(), {}, btVector3(-1, -1, -1), btVector3(1, 1, 1), settings);
		EXPECT_NEAR(planner.getPushForce(), 3 * robot->getTotalMass(), 1e-4 * planner.getPushForce());
		// Hertz: d = sqrt(15 sqrt 2 F / (32 E*)), E* = E / (1 - nu^2), below 0.2 r here.
		const double eStar = 1e5 / (1 - 0.09);
		const double expected = std::sqrt(15 * std::sqrt(2.0) * planner.getPushForce() / (32 * eStar));
		ASSERT_LT(expected, 0.2 * planner.getBodyRadius());
		EXPECT_NEAR(planner.getRobotSqueeze(), expected, 1e-6);
	}
	settings.m_physical.m_pushForceLimit = 1.0;
	{
		btFemGuidePathPlanner planner(robot.get(), {}, btVector3(-1, -1, -1), btVector3(1, 1, 1), settings);
		EXPECT_DOUBLE_EQ(planner.getPushForce(), 1.0);
	}
	settings.m_physical.m_maxForce = 5.0;
	{
		btFemGuidePathPlanner planner(robot.get(), {}, btVector3(-1, -1, -1), btVector3(1, 1, 1), settings);
		EXPECT_DOUBLE_EQ(planner.getPushForce(), 5.0);
	}
	// A very soft robot is squeezed up to its strain limit, no further.
	auto soft = makeRobot(10, btVector3(0, 0, 0));
	btFemGuidePathPlanner planner(soft.get(), {}, btVector3(-1, -1, -1), btVector3(1, 1, 1), physicalSettings());
	EXPECT_NEAR(planner.getRobotSqueeze(), 0.2 * planner.getBodyRadius(), 1e-9);
}
