#ifndef BT_FEM_DYNAMICS_WORLD_H
#define BT_FEM_DYNAMICS_WORLD_H

#include "btFemBody.h"
#include "btFemContactSettings.h"
#include "btFemFault.h"
#include "btFemFracture.h"

#include <BulletDynamics/Dynamics/btDiscreteDynamicsWorld.h>
#include <functional>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

struct btFemBodyContactCache;
class btFemGroupFactorization;
struct btFemStepContext;

/// A btDiscreteDynamicsWorld that also steps btFemBody objects. Drop-in: same constructor,
/// same stepSimulation. Each fixed substep runs, in order:
///   1. Bullet's rigid-body pipeline (pre-tick callback, collision, constraints, integration),
///   2. actions (btActionInterface::updateAction, e.g. the path follower setting FEM forces),
///   3. the FEM step: every FEM body's implicit corotational step under the world's gravity, with
///      contact inside it: bodies that may touch (each other or rigid objects) are solved together
///      with barrier contact terms, so nothing penetrates (docs/contact.md, getContactSettings),
///      then the volume constraints and the user stage if one is installed (setFemContactStage),
///   4. activation state and the internal tick callback, which therefore sees the finished substep.
///
/// Faults (docs/robustness.md): every substep checks each FEM body's external forces before its
/// solve and its state after the solve and after contact. A non-finite value restores that body to
/// its state before the substep, records a btFemFault (body, node, substep, what) and then either
/// throws or isolates the body, as getFaultPolicy() says. No NaN reaches another body.
class btFemDynamicsWorld : public btDiscreteDynamicsWorld
{
public:
	/// A hook run after the FEM solve (contact included) of every substep.
	using FemStage = std::function<void(btFemDynamicsWorld& world, btScalar timeStep)>;

	btFemDynamicsWorld(btDispatcher* dispatcher, btBroadphaseInterface* pairCache, btConstraintSolver* constraintSolver,
					   btCollisionConfiguration* collisionConfiguration);
	~btFemDynamicsWorld() override;

	/// Adds a body (not owned). Throws btFemError if it is already in this or another world.
	void addFemBody(btFemBody* body, int collisionFilterGroup = btBroadphaseProxy::DefaultFilter,
					int collisionFilterMask = btBroadphaseProxy::AllFilter);
	/// Removes a body. Throws btFemError if it is not in this world.
	void removeFemBody(btFemBody* body);
	const std::vector<btFemBody*>& getFemBodies() const { return m_femBodies; }
	int getNumFemBodies() const { return int(m_femBodies.size()); }

	/// Installs a user stage run after the FEM solve (contact included) in every substep (empty:
	/// none). Nodes it moves are held by the volume projection. To replace the built-in contact,
	/// also set getContactSettings().m_enabled = false.
	void setFemContactStage(FemStage stage) { m_contactStage = std::move(stage); }

	/// Contact settings (FEM-FEM and FEM-rigid, on by default), read every substep.
	btFemContactSettings& getContactSettings() { return m_contactSettings; }
	const btFemContactSettings& getContactSettings() const { return m_contactSettings; }
	/// Contacts, Newton iterations and time of the last substep's contact solve.
	const btFemContactStats& getContactStats() const { return m_contactStats; }
	/// Wall time of the last substep's FEM step (all bodies, contact included, seconds).
	double getLastFemSolveSeconds() const { return m_lastFemSolveSeconds; }
	/// The contact stats' stage seconds and counts summed over every substep since the last
	/// resetProfile() (or the world's creation): where a run's time went (femplan run --profile).
	const btFemContactStats& getProfile() const { return m_contactStatsSum; }
	/// The FEM steps' wall time over the same substeps (getLastFemSolveSeconds summed).
	double getProfileFemSeconds() const { return m_femSolveSecondsSum; }
	/// The number of substeps getProfile() sums.
	long getProfileSubsteps() const { return m_profileSubsteps; }
	void resetProfile()
	{
		m_contactStatsSum = btFemContactStats();
		m_femSolveSecondsSum = 0;
		m_profileSubsteps = 0;
	}

	/// Bullet's stepSimulation after checking its arguments: throws btFemError unless timeStep is
	/// finite and > 0 and, when maxSubSteps > 0, fixedTimeStep is finite and > 0 (Bullet itself
	/// would turn a NaN into an undefined float-to-int conversion).
	int stepSimulation(btScalar timeStep, int maxSubSteps = 1, btScalar fixedTimeStep = btScalar(1.) / btScalar(60.)) override;

	// ---- faults (non-finite forces or state; see btFemFaultPolicy) ----
	void setFaultPolicy(btFemFaultPolicy policy) { m_faultPolicy = policy; }
	btFemFaultPolicy getFaultPolicy() const { return m_faultPolicy; }
	/// Every fault since construction (or clearFaults), oldest first.
	const std::vector<btFemFault>& getFaults() const { return m_faults; }
	void clearFaults() { m_faults.clear(); }
	/// True for a body isolated after a fault (btFemFaultPolicy::Isolate): not stepped, no contact.
	bool isFemBodyIsolated(const btFemBody* body) const;
	/// Puts an isolated body back into stepping and contact (after the caller repaired it).
	void reinstateFemBody(btFemBody* body);
	/// Solves that hit the CG iteration cap before the tolerance, all bodies, since construction.
	/// Such a step is still used (and is finite); the count says how often accuracy was lost.
	long getNumCgNotConverged() const { return m_numCgNotConverged; }

