// Ownership behind bulletfem.World and its handles.
//
// A Python World is a shared_ptr<PyWorldCore>, which owns the Bullet objects, every FEM body, rigid
// body and follower added through it. Each handle (Body, RigidBody, Follower) holds that
// shared_ptr, so the world outlives every handle, and a shared entry whose pointer is cleared when
// the object is removed, so a stale handle raises bulletfem.Error instead of touching freed memory.
#ifndef BULLETFEM_PYTHON_PY_WORLD_H
#define BULLETFEM_PYTHON_PY_WORLD_H

#include <BulletFEM/BulletFEM.h>
#include <BulletFEM/btFemPathFollower.h>
#include <btBulletDynamicsCommon.h>

#include <atomic>
#include <memory>
#include <string>
#include <vector>

class SceneWorld;

namespace bulletfem_py
{
/// One FEM body of a world. `m_body` is null once the body was removed.
struct PyBodyEntry
{
	std::unique_ptr<btFemBody> m_owned;  ///< null for the bodies of a scene world (SceneWorld owns them)
	btFemBody* m_body = nullptr;
};

/// A Bullet rigid body and its shape, owned by the world.
struct PyRigidEntry
{
	std::unique_ptr<btCollisionShape> m_ownedShape;
	std::unique_ptr<btRigidBody> m_owned;  ///< null for the rigid bodies of a scene world
	btRigidBody* m_body = nullptr;
	std::string m_name;
	bool m_kinematic = false;                  ///< moved by the application (set_pose, or its drive velocity each step)
	btVector3 m_driveLinear{0, 0, 0};          ///< kinematic: linear velocity World.step moves it at (m/s)
	btVector3 m_driveAngular{0, 0, 0};         ///< kinematic: angular velocity World.step turns it at (rad/s)
};

/// A path follower action, owned by the world. `m_follower` is null once its robot was removed.
struct PyFollowerEntry
{
	std::unique_ptr<btFemPathFollower> m_follower;
	std::shared_ptr<PyBodyEntry> m_robot;
};

class PyWorldCore
{
public:
	PyWorldCore();
	/// A world built from a scene file by femplan's own loader (demos/scene/SceneWorld).
	explicit PyWorldCore(std::unique_ptr<SceneWorld> scene);
	~PyWorldCore();
	PyWorldCore(const PyWorldCore&) = delete;
	PyWorldCore& operator=(const PyWorldCore&) = delete;

	btFemDynamicsWorld& world() { return *m_world; }
	SceneWorld* scene() { return m_scene.get(); }

	std::shared_ptr<PyBodyEntry> addBody(std::unique_ptr<btFemBody> body);
	void removeBody(const std::shared_ptr<PyBodyEntry>& entry);
	std::shared_ptr<PyRigidEntry> addRigid(std::unique_ptr<btCollisionShape> shape, double mass, const btVector3& position, const std::string& name,
										   bool kinematic = false);
	/// A btHingeConstraint joining `body` to the world about `axis` through `pivot` (world coordinates).
	void addHinge(btRigidBody& body, const btVector3& pivot, const btVector3& axis);
	/// Moves every kinematic rigid body with a drive velocity by dt (before a step of dt).
	void driveKinematicBodies(double dt);
	std::shared_ptr<PyFollowerEntry> addFollower(std::unique_ptr<btFemPathFollower> follower, std::shared_ptr<PyBodyEntry> robot);

	const std::vector<std::shared_ptr<PyBodyEntry>>& bodies() const { return m_bodies; }
	const std::vector<std::shared_ptr<PyRigidEntry>>& rigidBodies() const { return m_rigids; }

	/// Marks the world busy (a step or a plan running with the GIL released). Another thread that
	/// then steps, plans or changes the world gets bulletfem.Error instead of a data race.
	void beginBusy(const char* what);
	void endBusy() { m_busy.store(false); }
	void requireIdle(const char* what) const;

	/// Wall time of the last stepSimulation inside step(), without the binding (s).
	double m_lastStepSeconds = 0;

private:
	void createBulletWorld();
	void removeFollowersOf(const PyBodyEntry* robot);

	std::unique_ptr<btDefaultCollisionConfiguration> m_configuration;
	std::unique_ptr<btCollisionDispatcher> m_dispatcher;
	std::unique_ptr<btDbvtBroadphase> m_broadphase;
	std::unique_ptr<btSequentialImpulseConstraintSolver> m_solver;
	std::unique_ptr<btFemDynamicsWorld> m_ownedWorld;
	std::unique_ptr<SceneWorld> m_scene;
	btFemDynamicsWorld* m_world = nullptr;
	std::vector<std::shared_ptr<PyBodyEntry>> m_bodies;
	std::vector<std::shared_ptr<PyRigidEntry>> m_rigids;
	std::vector<std::shared_ptr<PyFollowerEntry>> m_followers;
	std::vector<std::unique_ptr<btTypedConstraint>> m_joints;  ///< hinges added by add_hinge
	std::atomic<bool> m_busy{false};
};

/// RAII: the world is busy while this lives.
class PyBusyScope
{
public:
	PyBusyScope(PyWorldCore& world, const char* what) : m_world(world) { m_world.beginBusy(what); }
	~PyBusyScope() { m_world.endBusy(); }
	PyBusyScope(const PyBusyScope&) = delete;
	PyBusyScope& operator=(const PyBusyScope&) = delete;

private:
	PyWorldCore& m_world;
};

/// bulletfem.Body: a handle on one FEM body of a world.
struct PyBody
{
	std::shared_ptr<PyWorldCore> m_world;
	std::shared_ptr<PyBodyEntry> m_entry;
	/// The body, or bulletfem.Error if it was removed or its world is busy in another thread.
	btFemBody& get(const char* what) const;
	btFemBody& getWhileBusy(const char* what) const;  ///< for the planner, which marks the world busy itself
};

/// bulletfem.RigidBody: a handle on a Bullet rigid body (static plane, box, sphere) of a world.
struct PyRigid
{
	std::shared_ptr<PyWorldCore> m_world;
	std::shared_ptr<PyRigidEntry> m_entry;
	btRigidBody& get(const char* what) const;
};

/// bulletfem.Follower: a handle on a path follower of a world.
struct PyFollower
{
	std::shared_ptr<PyWorldCore> m_world;
	std::shared_ptr<PyFollowerEntry> m_entry;
	btFemPathFollower& get(const char* what) const;
};

}  // namespace bulletfem_py

#endif
