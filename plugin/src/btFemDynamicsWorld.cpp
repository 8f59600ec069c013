#include "BulletFEM/btFemDynamicsWorld.h"
#include "BulletFEM/btFemError.h"
#include "btFemBodyAccess.h"
#include "contact/btFemConservativeAdvance.h"
#include "step/btFemFractureStage.h"
#include "step/btFemGroupFactorization.h"
#include "step/btFemStepContext.h"
#include "step/btFemSubstep.h"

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

void btFemDynamicsWorld::addCollisionObject(btCollisionObject* object, int collisionFilterGroup, int collisionFilterMask)
{
	if (btFemBody* body = btFemBody::upcast(object))
		throw btFemError("btFemDynamicsWorld::addCollisionObject: body '" + body->getName() +
						 "' is an FEM body: add it with addFemBody, or it is never stepped");
	btDiscreteDynamicsWorld::addCollisionObject(object, collisionFilterGroup, collisionFilterMask);
}

void btFemDynamicsWorld::removeFemBody(btFemBody* body)
{
	auto it = std::find(m_femBodies.begin(), m_femBodies.end(), body);
	if (!body || it == m_femBodies.end())
		throw btFemError("btFemDynamicsWorld::removeFemBody: body '" + (body ? body->getName() : std::string("null")) + "' is not in this world");
	m_femBodies.erase(it);
	m_isolated.erase(std::remove(m_isolated.begin(), m_isolated.end(), body), m_isolated.end());
	m_surfaces.erase(body->getId());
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
		m_surfaces.erase(body->getId());
		btCollisionWorld::removeCollisionObject(object);
		return;
	}
	btDiscreteDynamicsWorld::removeCollisionObject(object);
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
	moveKinematicBodies();
	// Poses of the dynamic rigid bodies before Bullet integrates them: the FEM step limits their
	// motion so they cannot move into an FEM body (btFemLimitRigidMotion).
	m_rigidStart.clear();
	for (int i = 0; i < getNumCollisionObjects(); ++i)
	{
		btRigidBody* rb = btRigidBody::upcast(getCollisionObjectArray()[i]);
		if (rb && !rb->isStaticOrKinematicObject() && rb->getInvMass() > 0) m_rigidStart.emplace_back(rb, rb->getWorldTransform());
	}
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
	// The substeps Bullet's stepSimulation (3.24) is about to take, by its own rule.
	int substeps = 0;
	if (maxSubSteps)
	{
		const btScalar local = m_localTime + timeStep;
		if (local >= fixedTimeStep) substeps = int(local / fixedTimeStep);
	}
	else
		substeps = btFuzzyZero(timeStep) ? 0 : 1;
	recordKinematicMotion(maxSubSteps ? std::min(substeps, maxSubSteps) : substeps);
	const int taken = btDiscreteDynamicsWorld::stepSimulation(timeStep, maxSubSteps, fixedTimeStep);
	m_kinematicMotion.clear();
	m_substepsOfCall = 0;
	return taken;
}

void btFemDynamicsWorld::recordKinematicMotion(int substeps)
{
	m_kinematicMotion.clear();
	m_substepOfCall = 0;
	m_substepsOfCall = substeps;
	if (substeps <= 0) return;
	// Bullet's saveKinematicState takes the velocity of an awake kinematic body from this change
	// and then jumps it to its new pose for every substep; the FEM solve instead sweeps it.
	for (int i = 0; i < getNumCollisionObjects(); ++i)
	{
		btRigidBody* rb = btRigidBody::upcast(getCollisionObjectArray()[i]);
		if (!rb || !rb->isKinematicObject() || rb->getActivationState() == ISLAND_SLEEPING) continue;
		KinematicMotion motion;
		motion.m_body = rb;
		motion.m_from = rb->getInterpolationWorldTransform();
		motion.m_to = rb->getWorldTransform();
		if (rb->getMotionState()) rb->getMotionState()->getWorldTransform(motion.m_to);
		if (motion.m_from == motion.m_to) continue;
		m_kinematicMotion.push_back(motion);
	}
}