	// ---- fracture (issue 36, btFemFracture.h) ----
	/// Called for every separation, in order, at the end of the substep that made it (after the
	/// body's rest data, boundary and contact data were rebuilt). Empty: none.
	using FractureCallback = std::function<void(btFemDynamicsWorld& world, btFemBody& body, const btFemFractureEvent& event)>;
	void setFractureCallback(FractureCallback callback) { m_fractureCallback = std::move(callback); }
	/// Every separation since construction (or clearFractureEvents), oldest first: read it after
	/// stepSimulation.
	const std::vector<btFemFractureEvent>& getFractureEvents() const { return m_fractureEvents; }
	void clearFractureEvents() { m_fractureEvents.clear(); }
	/// Simulated time of the FEM substeps taken so far (s): the time fracture events carry.
	double getFemTime() const { return m_femTime; }

	/// An FEM body must come in through addFemBody (it would never be stepped): btFemError.
	void addCollisionObject(btCollisionObject* object, int collisionFilterGroup = btBroadphaseProxy::DefaultFilter,
							int collisionFilterMask = btBroadphaseProxy::AllFilter) override;
	void removeCollisionObject(btCollisionObject* object) override;
	void clearForces() override;
	void debugDrawWorld() override;
	/// The last substep length used (0 before the first step).
	btScalar getLastSubstep() const { return m_lastSubstep; }
	/// Substeps taken since construction.
	long getNumSubsteps() const { return m_numSubsteps; }

protected:
	void internalSingleStepSimulation(btScalar timeStep) override;
	void stepFemBodies(btScalar timeStep);
	/// Records every awake kinematic body's motion over a stepSimulation call of `substeps` substeps.
	void recordKinematicMotion(int substeps);
	/// Puts each recorded kinematic body at its pose at the end of this substep and keeps the one at its start.
	void moveKinematicBodies();
	/// Records a fault of `body`, restores its saved state, takes it out of this substep (and, under
	/// the Isolate policy, out of later ones).
	void handleFault(btFemBody* body, int node, const char* what);
	/// Under the Throw policy, throws the first fault recorded at or after index firstNew.
	void throwNewFaults(size_t firstNew) const;
	/// Checks the state of every body in m_active after `stage`; faulting ones leave m_active.
	void checkActiveStates(const char* stage);
	/// Takes bodies whose own solution is not finite out of the substep (a fault each).
	void checkPredictions(btFemStepContext& ctx);

private:
	std::vector<btFemBody*> m_femBodies; ///< not owned
	FemStage m_contactStage;             ///< user stage after the FEM solve and contact
	btFemContactSettings m_contactSettings; ///< contact settings
	btFemContactStats m_contactStats;    ///< last substep's contact
	/// Boundary trees and contact scratch of the FEM bodies, keyed by stable body id (never by address).
	std::unordered_map<unsigned long, std::unique_ptr<btFemBodyContactCache>> m_surfaces;
	std::unique_ptr<btFemGroupFactorization> m_groupFactor; ///< the contact solve's preconditioner, reused between substeps
	double m_lastFemSolveSeconds = 0;    ///< for diagnostics
	btFemContactStats m_contactStatsSum; ///< getProfile(): stage seconds and counts since resetProfile()
	double m_femSolveSecondsSum = 0;     ///< getProfileFemSeconds()
	long m_profileSubsteps = 0;          ///< getProfileSubsteps()
	std::vector<std::pair<btRigidBody*, btTransform>> m_rigidStart; ///< dynamic rigid poses at the start of the substep
	/// A kinematic rigid body's motion over one stepSimulation call: from the pose it had after the
	/// last step (its interpolation transform) to the one the application set (its world transform
	/// or its motion state's). Each substep moves it its share of the way, and the contact solve
	/// sweeps it through that share (btFemStepContext::m_kinematicStart).
	struct KinematicMotion
	{
		btRigidBody* m_body = nullptr;
		btTransform m_from, m_to;
	};
	std::vector<KinematicMotion> m_kinematicMotion; ///< this stepSimulation call's kinematic motions
	int m_substepOfCall = 0;             ///< substeps of this stepSimulation call taken so far
	int m_substepsOfCall = 0;            ///< substeps Bullet takes in this call
	std::vector<std::pair<const btCollisionObject*, btTransform>> m_kinematicStart; ///< moving kinematic bodies' poses at this substep's start
	btScalar m_lastSubstep = 0;          ///< for diagnostics
	long m_numSubsteps = 0;              ///< substeps taken
	btFemFaultPolicy m_faultPolicy = btFemFaultPolicy::Throw; ///< what a fault does
	std::vector<btFemFault> m_faults;    ///< every fault recorded
	std::vector<const btFemBody*> m_isolated; ///< bodies isolated after a fault
	std::vector<btFemBody*> m_active;    ///< this substep's stepped bodies (not isolated, not faulted)
	long m_numCgNotConverged = 0;        ///< solves that hit the CG cap
	std::vector<btFemFractureEvent> m_fractureEvents; ///< every separation since construction
	FractureCallback m_fractureCallback; ///< called per separation
	double m_femTime = 0;                ///< sum of the substeps taken
};

#endif
