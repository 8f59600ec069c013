// Rigid Bullet objects as guide-path obstacles (issue 13): solid, never shrunk, named in errors.
#include <BulletFEM/BulletFEM.h>
#include <BulletFEM/BulletFEMPlanner.h>
#include <btBulletDynamicsCommon.h>

#include <gtest/gtest.h>
#include <cmath>
#include <memory>

namespace
{
struct RigidScene
{
	std::unique_ptr<btFemBody> m_robot;
	btVector3 m_boundsMin{-1, -1, -1}, m_boundsMax{1, 1, 1};

	RigidScene()
	{
		m_robot = std::make_unique<btFemBody>(btFemTetMesh::sphere(0.05f, 3), btFemMaterial(1e4f, 0.3f, 1000));
		m_robot->setName("robot");
		m_robot->transform(btTransform(btQuaternion::getIdentity(), btVector3(-0.6f, 0, 0)));
	}
	btFemGuidePathPlanner planner() { return btFemGuidePathPlanner(m_robot.get(), {}, m_boundsMin, m_boundsMax); }
};

/// Inside the box of half extents h at the origin, grown by `margin` (independent of the planner).
bool inBox(const btVector3& p, const btVector3& h, double margin)
{
	return std::abs(p.x()) < h.x() + margin && std::abs(p.y()) < h.y() + margin && std::abs(p.z()) < h.z() + margin;
}
}  // namespace

TEST(PlannerRigid, PathGoesAroundARigidWallWithoutShrinkingIt)
{
	RigidScene scene;
	// A wall across the straight line from the robot (x = -0.6) to the goal (x = +0.6), thin in x.
	const btVector3 half(0.01f, 0.5f, 0.5f);
	btBoxShape shape(half);
	shape.setMargin(0);
	btCollisionObject wall;
	wall.setCollisionShape(&shape);
	btFemGuidePathPlanner planner = scene.planner();
	planner.addRigidObstacle(&wall, "wall");
	const btFemGuidePathResult result = planner.plan(btVector3(0.6f, 0, 0));
	ASSERT_TRUE(result.found) << result.error;
	EXPECT_TRUE(planner.isPathFree(result.path));
	// No point of the path is inside the wall: it is solid however soft the robot is.
	for (size_t i = 1; i < result.path.size(); ++i)
		for (int k = 0; k <= 200; ++k)
		{
			const btVector3 p = result.path[i - 1].lerp(result.path[i], btScalar(k) / 200);
			ASSERT_FALSE(inBox(p, half, 0)) << "segment " << i << " passes through the wall at (" << p.x() << ", " << p.y() << ", " << p.z() << ")";
		}
	EXPECT_GT(result.length, 1.2 + 0.5);  // around the wall's edge, not through it
	EXPECT_FALSE(planner.isSegmentFree(btVector3(-0.5f, 0.1f, 0.1f), btVector3(0.5f, 0.1f, 0.1f)));
	EXPECT_TRUE(planner.isSegmentFree(btVector3(-0.5f, 0.6f, 0), btVector3(0.5f, 0.6f, 0)));
}

TEST(PlannerRigid, StartInsideARigidSphereIsNamed)
{
	RigidScene scene;
	btSphereShape shape(0.2f);
	btCollisionObject ball;
	ball.setCollisionShape(&shape);
	ball.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(-0.55f, 0, 0)));
	btFemGuidePathPlanner planner = scene.planner();
	planner.addRigidObstacle(&ball, "ball");
	const btFemGuidePathResult result = planner.plan(btVector3(0.6f, 0, 0));
	EXPECT_FALSE(result.found);
	EXPECT_EQ(result.status, btFemGuidePathStatus::InvalidStart);
	EXPECT_NE(result.error.find("'ball'"), std::string::npos) << result.error;
}

TEST(PlannerRigid, GoalBelowAGroundPlaneIsNamed)
{
	RigidScene scene;
	btStaticPlaneShape shape(btVector3(0, 1, 0), -0.2f);  // y = -0.2; its solid is below
	btCollisionObject ground;
	ground.setCollisionShape(&shape);
	btFemGuidePathPlanner planner = scene.planner();
	planner.addRigidObstacle(&ground, "ground");
	const btFemGuidePathResult below = planner.plan(btVector3(0.6f, -0.5f, 0));
	EXPECT_EQ(below.status, btFemGuidePathStatus::InvalidGoal);
	EXPECT_NE(below.error.find("'ground'"), std::string::npos) << below.error;
	const btFemGuidePathResult above = planner.plan(btVector3(0.6f, -0.1f, 0));
	ASSERT_TRUE(above.found) << above.error;
	for (const btVector3& p : above.path) EXPECT_GT(p.y(), -0.2f);
}

TEST(PlannerRigid, AShapeWithoutAnInsideIsRefused)
{
	RigidScene scene;
	btTriangleMesh triangles;
	triangles.addTriangle(btVector3(0, 0, 0), btVector3(1, 0, 0), btVector3(0, 1, 0));
	btBvhTriangleMeshShape shape(&triangles, true);
	btCollisionObject sheet;
	sheet.setCollisionShape(&shape);
	btFemGuidePathPlanner planner = scene.planner();
	try
	{
		planner.addRigidObstacle(&sheet, "sheet");
		FAIL() << "a concave triangle mesh was accepted as a solid";
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find("'sheet'"), std::string::npos) << e.what();
	}
}
