#include "SceneWorld.h"
#include "SceneRigidShape.h"

#include <cmath>

namespace
{
std::string directoryOf(const std::string& path)
{
	const size_t slash = path.find_last_of('/');
	return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

}  // namespace

btFemTetMesh SceneWorld::buildMesh(const SceneDescription& scene, size_t bodyIndex)
{
	const SceneMesh& m = scene.m_bodies[bodyIndex].m_mesh;
	if (m.m_generator == "box") return btFemTetMesh::box(m.m_halfExtents, m.m_cells);
	if (m.m_generator == "sphere") return btFemTetMesh::sphere(btScalar(m.m_radius), m.m_resolution);
	if (m.m_generator == "ring")
		return btFemTetMesh::ring(btScalar(m.m_innerRadius), btScalar(m.m_outerRadius), btScalar(m.m_halfThickness), m.m_cells[0], m.m_cells[1],
								  m.m_cells[2]);
	const std::string path = (!m.m_file.empty() && m.m_file[0] == '/') ? m.m_file : directoryOf(scene.m_file) + "/" + m.m_file;
	btFemTetMesh mesh = btFemTetMesh::load(path);
	if (m.m_scale != 1) mesh.scale(btVector3(btScalar(m.m_scale), btScalar(m.m_scale), btScalar(m.m_scale)));
	return mesh;
}

SceneWorld::SceneWorld(const SceneDescription& scene) : m_scene(scene)
{
	m_configuration.reset(new btDefaultCollisionConfiguration());
	m_dispatcher.reset(new btCollisionDispatcher(m_configuration.get()));
	m_broadphase.reset(new btDbvtBroadphase());
	m_solver.reset(new btSequentialImpulseConstraintSolver());
	m_world.reset(new btFemDynamicsWorld(m_dispatcher.get(), m_broadphase.get(), m_solver.get(), m_configuration.get()));
	m_world->setGravity(scene.m_gravity);
	try
	{
		addFemBodies();
		addRigidBodies();
		addAttachmentsAndHinges();
	}
	catch (...)
	{
		// No destructor runs for a constructor that throws: the bodies must leave the world before
		// the members that own them are destroyed, or the world's destructor reads freed objects.
		removeBodies();
		throw;
	}
}

void SceneWorld::addFemBodies()
{
	const SceneDescription& scene = m_scene;
	for (size_t i = 0; i < scene.m_bodies.size(); ++i)
	{
		const SceneBody& d = scene.m_bodies[i];
		const std::string where = scene.m_file + ": bodies[" + std::to_string(i) + "] '" + d.m_name + "'";
		std::unique_ptr<btFemBody> body;
		try
		{
			body.reset(new btFemBody(buildMesh(scene, i), d.m_material));
			body->setName(d.m_name);
			body->transform(btTransform(sceneRotation(d.m_rotationDegrees), d.m_position));
		}
		catch (const btFemError& e)
		{
			throw btFemError(where + ": " + e.what());
		}
		for (size_t k = 0; k < d.m_fixed.size(); ++k)
			if (body->fixNodesInAabb(d.m_fixed[k].m_min, d.m_fixed[k].m_max) == 0)
				throw btFemError(where + ": fixed[" + std::to_string(k) + "] contains no node of the placed body");
		if (d.m_robot && body->getNumFixedNodes() == body->getNumNodes()) throw btFemError(where + ": every node of the robot is fixed");
		body->setRestitution(btScalar(d.m_restitution));
		body->setFriction(btScalar(d.m_friction));
		if (d.m_volumeConstraint) body->setVolumeConstraint(true, d.m_volumeRegions, 1e-3);
		body->getSolverSettings().m_cgTolerance = scene.m_cgTolerance;
		body->getSolverSettings().m_maxCgIterations = scene.m_maxCgIterations;
		if (d.m_robot) m_robots.push_back(int(i));
		m_world->addFemBody(body.get());
		m_bodies.push_back(std::move(body));
	}
}

void SceneWorld::addRigidBodies()
{
	for (size_t i = 0; i < m_scene.m_rigidBodies.size(); ++i)
	{
		const SceneRigidBody& d = m_scene.m_rigidBodies[i];
		std::unique_ptr<btCollisionShape> shape = buildRigidShape(m_scene, i);
		btVector3 inertia(0, 0, 0);
		if (d.m_mass > 0) shape->calculateLocalInertia(btScalar(d.m_mass), inertia);
		btRigidBody::btRigidBodyConstructionInfo info(btScalar(d.m_mass), nullptr, shape.get(), inertia);
		info.m_friction = btScalar(d.m_friction);
		info.m_restitution = btScalar(d.m_restitution);
		info.m_startWorldTransform = btTransform(sceneRotation(d.m_rotationDegrees), d.m_position);
		auto body = std::make_unique<btRigidBody>(info);
		if (d.m_kinematic)
		{
			body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
			body->setActivationState(DISABLE_DEACTIVATION);
		}
		m_world->addRigidBody(body.get());
		m_rigidStartPoses.push_back(info.m_startWorldTransform);
		m_rigidShapes.push_back(std::move(shape));
		m_rigidBodies.push_back(std::move(body));
	}
}

void SceneWorld::addAttachmentsAndHinges()
{
	for (size_t i = 0; i < m_scene.m_rigidBodies.size(); ++i)
	{
		const SceneRigidBody& d = m_scene.m_rigidBodies[i];
		if (!d.m_hinged) continue;
		btRigidBody& rb = *m_rigidBodies[i];
		const btTransform inv = rb.getCenterOfMassTransform().inverse();
		const btVector3 axis = inv.getBasis() * d.m_hingeAxis;
		m_joints.push_back(std::make_unique<btHingeConstraint>(rb, inv * d.m_hingePivot, axis));
		m_world->addConstraint(m_joints.back().get(), true);
	}
	for (size_t i = 0; i < m_scene.m_bodies.size(); ++i)
	{
		const SceneBody& d = m_scene.m_bodies[i];
		for (size_t k = 0; k < d.m_attach.size(); ++k)
		{
			const std::string where = m_scene.m_file + ": bodies[" + std::to_string(i) + "] '" + d.m_name + "': attach[" + std::to_string(k) + "]";
			const SceneAttachment& a = d.m_attach[k];
			btRigidBody* target = nullptr;
			for (size_t r = 0; r < m_scene.m_rigidBodies.size(); ++r)
				if (m_scene.m_rigidBodies[r].m_name == a.m_rigidBody) target = m_rigidBodies[r].get();
			if (!target) throw btFemError(where + ": no rigid body is named '" + a.m_rigidBody + "'");
			try
			{
				m_bodies[i]->attachNodesInAabbToRigidBody(a.m_min, a.m_max, target);
			}
			catch (const btFemError& e)
			{
				throw btFemError(where + ": " + e.what());
			}
		}
	}
}

void SceneWorld::moveKinematicBodies(double t)
{
	for (size_t i = 0; i < m_rigidBodies.size(); ++i)
	{
		const SceneRigidBody& d = m_scene.m_rigidBodies[i];
		if (!d.m_kinematic) continue;
		btTransform pose = m_rigidStartPoses[i];
		pose.setOrigin(pose.getOrigin() + btScalar(t) * d.m_velocity);
		m_rigidBodies[i]->setWorldTransform(pose);
	}
}

SceneWorld::~SceneWorld() { removeBodies(); }

void SceneWorld::removeBodies()
{
	for (auto& joint : m_joints) m_world->removeConstraint(joint.get());
	m_joints.clear();
	for (auto& body : m_rigidBodies) m_world->removeRigidBody(body.get());
	for (auto& body : m_bodies) m_world->removeFemBody(body.get());
	m_rigidBodies.clear();
	m_bodies.clear();
}

std::vector<btFemBody*> SceneWorld::obstacles()
{
	std::vector<btFemBody*> out;
	for (size_t i = 0; i < m_bodies.size(); ++i)
		if (!m_scene.m_bodies[i].m_robot) out.push_back(m_bodies[i].get());
	return out;
}

int SceneWorld::totalTets() const
{
	int n = 0;
	for (const auto& b : m_bodies) n += b->getNumTets();
	return n;
}

int SceneWorld::totalNodes() const
{
	int n = 0;
	for (const auto& b : m_bodies) n += b->getNumNodes();
	return n;
}
