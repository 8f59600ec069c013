#ifndef BULLETFEM_DEMOS_SCENE_WORLD_H
#define BULLETFEM_DEMOS_SCENE_WORLD_H

#include "SceneDescription.h"

#include <BulletFEM/BulletFEM.h>
#include <btBulletDynamicsCommon.h>

#include <memory>
#include <vector>

/// A scene description turned into a live Bullet world with its FEM bodies.
class SceneWorld
{
public:
	explicit SceneWorld(const SceneDescription& scene);
	~SceneWorld();

	btFemDynamicsWorld& world() { return *m_world; }
	const SceneDescription& scene() const { return m_scene; }
	int getNumBodies() const { return int(m_bodies.size()); }
	btFemBody& body(int i) { return *m_bodies[size_t(i)]; }
	const SceneBody& bodyDescription(int i) const { return m_scene.m_bodies[size_t(i)]; }
	/// The first robot (the only one in a one-robot scene).
	int robotIndex() const { return m_robots.front(); }
	btFemBody& robot() { return *m_bodies[size_t(m_robots.front())]; }
	/// Every robot's body index, in scene order (issue 17).
	const std::vector<int>& robotIndices() const { return m_robots; }
	bool isRobot(int i) const { return m_scene.m_bodies[size_t(i)].m_robot; }
	/// The bodies that are not robots.
	std::vector<btFemBody*> obstacles();
	int getNumRigidBodies() const { return int(m_rigidBodies.size()); }
	btRigidBody& rigidBody(int i) { return *m_rigidBodies[size_t(i)]; }
	const SceneRigidBody& rigidDescription(int i) const { return m_scene.m_rigidBodies[size_t(i)]; }
	/// Puts every kinematic rigid body where its velocity has taken it at time t (s). Call it
	/// before the step that ends at t: Bullet takes a kinematic body's velocity from the change
	/// of its pose over the step.
	void moveKinematicBodies(double t);
	int totalTets() const;
	int totalNodes() const;

	/// Builds the tet mesh of a body description (generator or file relative to the scene).
	static btFemTetMesh buildMesh(const SceneDescription& scene, size_t bodyIndex);

private:
	void addFemBodies();
	void addRigidBodies();
	/// "attach" of the FEM bodies and "hinge" of the rigid bodies (after both are in the world).
	void addAttachmentsAndHinges();
	void removeBodies();

	SceneDescription m_scene;
	std::unique_ptr<btDefaultCollisionConfiguration> m_configuration;
	std::unique_ptr<btCollisionDispatcher> m_dispatcher;
	std::unique_ptr<btDbvtBroadphase> m_broadphase;
	std::unique_ptr<btSequentialImpulseConstraintSolver> m_solver;
	std::unique_ptr<btFemDynamicsWorld> m_world;
	std::vector<std::unique_ptr<btFemBody>> m_bodies;
	std::vector<int> m_robots;
	std::vector<std::unique_ptr<btCollisionShape>> m_rigidShapes;
	std::vector<std::unique_ptr<btRigidBody>> m_rigidBodies;
	std::vector<btTransform> m_rigidStartPoses; ///< placement, for kinematic motion
	std::vector<std::unique_ptr<btTypedConstraint>> m_joints; ///< hinges to the world
};

#endif
