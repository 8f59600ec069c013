#include "BulletFEM/btFemDynamicsWorld.h"
#include "BulletFEM/btFemError.h"

#include <BulletCollision/BroadphaseCollision/btBroadphaseInterface.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <LinearMath/btIDebugDraw.h>
#include <LinearMath/btQuickprof.h>
#include <algorithm>
#include <chrono>
#include <cmath>

btFemDynamicsWorld::btFemDynamicsWorld(btDispatcher* dispatcher, btBroadphaseInterface* pairCache, btConstraintSolver* constraintSolver,
									   btCollisionConfiguration* collisionConfiguration)
	: btDiscreteDynamicsWorld(dispatcher, pairCache, constraintSolver, collisionConfiguration)
{
}

btFemDynamicsWorld::~btFemDynamicsWorld()
{
	// Bodies are not owned, but their broadphase proxies belong to this world.
	while (!m_femBodies.empty()) removeFemBody(m_femBodies.back());
}

void btFemDynamicsWorld::addFemBody(btFemBody* body, int collisionFilterGroup, int collisionFilterMask)
{
	if (!body) throw btFemError("btFemDynamicsWorld::addFemBody: null body");
	if (std::find(m_femBodies.begin(), m_femBodies.end(), body) != m_femBodies.end())
		throw btFemError("btFemDynamicsWorld::addFemBody: body '" + body->getName() + "' is already in this world");
	if (body->getBroadphaseHandle())
		throw btFemError("btFemDynamicsWorld::addFemBody: body '" + body->getName() + "' is already in another world");
	body->updateAabb();
	m_femBodies.push_back(body);
	body->m_world = this;
	btCollisionWorld::addCollisionObject(body, collisionFilterGroup, collisionFilterMask);
}

void btFemDynamicsWorld::removeFemBody(btFemBody* body)
{
	auto it = std::find(m_femBodies.begin(), m_femBodies.end(), body);
	if (!body || it == m_femBodies.end())
		throw btFemError("btFemDynamicsWorld::removeFemBody: body '" + (body ? body->getName() : std::string("null")) + "' is not in this world");
	m_femBodies.erase(it);
	m_isolated.erase(std::remove(m_isolated.begin(), m_isolated.end(), body), m_isolated.end());
	m_contactSolver.forget(body);  // a body created later at the same address must not inherit its contacts
	body->m_world = nullptr;
	btCollisionWorld::removeCollisionObject(body);
}

void btFemDynamicsWorld::removeCollisionObject(btCollisionObject* object)
{
	if (btFemBody* body = btFemBody::upcast(object))
	{
		auto it = std::find(m_femBodies.begin(), m_femBodies.end(), body);
		if (it != m_femBodies.end()) m_femBodies.erase(it);
		body->m_world = nullptr;
		m_isolated.erase(std::remove(m_isolated.begin(), m_isolated.end(), body), m_isolated.end());
		m_contactSolver.forget(body);
		btCollisionWorld::removeCollisionObject(object);
		return;
	}
	m_contactSolver.forget(object);
	btDiscreteDynamicsWorld::removeCollisionObject(object);
}

void btFemDynamicsWorld::removeRigidBody(btRigidBody* body)
{
	m_contactSolver.forget(body);
	btDiscreteDynamicsWorld::removeRigidBody(body);
}

void btFemDynamicsWorld::clearForces()
{
	btDiscreteDynamicsWorld::clearForces();
	for (btFemBody* body : m_femBodies) body->clearForces();
}

