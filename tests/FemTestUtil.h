#ifndef FEM_TEST_UTIL_H
#define FEM_TEST_UTIL_H

// Shared fixtures of the BulletFEM tests: a complete Bullet world with an FEM extension.
#include <BulletFEM/BulletFEM.h>
#include <btBulletDynamicsCommon.h>

#include <memory>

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

/// The node of a body whose rest position is nearest `p`.
inline int nearestRestNode(const btFemBody& body, const btVector3& p)
{
	int best = 0;
	for (int i = 1; i < body.getNumNodes(); ++i)
		if ((body.getNodeRestPosition(i) - p).length2() < (body.getNodeRestPosition(best) - p).length2()) best = i;
	return best;
}

#endif
