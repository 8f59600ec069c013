// Issue 14, clearance: where the free space allows it, the guide path keeps the robot's
// half-width from rigid and unshrinkable obstacles, so the body fits and not only its centre;
// where it does not, the clearance is halved, then dropped, and the one used is reported.
#include "PlannerTestScenes.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace
{
/// Distance from p to an axis-aligned box (centre c, half extents h); 0 inside (independent of the planner).
double boxDistance(const btVector3& p, const btVector3& c, const btVector3& h)
{
	double s = 0;
	for (int k = 0; k < 3; ++k)
	{
		const double d = std::max(0.0, std::abs(double(p[k] - c[k])) - double(h[k]));
		s += d * d;
	}
	return std::sqrt(s);
}

/// Smallest distance of the path (sampled every 1 mm) to the box.
double pathBoxDistance(const std::vector<btVector3>& path, const btVector3& c, const btVector3& h)
{
	double best = HUGE_VAL;
	for (size_t i = 1; i < path.size(); ++i)
	{
		const int n = std::max(1, int(std::ceil(double((path[i] - path[i - 1]).length()) / 1e-3)));
		for (int k = 0; k <= n; ++k) best = std::min(best, boxDistance(path[i - 1].lerp(path[i], btScalar(k) / btScalar(n)), c, h));
	}
	return best;
}

struct RigidBox
{
	btBoxShape m_shape;
	btCollisionObject m_object;
	btVector3 m_centre, m_half;
	RigidBox(const btVector3& centre, const btVector3& half) : m_shape(half), m_centre(centre), m_half(half)
	{
		m_shape.setMargin(0);
		m_object.setCollisionShape(&m_shape);
		m_object.getWorldTransform().setOrigin(centre);
	}
};

struct ClearanceScene
{
	std::unique_ptr<btFemBody> m_robot;
	btVector3 m_boundsMin{-1, -0.5f, -0.5f}, m_boundsMax{1, 0.5f, 0.5f};
	ClearanceScene()
	{
		m_robot = std::make_unique<btFemBody>(btFemTetMesh::sphere(0.1f, 3), btFemMaterial(1e5f, 0.3f, 1000));
		m_robot->setName("robot");
		m_robot->transform(btTransform(btQuaternion::getIdentity(), btVector3(-0.7f, 0, 0)));
	}
	btFemGuidePathPlanner planner(double clearance = -1, btFemShrinkMethod method = btFemShrinkMethod::Heuristic)  // -1: the robot's bounding radius
	{
		btFemGuidePathSettings s;
		s.m_shrinkMethod = method;  // the heuristic's clearance is the settable one; Physical below
		s.m_clearance = clearance;
		return btFemGuidePathPlanner(m_robot.get(), {}, m_boundsMin, m_boundsMax, s);
	}
};
}  // namespace

// The straight line passes 0.02 m under a rigid box. Without clearance the point path takes it;
// with the default the path keeps the robot's bounding radius from the box.
TEST(PlannerClearance, PathKeepsTheRobotsHalfWidthFromARigidBox)
{
	ClearanceScene scene;
	RigidBox box(btVector3(0, 0.12f, 0), btVector3(0.1f, 0.1f, 0.5f));
	btFemGuidePathPlanner bare = scene.planner(0);
	bare.addRigidObstacle(&box.m_object, "box");
	const btVector3 goal(0.7f, 0, 0);
	const btFemGuidePathResult grazing = bare.plan(goal);
	ASSERT_TRUE(grazing.found) << grazing.error;
	EXPECT_LT(pathBoxDistance(grazing.path, box.m_centre, box.m_half), 0.03);
	EXPECT_EQ(grazing.clearance, 0);

	btFemGuidePathPlanner planner = scene.planner();
	planner.addRigidObstacle(&box.m_object, "box");
	const double radius = planner.getRobotRadius();
	EXPECT_GT(radius, 0.099);  // the sphere's nodes reach 0.1 from the centre, and the control node is near it
	const btFemGuidePathResult result = planner.plan(goal);
	ASSERT_TRUE(result.found) << result.error;
	EXPECT_DOUBLE_EQ(result.clearance, radius);
	EXPECT_GE(pathBoxDistance(result.path, box.m_centre, box.m_half), radius - 1e-5);
	EXPECT_TRUE(planner.isPathFree(result.path));
}