// Same sequence as btDiscreteDynamicsWorld::internalSingleStepSimulation (Bullet 3.24), with the
// FEM stage inserted after the actions: updateActions is not virtual, and the FEM solve must see
// the forces the actions set in this substep and finish before the tick callback runs.
void btFemDynamicsWorld::internalSingleStepSimulation(btScalar timeStep)
{
	BT_PROFILE("btFemDynamicsWorld::internalSingleStepSimulation");
	if (m_internalPreTickCallback) (*m_internalPreTickCallback)(this, timeStep);
	m_contactSolver.recordRigidStart(*this);  // rigid poses before integration, for continuous FEM-rigid contact
	predictUnconstraintMotion(timeStep);
	btDispatcherInfo& dispatchInfo = getDispatchInfo();
	dispatchInfo.m_timeStep = timeStep;
	dispatchInfo.m_stepCount = 0;
	dispatchInfo.m_debugDraw = getDebugDrawer();
	createPredictiveContacts(timeStep);
	performDiscreteCollisionDetection();
	calculateSimulationIslands();
	getSolverInfo().m_timeStep = timeStep;
	solveConstraints(getSolverInfo());
	integrateTransforms(timeStep);
	updateActions(timeStep);
	stepFemBodies(timeStep);
	updateActivationState(timeStep);
	if (m_internalTickCallback) (*m_internalTickCallback)(this, timeStep);
}

int btFemDynamicsWorld::stepSimulation(btScalar timeStep, int maxSubSteps, btScalar fixedTimeStep)
{
	if (!(timeStep > 0) || !std::isfinite(timeStep))
		throw btFemError("btFemDynamicsWorld::stepSimulation: timeStep " + std::to_string(timeStep) + " must be finite and > 0");
	if (maxSubSteps > 0 && (!(fixedTimeStep > 0) || !std::isfinite(fixedTimeStep)))
		throw btFemError("btFemDynamicsWorld::stepSimulation: fixedTimeStep " + std::to_string(fixedTimeStep) + " must be finite and > 0");
	// Bullet does not check gravity; a NaN one would reach every body at once.
	const btVector3 g = getGravity();
	if (!std::isfinite(g.x()) || !std::isfinite(g.y()) || !std::isfinite(g.z()))
		throw btFemError("btFemDynamicsWorld::stepSimulation: gravity is not finite");
	return btDiscreteDynamicsWorld::stepSimulation(timeStep, maxSubSteps, fixedTimeStep);
}

bool btFemDynamicsWorld::isFemBodyIsolated(const btFemBody* body) const
{
	return std::find(m_isolated.begin(), m_isolated.end(), body) != m_isolated.end();
}

void btFemDynamicsWorld::reinstateFemBody(btFemBody* body)
{
	if (!isFemBodyIsolated(body))
		throw btFemError("btFemDynamicsWorld::reinstateFemBody: body '" + (body ? body->getName() : std::string("null")) + "' is not isolated");
	if (body->findNonFiniteStateNode() >= 0)
		throw btFemError("btFemDynamicsWorld::reinstateFemBody: body '" + body->getName() + "' still has a non-finite state");
	m_isolated.erase(std::remove(m_isolated.begin(), m_isolated.end(), body), m_isolated.end());
	m_contactSolver.reset();  // its cached start positions and impulses are stale
}

void btFemDynamicsWorld::handleFault(btFemBody* body, int node, const char* what)
{
	btFemFault fault;
	fault.m_body = body;
	fault.m_bodyName = body->getName();
	fault.m_node = node;
	fault.m_substep = m_numSubsteps;
	fault.m_what = what;
	m_faults.push_back(fault);
	// Back to the last finite state first, so that even a throw leaves no NaN in the world.
	body->restoreSavedState();
	m_active.erase(std::remove(m_active.begin(), m_active.end(), body), m_active.end());
	if (m_faultPolicy == btFemFaultPolicy::Isolate) m_isolated.push_back(body);
}

void btFemDynamicsWorld::throwNewFaults(size_t firstNew) const
{
	// Every faulting body of the stage is restored before the first one is reported.
	if (m_faultPolicy == btFemFaultPolicy::Throw && m_faults.size() > firstNew) throw btFemError(m_faults[firstNew].message());
}

void btFemDynamicsWorld::checkActiveStates(const char* stage)
{
	const size_t firstNew = m_faults.size();
	const std::vector<btFemBody*> bodies = m_active;  // handleFault edits m_active
	for (btFemBody* body : bodies)
	{
		const int node = body->findNonFiniteStateNode();
		if (node >= 0) handleFault(body, node, stage);
	}
	throwNewFaults(firstNew);
}

