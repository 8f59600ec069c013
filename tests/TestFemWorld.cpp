// btFemDynamicsWorld as a drop-in btDiscreteDynamicsWorld: rigid bodies, substeps, tick
// callbacks, broadphase, debug drawing and misuse errors.
#include "FemTestUtil.h"

#include <gtest/gtest.h>
#include <cmath>

namespace
{
struct TickLog
{
	int m_pre = 0, m_post = 0;
	double m_femYAtPost = 0;
	btFemBody* m_body = nullptr;
};

void preTick(btDynamicsWorld* world, btScalar) { static_cast<TickLog*>(world->getWorldUserInfo())->m_pre++; }
void postTick(btDynamicsWorld* world, btScalar)
{
	TickLog* log = static_cast<TickLog*>(world->getWorldUserInfo());
	log->m_post++;
	log->m_femYAtPost = log->m_body->getCenterOfMass().y();
}

class CountingDrawer : public btIDebugDraw
{
public:
	int m_lines = 0, m_mode = DBG_DrawWireframe;
	void drawLine(const btVector3&, const btVector3&, const btVector3&) override { ++m_lines; }
	void drawContactPoint(const btVector3&, const btVector3&, btScalar, int, const btVector3&) override {}
	void reportErrorWarning(const char*) override {}
	void draw3dText(const btVector3&, const char*) override {}
	void setDebugMode(int mode) override { m_mode = mode; }
	int getDebugMode() const override { return m_mode; }
};

/// Drops a rigid sphere from y = 10 for 1 s in the given world and returns its height.
template <class World>
double dropRigidSphere(World& world)
{
	btSphereShape shape(0.5f);
	btVector3 inertia;
	shape.calculateLocalInertia(1, inertia);
	btDefaultMotionState motion(btTransform(btQuaternion::getIdentity(), btVector3(0, 10, 0)));
	btRigidBody sphere(btRigidBody::btRigidBodyConstructionInfo(1, &motion, &shape, inertia));
	world.addRigidBody(&sphere);
	for (int i = 0; i < 60; ++i) world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
	const double y = sphere.getCenterOfMassPosition().y();
	world.removeRigidBody(&sphere);
	return y;
}
}  // namespace

TEST(FemWorld, RigidBodiesBehaveAsInADiscreteWorld)
{
	btDefaultCollisionConfiguration configuration;
	btCollisionDispatcher dispatcher(&configuration);
	btDbvtBroadphase broadphase;
	btSequentialImpulseConstraintSolver solver;
	btDiscreteDynamicsWorld plain(&dispatcher, &broadphase, &solver, &configuration);
	plain.setGravity(btVector3(0, -10, 0));
	const double reference = dropRigidSphere(plain);

	FemTestWorld fem(btVector3(0, -10, 0));
	btFemBody body(btFemTetMesh::box(btVector3(0.2f, 0.2f, 0.2f), 2), btFemMaterial());
	body.transform(btTransform(btQuaternion::getIdentity(), btVector3(5, 0, 0)));  // far from the sphere
	fem.m_world.addFemBody(&body);
	EXPECT_DOUBLE_EQ(dropRigidSphere(fem.m_world), reference);
	EXPECT_NEAR(reference, 10 - 0.5 * 10 * 1.0, 0.2);
}

TEST(FemWorld, GravityAndSubstepsReachFemBodies)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	btFemBody body(btFemTetMesh::sphere(0.1f, 3), btFemMaterial(1e5f, 0.3f, 1000));
	world.m_world.addFemBody(&body);
	const double y0 = body.getCenterOfMass().y();
	// One call, 4 substeps of 1/240 s.
	EXPECT_EQ(world.m_world.stepSimulation(btScalar(1.0 / 60), 4, btScalar(1.0 / 240)), 4);
	EXPECT_EQ(world.m_world.getNumSubsteps(), 4);
	const double h = 1.0 / 240, expected = 9.81 * h * h * (1 + 2 + 3 + 4);  // sum of h * v_k
	EXPECT_NEAR(y0 - body.getCenterOfMass().y(), expected, 1e-6);
}

TEST(FemWorld, TickCallbacksSeeTheFinishedSubstep)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 2), btFemMaterial());
	world.m_world.addFemBody(&body);
	TickLog log;
	log.m_body = &body;
	world.m_world.setInternalTickCallback(preTick, &log, true);
	world.m_world.setInternalTickCallback(postTick, &log, false);
	world.m_world.stepSimulation(btScalar(3.0 / 60), 3, btScalar(1.0 / 60));
	EXPECT_EQ(log.m_pre, 3);
	EXPECT_EQ(log.m_post, 3);
	EXPECT_FLOAT_EQ(float(log.m_femYAtPost), float(body.getCenterOfMass().y()));
	EXPECT_LT(log.m_femYAtPost, 0);
}

