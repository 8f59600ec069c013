#include "PyWorld.h"

#include "scene/SceneWorld.h"

#include <algorithm>

namespace bulletfem_py
{
PyWorldCore::PyWorldCore() { createBulletWorld(); }

PyWorldCore::PyWorldCore(std::unique_ptr<SceneWorld> scene) : m_scene(std::move(scene))
{
	m_world = &m_scene->world();
	for (int i = 0; i < m_scene->getNumBodies(); ++i)
	{
		auto entry = std::make_shared<PyBodyEntry>();
		entry->m_body = &m_scene->body(i);
		m_bodies.push_back(entry);
	}
	for (int i = 0; i < m_scene->getNumRigidBodies(); ++i)
	{
		auto entry = std::make_shared<PyRigidEntry>();
		entry->m_body = &m_scene->rigidBody(i);
		entry->m_name = m_scene->rigidDescription(i).m_name;
		m_rigids.push_back(entry);
	}
}

void PyWorldCore::createBulletWorld()
{
	m_configuration.reset(new btDefaultCollisionConfiguration());
	m_dispatcher.reset(new btCollisionDispatcher(m_configuration.get()));
	m_broadphase.reset(new btDbvtBroadphase());
	m_solver.reset(new btSequentialImpulseConstraintSolver());
	m_ownedWorld.reset(new btFemDynamicsWorld(m_dispatcher.get(), m_broadphase.get(), m_solver.get(), m_configuration.get()));
	m_world = m_ownedWorld.get();
}

PyWorldCore::~PyWorldCore()
{
	// Actions first (they point at bodies), then the bodies, then the world: the reverse of adding.
	for (auto& follower : m_followers)
		if (follower->m_follower) m_world->removeAction(follower->m_follower.get());
	m_followers.clear();
	for (auto& joint : m_joints) m_world->removeConstraint(joint.get());
	m_joints.clear();
	for (auto& entry : m_bodies)
	{
		if (entry->m_owned && entry->m_body) m_world->removeFemBody(entry->m_body);
		entry->m_owned.reset();
		entry->m_body = nullptr;
	}
	for (auto& entry : m_rigids)
	{
		if (entry->m_owned) m_world->removeRigidBody(entry->m_owned.get());
		entry->m_owned.reset();
		entry->m_body = nullptr;
	}
	m_scene.reset();  // removes its own bodies from its own world
}

std::shared_ptr<PyBodyEntry> PyWorldCore::addBody(std::unique_ptr<btFemBody> body)
{
	auto entry = std::make_shared<PyBodyEntry>();
	m_world->addFemBody(body.get());
	entry->m_body = body.get();
	entry->m_owned = std::move(body);
	m_bodies.push_back(entry);
	return entry;
}

void PyWorldCore::removeFollowersOf(const PyBodyEntry* robot)
{
	for (auto& follower : m_followers)
		if (follower->m_robot.get() == robot && follower->m_follower)
		{
			m_world->removeAction(follower->m_follower.get());
			follower->m_follower.reset();
		}
	m_followers.erase(std::remove_if(m_followers.begin(), m_followers.end(), [](const auto& f) { return !f->m_follower; }), m_followers.end());
}

void PyWorldCore::removeBody(const std::shared_ptr<PyBodyEntry>& entry)
{
	const auto it = std::find(m_bodies.begin(), m_bodies.end(), entry);
	if (it == m_bodies.end() || !entry->m_body) throw btFemError("World.remove_body: the body is not in this world");
	if (!entry->m_owned)
		throw btFemError("World.remove_body: '" + entry->m_body->getName() + "' belongs to the scene this world was loaded from and cannot be removed");
	// A follower driving this body would keep a dangling robot pointer: it goes with the body.
	removeFollowersOf(entry.get());
	m_world->removeFemBody(entry->m_body);
	entry->m_owned.reset();
	entry->m_body = nullptr;
	m_bodies.erase(it);
}

std::shared_ptr<PyRigidEntry> PyWorldCore::addRigid(std::unique_ptr<btCollisionShape> shape, double mass, const btVector3& position, const std::string& name,
													 bool kinematic)
{
	btVector3 inertia(0, 0, 0);
	if (mass > 0) shape->calculateLocalInertia(btScalar(mass), inertia);
	btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), nullptr, shape.get(), inertia);
	info.m_startWorldTransform = btTransform(btQuaternion::getIdentity(), position);
	auto entry = std::make_shared<PyRigidEntry>();
	entry->m_owned.reset(new btRigidBody(info));
	entry->m_ownedShape = std::move(shape);
	entry->m_body = entry->m_owned.get();
	entry->m_name = name;
	entry->m_kinematic = kinematic;
	if (kinematic)
	{
		entry->m_body->setCollisionFlags(entry->m_body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
		entry->m_body->setActivationState(DISABLE_DEACTIVATION);
	}
	m_world->addRigidBody(entry->m_body);
	m_rigids.push_back(entry);
	return entry;
}

