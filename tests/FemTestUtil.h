#ifndef FEM_TEST_UTIL_H
#define FEM_TEST_UTIL_H

// Shared fixtures of the BulletFEM tests: a complete Bullet world with an FEM extension.
#include <BulletFEM/BulletFEM.h>
#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <memory>
#include <vector>

struct FemTestWorld
{
	btDefaultCollisionConfiguration m_configuration;
	btCollisionDispatcher m_dispatcher{&m_configuration};
	btDbvtBroadphase m_broadphase;
	btSequentialImpulseConstraintSolver m_solver;
	btFemDynamicsWorld m_world{&m_dispatcher, &m_broadphase, &m_solver, &m_configuration};

	explicit FemTestWorld(const btVector3& gravity = btVector3(0, 0, 0)) { m_world.setGravity(gravity); }
	void step(int substeps, btScalar h) { m_world.stepSimulation(h * substeps, substeps, h); }
};

/// Keeps a rigid body in a world for a scope. Declared after the body, it is destroyed before
/// it, so the world never holds a destroyed rigid body (Bullet's world destructor reads every
/// object it still holds; FEM bodies leave their world by themselves).
class RigidInWorld
{
public:
	RigidInWorld(btDynamicsWorld& world, btRigidBody* body) : m_world(world), m_body(body) { m_world.addRigidBody(m_body); }
	~RigidInWorld() { m_world.removeRigidBody(m_body); }
	RigidInWorld(const RigidInWorld&) = delete;
	RigidInWorld& operator=(const RigidInWorld&) = delete;

private:
	btDynamicsWorld& m_world;
	btRigidBody* m_body;
};

/// Three large rigid motions (rotations of 2.5 rad, 0.999 pi and 0.7 rad about skew axes, and a
/// translation) that the rotation-invariance tests apply to a body's rest shape.
inline std::vector<btTransform> largeRigidMotions()
{
	const btVector3 axes[3] = {btVector3(1, 2, 3).normalized(), btVector3(0, 0, 1), btVector3(-1, 0.2f, 0.1f).normalized()};
	const btScalar angles[3] = {btScalar(2.5), btScalar(M_PI * 0.999), btScalar(0.7)};
	std::vector<btTransform> motions;
	for (int k = 0; k < 3; ++k) motions.emplace_back(btQuaternion(axes[k], angles[k]), btVector3(3, -2, 7));
	return motions;
}

/// The node of a body whose rest position is nearest `p`.
inline int nearestRestNode(const btFemBody& body, const btVector3& p)
{
	int best = 0;
	for (int i = 1; i < body.getNumNodes(); ++i)
		if ((body.getNodeRestPosition(i) - p).length2() < (body.getNodeRestPosition(best) - p).length2()) best = i;
	return best;
}

#endif