void btFemDynamicsWorld::moveKinematicBodies()
{
	m_kinematicStart.clear();
	if (m_substepsOfCall <= 0 || m_substepOfCall >= m_substepsOfCall) return;
	const double from = double(m_substepOfCall) / m_substepsOfCall, to = double(m_substepOfCall + 1) / m_substepsOfCall;
	++m_substepOfCall;
	for (const KinematicMotion& motion : m_kinematicMotion)
	{
		const btTransform start = btFemInterpolatePose(motion.m_from, motion.m_to, from);
		const btTransform end = m_substepOfCall == m_substepsOfCall ? motion.m_to : btFemInterpolatePose(motion.m_from, motion.m_to, to);
		motion.m_body->setWorldTransform(end);
		m_kinematicStart.emplace_back(motion.m_body, start);
	}
}

bool btFemDynamicsWorld::isFemBodyIsolated(const btFemBody* body) const
{
	return std::find(m_isolated.begin(), m_isolated.end(), body) != m_isolated.end();
}

void btFemDynamicsWorld::reinstateFemBody(btFemBody* body)
{
	if (!isFemBodyIsolated(body))
		throw btFemError("btFemDynamicsWorld::reinstateFemBody: body '" + (body ? body->getName() : std::string("null")) + "' is not isolated");
	if (btFemBodyAccess::findNonFiniteStateNode(*body) >= 0)
		throw btFemError("btFemDynamicsWorld::reinstateFemBody: body '" + body->getName() + "' still has a non-finite state");
	m_isolated.erase(std::remove(m_isolated.begin(), m_isolated.end(), body), m_isolated.end());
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
	btFemBodyAccess::restoreSavedState(*body);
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
		const int node = btFemBodyAccess::findNonFiniteStateNode(*body);
		if (node >= 0) handleFault(body, node, stage);
	}
	throwNewFaults(firstNew);
}