// The physical shrink puts the whole solid in the robot centre's space: its cores hold the robot's
// radius already, and a rigid box, which cannot give, is kept at the robot's radius with no
// clearance set (m_clearance 0), where the heuristic's point path grazes it (above).
TEST(PlannerClearance, PhysicalShrinkKeepsTheRobotsRadiusFromRigidObstacles)
{
	ClearanceScene scene;
	RigidBox box(btVector3(0, 0.12f, 0), btVector3(0.1f, 0.1f, 0.5f));
	btFemGuidePathPlanner planner = scene.planner(0, btFemShrinkMethod::Physical);
	planner.addRigidObstacle(&box.m_object, "box");
	const btFemGuidePathResult result = planner.plan(btVector3(0.7f, 0, 0));
	ASSERT_TRUE(result.found) << result.error;
	// Issue 31: a rigid body gives nothing, so the robot's centre keeps its body's half-width less
	// what the robot itself can be squeezed (its push force and strain limit).
	const double kept = planner.getBodyRadius() - planner.getRobotSqueeze();
	EXPECT_GT(planner.getRobotSqueeze(), 0);
	EXPECT_LE(planner.getRobotSqueeze(), 0.2 * planner.getBodyRadius() + 1e-12);
	EXPECT_NEAR(result.clearance, kept, 1e-12);
	EXPECT_GE(pathBoxDistance(result.path, box.m_centre, box.m_half), kept - 1e-5);
}

// A wall (two rigid boxes filling the bounds' cross-section) with one slot. Slot half-width 0.08:
// the full clearance (about 0.1) does not fit, half of it does. Slot half-width 0.03: neither, the
// path goes through with none. Each reports the clearance it kept.
TEST(PlannerClearance, NarrowPassagesFallBackToLessClearance)
{
	for (double halfSlot : {0.08, 0.03})
	{
		ClearanceScene scene;
		const double y0 = halfSlot + 0.25, hy = 0.25;  // boxes above and below the slot, reaching the bounds
		RigidBox top(btVector3(0, btScalar(y0), 0), btVector3(0.05f, btScalar(hy), 0.5f));
		RigidBox bottom(btVector3(0, btScalar(-y0), 0), btVector3(0.05f, btScalar(hy), 0.5f));
		btFemGuidePathPlanner planner = scene.planner();
		planner.addRigidObstacle(&top.m_object, "top");
		planner.addRigidObstacle(&bottom.m_object, "bottom");
		const double radius = planner.getRobotRadius();
		const btFemGuidePathResult result = planner.plan(btVector3(0.7f, 0, 0));
		ASSERT_TRUE(result.found) << result.error;
		const double expected = halfSlot > 0.5 * radius ? 0.5 * radius : 0.0;
		EXPECT_DOUBLE_EQ(result.clearance, expected) << halfSlot;
		const double kept = std::min(pathBoxDistance(result.path, top.m_centre, top.m_half), pathBoxDistance(result.path, bottom.m_centre, bottom.m_half));
		EXPECT_GE(kept, expected - 1e-5) << halfSlot;
		EXPECT_LE(kept, halfSlot + 1e-5);
	}
}

// A start 0.03 m from a rigid wall (inside its inflated region) is not an invalid start: that
// wall's inflation is lowered to leave the start free, and the plan succeeds.
TEST(PlannerClearance, StartBesideAWallIsStillValid)
{
	ClearanceScene scene;
	const btVector3 start = scene.m_robot->getNodePosition(btFemControlNode::find(*scene.m_robot));
	RigidBox wall(btVector3(start.x(), start.y() + 0.03f + 0.05f, 0), btVector3(0.2f, 0.05f, 0.5f));
	btFemGuidePathPlanner planner = scene.planner();
	planner.addRigidObstacle(&wall.m_object, "wall");
	const btFemGuidePathResult result = planner.plan(btVector3(0.7f, -0.2f, 0));
	ASSERT_TRUE(result.found) << result.error;
	EXPECT_EQ(result.status, btFemGuidePathStatus::Found);
	EXPECT_GT(result.clearance, 0);
}

// The paper's shrunk obstacles keep no clearance: the parallel plates' path is the same with the
// default clearance and without any (Table I stays the paper's method). Also with plates 50 times
// the robot's E, shrunk by a hair: the 0.2 m gap is narrower than the robot, yet the path goes
// through it at the first try, with the full clearance (kept from nothing).
TEST(PlannerClearance, ShrunkSoftObstaclesKeepNoClearance)
{
	for (double stiffness : {0.01, 50.0})
	{
		PlannerScene scene = makeParallelPlates(stiffness);
		btFemGuidePathSettings none = heuristicSettings(), radius = heuristicSettings();
		radius.m_clearance = -1;  // the robot's bounding radius
		const btFemGuidePathPlanner planner = scene.makePlanner(radius);
		const btFemGuidePathResult a = scene.makePlanner(radius).plan(scene.m_goal);
		const btFemGuidePathResult b = scene.makePlanner(none).plan(scene.m_goal);
		ASSERT_TRUE(a.found && b.found) << a.error << b.error;
		EXPECT_GT(planner.getShrunkObstacle(0).getShrink().m_shrink[0], 0) << stiffness;
		EXPECT_DOUBLE_EQ(a.clearance, planner.getRobotRadius()) << stiffness;
		ASSERT_EQ(a.path.size(), b.path.size()) << stiffness;
		for (size_t i = 0; i < a.path.size(); ++i) EXPECT_EQ(a.path[i], b.path[i]) << i;
	}
}
