#ifndef BT_FEM_CONTACT_SOLVER_H
#define BT_FEM_CONTACT_SOLVER_H

#include "btFemContactSettings.h"

#include <LinearMath/btScalar.h>
#include <memory>
#include <vector>

class btFemBody;
class btCollisionObject;
class btDiscreteDynamicsWorld;

/// BulletFEM's contact stage: FEM bodies against each other (vertex-face and edge-edge, discrete
/// and continuous over the substep) and FEM nodes against Bullet rigid bodies and static shapes.
/// btFemDynamicsWorld owns one and drives it; see docs/contact.md for the pipeline.
///
/// Per substep the world calls, in order:
///   recordRigidStart()  before Bullet's rigid pipeline (start poses of moving rigid bodies),
///   prepareFemSolve()   after the actions, before the FEM solve (start positions, warm forces),
///   solve()             after the FEM solve (detection, projection, impacts, velocities).
class btFemContactSolver
{
public:
	btFemContactSolver();
	~btFemContactSolver();
	btFemContactSolver(const btFemContactSolver&) = delete;
	btFemContactSolver& operator=(const btFemContactSolver&) = delete;

	btFemContactSettings& getSettings() { return m_settings; }
	const btFemContactSettings& getSettings() const { return m_settings; }
	/// Statistics of the last substep.
	const btFemContactStats& getStats() const { return m_stats; }

	void recordRigidStart(btDiscreteDynamicsWorld& world);
	void prepareFemSolve(const std::vector<btFemBody*>& bodies, btScalar timeStep);
	void solve(btDiscreteDynamicsWorld& world, const std::vector<btFemBody*>& bodies, btScalar timeStep);
	/// Nodes of `body` in a contact at the end of the last solve() (1 per node), or nullptr when
	/// it had none. The world holds these in the volume projection that follows, so restoring
	/// volume does not push them back into what they touch. (A rollback moves every node of a
	/// body; only contact nodes are held, so the rest still carry the volume.)
	const std::vector<unsigned char>* getContactNodes(const btFemBody* body) const;
	/// Forgets cached surfaces, start states and warm-start impulses (e.g. after teleporting bodies).
	void reset();
	/// Drops everything cached for an object leaving the world (its surface, and the stored
	/// contacts it is part of): a new object created at the same address must start clean.
	void forget(const btCollisionObject* object);

	struct Impl;

private:
	btFemContactSettings m_settings;
	btFemContactStats m_stats;
	std::unique_ptr<Impl> m_impl;
};

#endif
