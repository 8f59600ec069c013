#ifndef FEM_STRESS_SCENARIO_H
#define FEM_STRESS_SCENARIO_H

// One randomized stress case (docs/robustness.md): a Bullet world with FEM bodies (box, sphere or
// a shipped bullet3 mesh; random material, initial deformation, velocity, clamps, volume
// constraint), optionally rigid bodies and a ground plane, all drawn from one seed.
#include <BulletFEM/BulletFEM.h>
#include <btBulletDynamicsCommon.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

/// A constant force a case applies to one node in every substep (its work is tracked).
struct StressNodeForce
{
	btFemBody* m_body;
	int m_node;
	btVector3 m_force;
};

class StressScenario
{
public:
	/// Builds case `seed`. `meshDir` holds the bullet3 meshes (data/meshes/bullet3). `rigidMix`
	/// (femstress --rigid-mix, issue 32): every case has a ground and rigid bodies of every kind
	/// the contact solve handles (boxes, spheres, capsules, cylinders, cones, hulls, compounds, a
	/// stack of two boxes, a kinematic tool sweeping through, a soft body attached to a hinged
	/// rigid body); without it the cases are the ones seeds 1..6000 were measured with.
	/// `modelMix` (femstress --model-mix, issue 35): each FEM body's material model is drawn from
	/// the three (btFemMaterialModel) after everything else of it; without it every body is
	/// corotational and the cases are the ones measured before the models existed.
	/// `toughnessMix` (femstress --toughness-mix, issue 36): half the FEM bodies get a toughness of
	/// 1e-3 to 0.3 times their Young's modulus (drawn after everything else of them), so that
	/// their deformed starts, contacts and loads break them while every invariant is checked.
	StressScenario(uint64_t seed, const std::string& meshDir, bool rigidMix = false, bool modelMix = false, bool toughnessMix = false);
	~StressScenario();

	btFemDynamicsWorld& world() { return *m_world; }
	const std::vector<std::unique_ptr<btFemBody>>& femBodies() const { return m_bodies; }
	const std::vector<btRigidBody*>& rigidBodies() const { return m_rigid; }
	const std::vector<StressNodeForce>& nodeForces() const { return m_forces; }
	double timeStep() const { return m_h; }
	int numSteps() const { return m_steps; }
	/// Relative volume bound checked for bodies with the constraint on.
	double volumeTolerance() const { return m_volumeTolerance; }
	/// One line: what was drawn (kind, meshes, E, nu, h, deformation).
	const std::string& description() const { return m_description; }
	/// Smallest body size (AABB diagonal at rest), the scale of the penetration limit.
	double smallestBodySize() const { return m_smallestSize; }

	/// Applies this substep's constant node forces (the world clears them after each step).
	void applyForces();
	/// Puts the kinematic tools where their velocity takes them at the end of step `step`.
	void moveKinematicBodies(int step);
	/// A kinematic tool does work no force of the case accounts for: energy is not judged.
	bool hasKinematicBodies() const { return !m_kinematic.empty(); }

private:
	struct Rng;
	std::unique_ptr<btFemBody> makeBody(Rng& rng, const std::string& name, double size);
	btRigidBody* addRigid(btCollisionShape* shape, double mass, const btVector3& position, const btQuaternion& rotation = btQuaternion::getIdentity());
	btCollisionShape* randomShape(Rng& rng, double size, std::string& what);
	void addRigidMix(Rng& rng, btScalar y, bool gravity);
	struct KinematicTool
	{
		btRigidBody* m_body;
		btTransform m_start;
		btVector3 m_velocity;
	};
	std::vector<KinematicTool> m_kinematic;
	std::vector<std::unique_ptr<btTypedConstraint>> m_joints;
	void deform(Rng& rng, btFemBody& body, std::string& what);

	std::string m_meshDir;
	bool m_modelMix = false;  ///< draw each body's material model
	bool m_toughnessMix = false; ///< draw each body's toughness
	btDefaultCollisionConfiguration m_configuration;
	btCollisionDispatcher m_dispatcher{&m_configuration};
	btDbvtBroadphase m_broadphase;
	btSequentialImpulseConstraintSolver m_solver;
	std::unique_ptr<btFemDynamicsWorld> m_world;
	std::vector<std::unique_ptr<btFemBody>> m_bodies;
	std::vector<std::unique_ptr<btCollisionShape>> m_shapes;
	std::vector<std::unique_ptr<btDefaultMotionState>> m_motions;
	std::vector<std::unique_ptr<btRigidBody>> m_rigidOwned;
	std::vector<btRigidBody*> m_rigid;  ///< dynamic ones (mass > 0)
	std::vector<StressNodeForce> m_forces;
	double m_h = 1.0 / 60;
	int m_steps = 40;
	double m_volumeTolerance = 0.01;
	double m_smallestSize = 1;
	std::string m_description;
};

#endif