void PyWorldCore::addHinge(btRigidBody& body, const btVector3& pivot, const btVector3& axis)
{
	const btTransform inv = body.getCenterOfMassTransform().inverse();
	m_joints.push_back(std::make_unique<btHingeConstraint>(body, inv * pivot, inv.getBasis() * axis.normalized()));
	m_world->addConstraint(m_joints.back().get(), true);
}

void PyWorldCore::driveKinematicBodies(double dt)
{
	// Bullet moves a kinematic body only by its pose: the world then sweeps it from where the
	// last step left it to this pose through the step's substeps.
	for (const auto& entry : m_rigids)
	{
		if (!entry->m_kinematic || !entry->m_body || (entry->m_driveLinear.isZero() && entry->m_driveAngular.isZero())) continue;
		btTransform T = entry->m_body->getWorldTransform();
		T.setOrigin(T.getOrigin() + btScalar(dt) * entry->m_driveLinear);
		const btScalar angle = entry->m_driveAngular.length() * btScalar(dt);
		if (angle > 0) T.setRotation(btQuaternion(entry->m_driveAngular.normalized(), angle) * T.getRotation());
		entry->m_body->setWorldTransform(T);
	}
}

std::shared_ptr<PyFollowerEntry> PyWorldCore::addFollower(std::unique_ptr<btFemPathFollower> follower, std::shared_ptr<PyBodyEntry> robot)
{
	auto entry = std::make_shared<PyFollowerEntry>();
	m_world->addAction(follower.get());
	entry->m_follower = std::move(follower);
	entry->m_robot = std::move(robot);
	m_followers.push_back(entry);
	return entry;
}

void PyWorldCore::beginBusy(const char* what)
{
	bool expected = false;
	if (!m_busy.compare_exchange_strong(expected, true))
		throw btFemError(std::string(what) + ": the world is busy in another thread (a step or a plan is running)");
}

void PyWorldCore::requireIdle(const char* what) const
{
	if (m_busy.load()) throw btFemError(std::string(what) + ": the world is busy in another thread (a step or a plan is running)");
}

btFemBody& PyBody::getWhileBusy(const char* what) const
{
	if (!m_entry->m_body) throw btFemError(std::string(what) + ": the body was removed from its world");
	return *m_entry->m_body;
}

btFemBody& PyBody::get(const char* what) const
{
	m_world->requireIdle(what);
	return getWhileBusy(what);
}

btRigidBody& PyRigid::get(const char* what) const
{
	m_world->requireIdle(what);
	if (!m_entry->m_body) throw btFemError(std::string(what) + ": the rigid body is gone with its world");
	return *m_entry->m_body;
}

btFemPathFollower& PyFollower::get(const char* what) const
{
	m_world->requireIdle(what);
	if (!m_entry->m_follower) throw btFemError(std::string(what) + ": the follower was removed with its robot");
	return *m_entry->m_follower;
}

}  // namespace bulletfem_py