// The FEM stages of btFemSubstep.h, in order, with the fault checks between them.
void btFemDynamicsWorld::stepFemBodies(btScalar timeStep)
{
	BT_PROFILE("btFemDynamicsWorld::stepFemBodies");
	if (!(timeStep > 0) || !std::isfinite(timeStep))
		throw btFemError("btFemDynamicsWorld: substep " + std::to_string(timeStep) + " must be finite and > 0");
	const auto start = std::chrono::steady_clock::now();
	m_active.clear();
	for (btFemBody* body : m_femBodies)
		if (!isFemBodyIsolated(body))
		{
			btFemBodyAccess::saveState(*body);
			m_active.push_back(body);
		}
	// Inputs before any solve: a bad force stops (or isolates) its body before anything moved.
	const size_t firstNew = m_faults.size();
	for (btFemBody* body : std::vector<btFemBody*>(m_active))
	{
		const int node = btFemBodyAccess::findNonFiniteForceNode(*body);
		if (node >= 0) handleFault(body, node, "external force");
	}
	throwNewFaults(firstNew);

	btFemStepContext ctx;
	ctx.m_h = timeStep;
	ctx.m_gravity = getGravity();
	ctx.m_world = this;
	ctx.m_settings = &m_contactSettings;
	ctx.m_kinematicStart = m_kinematicStart;
	if (!m_groupFactor) m_groupFactor.reset(new btFemGroupFactorization);
	ctx.m_groupFactor = m_groupFactor.get();
	btFemGatherBodies(ctx, m_active, m_surfaces);
	btFemPredict(ctx);
	checkPredictions(ctx);
	if (m_contactSettings.m_enabled)
	{
		btFemLimitRigidMotion(ctx, m_rigidStart);
		btFemSolveContactRounds(ctx);
	}
	for (const btFemStepBody& b : ctx.m_bodies) m_numCgNotConverged += b.m_body->getLastStepStats().m_cgConverged ? 0 : 1;
	btFemCommit(ctx);
	checkActiveStates("state after the FEM solve");
	// A user stage may place nodes too: those it moves are held like contact nodes.
	if (m_contactStage)
	{
		for (btFemStepBody& b : ctx.m_bodies) b.m_x = b.m_body->getPositions();
		m_contactStage(*this, timeStep);
		for (btFemStepBody& b : ctx.m_bodies)
		{
			if (b.m_contactNodes.size() != size_t(b.m_body->getNumNodes())) b.m_contactNodes.assign(size_t(b.m_body->getNumNodes()), 0);
			const Eigen::VectorXd& x = b.m_body->getPositions();
			for (int n = 0; n < b.m_body->getNumNodes(); ++n)
				if ((x.segment<3>(3 * n) - b.m_x.segment<3>(3 * n)).squaredNorm() > 0) b.m_contactNodes[size_t(n)] = 1;
		}
	}
	btFemApplyConstraints(ctx);
	m_contactStats = ctx.m_stats;
	checkActiveStates("state after contact and the volume constraint");
	m_femTime += double(timeStep);
	const size_t firstEvent = m_fractureEvents.size();
	for (btFemBody* body : btFemFractureBodies(m_active, m_femTime, m_numSubsteps + 1, m_fractureEvents))
	{
		// Its boundary trees and matrix caches were of the old mesh; the inversion barrier's band is
		// per tet, and tets keep their indices and shapes, so it carries over.
		std::unique_ptr<btFemBodyContactCache>& cache = m_surfaces[body->getId()];
		std::vector<double> band = cache ? std::move(cache->m_inversionBand) : std::vector<double>();
		cache.reset(new btFemBodyContactCache);
		cache->m_surface.reset(new btFemSurface(body->getMesh()));
		cache->m_inversionBand = std::move(band);
	}
	if (m_fractureCallback)
		for (size_t k = firstEvent; k < m_fractureEvents.size(); ++k)
		{
			const btFemFractureEvent event = m_fractureEvents[k];
			for (btFemBody* body : m_femBodies)
				if (body->getId() == event.m_bodyId) m_fractureCallback(*this, *body, event);
		}
	for (btFemBody* body : m_femBodies)
	{
		btFemBodyAccess::updateAabb(*body);
		updateSingleAabb(body);
	}
	m_lastFemSolveSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
	m_contactStats.m_seconds = m_contactStats.m_pairSeconds + m_contactStats.m_solveSeconds;  // the solve's searches are in both detect and solve
	m_contactStatsSum.accumulate(m_contactStats);
	m_femSolveSecondsSum += m_lastFemSolveSeconds;
	++m_profileSubsteps;
	m_lastSubstep = timeStep;
	++m_numSubsteps;
}

void btFemDynamicsWorld::checkPredictions(btFemStepContext& ctx)
{
	// A non-finite unconstrained solution must not reach the contact solve (or another body).
	const size_t firstNew = m_faults.size();
	std::vector<btFemStepBody> kept;
	for (btFemStepBody& b : ctx.m_bodies)
	{
		// Finite and within Bullet's float range (BT_LARGE_FLOAT), as the state checks require.
		const double limit = double(BT_LARGE_FLOAT);
		if (b.m_deltaV.allFinite() && b.m_x.allFinite() && b.m_x.cwiseAbs().maxCoeff() <= limit)
		{
			kept.push_back(std::move(b));
			continue;
		}
		int node = 0;
		while (node + 1 < b.m_body->getNumNodes() && b.m_deltaV.segment<3>(3 * node).allFinite() && b.m_x.segment<3>(3 * node).cwiseAbs().maxCoeff() <= limit) ++node;
		handleFault(b.m_body, node, "state after the FEM solve");
	}
	ctx.m_bodies = std::move(kept);
	throwNewFaults(firstNew);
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