void btFemDynamicsWorld::stepFemBodies(btScalar timeStep)
{
	BT_PROFILE("btFemDynamicsWorld::stepFemBodies");
	if (!(timeStep > 0) || !std::isfinite(timeStep))
		throw btFemError("btFemDynamicsWorld: substep " + std::to_string(timeStep) + " must be finite and > 0");
	const btVector3 gravity = getGravity();
	m_active.clear();
	for (btFemBody* body : m_femBodies)
		if (!isFemBodyIsolated(body))
		{
			body->saveState();
			m_active.push_back(body);
		}
	// Start positions for continuous contact, and last substep's contact impulses as forces.
	m_contactSolver.prepareFemSolve(m_active, timeStep);
	// Inputs before any solve: a bad force stops (or isolates) its body before anything moved.
	const size_t firstNew = m_faults.size();
	for (btFemBody* body : std::vector<btFemBody*>(m_active))
	{
		const int node = body->findNonFiniteForceNode();
		if (node >= 0) handleFault(body, node, "external force");
	}
	throwNewFaults(firstNew);
	const auto solveStart = std::chrono::steady_clock::now();
	for (btFemBody* body : m_active)
	{
		body->solveDynamics(timeStep, gravity);
		m_numCgNotConverged += body->getLastStepStats().m_cgConverged ? 0 : 1;
	}
	m_lastFemSolveSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - solveStart).count();
	checkActiveStates("state after the FEM solve");
	m_contactSolver.solve(*this, m_active, timeStep);
	// A user stage may place nodes too: those it moves are held like contact nodes.
	if (m_contactStage)
	{
		m_positionsBeforeUserStage.resize(m_active.size());
		for (size_t i = 0; i < m_active.size(); ++i)
			if (m_active[i]->isVolumeConstraintEnabled()) m_positionsBeforeUserStage[i] = m_active[i]->getPositions();
		m_contactStage(*this, timeStep);
	}
	// Volume is restored after contact, holding the nodes in contact, so that neither constraint
	// undoes the other (contact alone would squeeze volume away every substep).
	for (size_t i = 0; i < m_active.size(); ++i)
	{
		btFemBody* body = m_active[i];
		if (!body->isVolumeConstraintEnabled())
		{
			body->projectVolume(nullptr);  // records the volume error
			continue;
		}
		const std::vector<unsigned char>* contact = m_contactSolver.getContactNodes(body);
		m_heldNodes.assign(size_t(body->getNumNodes()), 0);
		if (contact) m_heldNodes = *contact;
		if (m_contactStage && m_positionsBeforeUserStage[i].size() == body->getPositions().size())
			for (int n = 0; n < body->getNumNodes(); ++n)
				if ((body->getPositions().segment<3>(3 * n) - m_positionsBeforeUserStage[i].segment<3>(3 * n)).squaredNorm() > 0) m_heldNodes[size_t(n)] = 1;
		body->projectVolume(&m_heldNodes);
	}
	checkActiveStates("state after contact and the volume constraint");
	for (btFemBody* body : m_femBodies)
	{
		body->updateAabb();
		updateSingleAabb(body);
	}
	m_lastSubstep = timeStep;
	++m_numSubsteps;
}

void btFemDynamicsWorld::debugDrawWorld()
{
	btDiscreteDynamicsWorld::debugDrawWorld();
	btIDebugDraw* drawer = getDebugDrawer();
	if (!drawer || !(drawer->getDebugMode() & btIDebugDraw::DBG_DrawWireframe)) return;
	const btVector3 color(0.9f, 0.5f, 0.2f);
	for (const btFemBody* body : m_femBodies)
		for (const btFemTetMesh::Triangle& tri : body->getMesh().getBoundaryTriangles())
			drawer->drawTriangle(body->getNodePosition(tri[0]), body->getNodePosition(tri[1]), body->getNodePosition(tri[2]), color, 1);
}