TEST(FemWorld, PersistentForcesLastOneStepSimulationLikeRigidForces)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial(1e5f, 0.3f, 1000));
	world.m_world.addFemBody(&body);
	const double mass = body.getTotalMass();
	for (int i = 0; i < body.getNumNodes(); ++i) body.addNodeForce(i, btVector3(btScalar(body.getNodeMass(i)), 0, 0));  // 1 m/s^2
	world.m_world.stepSimulation(btScalar(2.0 / 60), 2, btScalar(1.0 / 60));
	EXPECT_NEAR(body.getLinearMomentum().x() / mass, 2.0 / 60, 1e-6);  // both substeps
	world.m_world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
	EXPECT_NEAR(body.getLinearMomentum().x() / mass, 2.0 / 60, 1e-6);  // cleared afterwards
	body.addAccelerationForSubstep(btVector3(0, 3, 0));
	world.m_world.stepSimulation(btScalar(2.0 / 60), 2, btScalar(1.0 / 60));
	EXPECT_NEAR(body.getLinearMomentum().y() / mass, 3.0 / 60, 1e-6);  // one substep only
}

TEST(FemWorld, BroadphaseAabbFollowsTheBody)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 2), btFemMaterial());
	world.m_world.addFemBody(&body);
	for (int i = 0; i < 30; ++i) world.step(1, btScalar(1.0 / 60));
	btVector3 proxyMin = body.getBroadphaseHandle()->m_aabbMin, proxyMax = body.getBroadphaseHandle()->m_aabbMax;
	btVector3 lo, hi;
	body.getAabb(lo, hi);
	EXPECT_LE(proxyMin.y(), lo.y());
	EXPECT_GE(proxyMax.y(), hi.y());
	EXPECT_LT(proxyMax.y(), 0.1f - 1.0f);  // it has fallen ~1.2 m and the proxy moved with it
}

TEST(FemWorld, DebugDrawShowsFemSurfaces)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 2), btFemMaterial());
	world.m_world.addFemBody(&body);
	CountingDrawer drawer;
	world.m_world.setDebugDrawer(&drawer);
	world.m_world.debugDrawWorld();
	EXPECT_GE(drawer.m_lines, 3 * int(body.getMesh().getBoundaryTriangles().size()));
	world.m_world.setDebugDrawer(nullptr);
}

TEST(FemWorld, MisuseIsReported)
{
	FemTestWorld world, other;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	btFemBody stranger(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	body.setName("probe");
	world.m_world.addFemBody(&body);
	EXPECT_THROW(world.m_world.addFemBody(&body), btFemError);
	EXPECT_THROW(other.m_world.addFemBody(&body), btFemError);
	EXPECT_THROW(world.m_world.removeFemBody(&stranger), btFemError);
	EXPECT_THROW(world.m_world.addFemBody(nullptr), btFemError);
	EXPECT_THROW(body.getNodePosition(body.getNumNodes()), btFemError);
	EXPECT_THROW(body.fixNode(-1), btFemError);
	EXPECT_THROW(body.addNodeForce(0, btVector3(std::nanf(""), 0, 0)), btFemError);
	EXPECT_THROW(body.solveStatic(btVector3(0, -10, 0)), btFemError);  // nothing fixed
	try
	{
		body.setNodePosition(99, btVector3(0, 0, 0));
		FAIL();
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find("'probe'"), std::string::npos) << e.what();
		EXPECT_NE(std::string(e.what()).find("node index 99"), std::string::npos) << e.what();
	}
	world.m_world.removeFemBody(&body);
	EXPECT_EQ(world.m_world.getNumFemBodies(), 0);
	EXPECT_NO_THROW(other.m_world.addFemBody(&body));  // free again after removal
	other.m_world.removeFemBody(&body);
}

TEST(FemWorld, RemoveCollisionObjectAlsoForgetsTheFemBody)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	world.m_world.addFemBody(&body);
	EXPECT_EQ(world.m_world.getNumCollisionObjects(), 1);
	world.m_world.removeCollisionObject(&body);
	EXPECT_EQ(world.m_world.getNumFemBodies(), 0);
	EXPECT_EQ(world.m_world.getNumCollisionObjects(), 0);
	EXPECT_EQ(btFemBody::upcast(static_cast<btCollisionObject*>(&body)), &body);
}

TEST(FemWorld, BodyDestroyedBeforeItsWorldLeavesIt)
{
	// The usual C++ order: a world declared first outlives the bodies declared after it. The
	// world's destructor must not touch them (ASan: heap-use-after-free before the fix).
	FemTestWorld world(btVector3(0, -9.81f, 0));
	{
		auto body = std::make_unique<btFemBody>(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 2), btFemMaterial());
		world.m_world.addFemBody(body.get());
		EXPECT_EQ(body->getFemWorld(), &world.m_world);
		world.step(2, btScalar(1.0 / 60));
	}
	EXPECT_EQ(world.m_world.getNumFemBodies(), 0);
	EXPECT_EQ(world.m_world.getNumCollisionObjects(), 0);
	world.step(2, btScalar(1.0 / 60));  // steps an empty world

	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	world.m_world.addFemBody(&body);
	world.m_world.removeFemBody(&body);
	EXPECT_EQ(body.getFemWorld(), nullptr);
}
