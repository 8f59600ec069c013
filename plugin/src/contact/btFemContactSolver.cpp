// The contact stage of a substep, as flat passes over contiguous arrays:
//   gather bodies and pairs (broadphase) -> rounds of { refit trees, detect, roll back deep
//   pairs, project positions } until no gap is violated -> warm start -> body impacts ->
//   velocity impulses (normal + friction) -> store impulses -> write the state back.
#include "BulletFEM/btFemContactSolver.h"
#include "BulletFEM/btFemBody.h"
#include "BulletFEM/btFemError.h"

#include "btFemContactImpact.h"
#include "btFemContactKinematics.h"
#include "btFemContactPairs.h"
#include "btFemContactProjection.h"
#include "btFemContactVelocity.h"
#include "btFemContactWarmStart.h"
#include "btFemDeformableNarrowPhase.h"
#include "btFemRigidNarrowPhase.h"

#include <BulletDynamics/Dynamics/btDiscreteDynamicsWorld.h>
#include <algorithm>
#include <chrono>
#include <unordered_map>

using namespace btFemContactKinematics;

namespace
{
using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }
}  // namespace

struct btFemContactSolver::Impl
{
	/// What the stage keeps per FEM body between substeps.
	struct BodyCache
	{
		std::unique_ptr<btFemSurface> m_surface;
		const btFemSharedSettings* m_shared = nullptr;
		Eigen::VectorXd m_x0;     ///< positions at the start of the current substep
		Eigen::VectorXd m_v0;     ///< velocities at the start of the current substep
		bool m_hasStart = false;
		std::vector<unsigned char> m_contactNodes; ///< nodes in a contact after the last solve
		bool m_hasContactNodes = false;            ///< m_contactNodes is meaningful
	};
	std::unordered_map<const btFemBody*, BodyCache> m_cache;
	std::unordered_map<const btCollisionObject*, btTransform> m_rigidStart;
	btFemContactWarmStart m_warm;
	std::vector<btFemContactBody> m_bodies;
	std::vector<btFemBodyPair> m_pairs;
	std::vector<btFemContact> m_contacts;
	std::vector<btFemContact> m_rolledBack;  ///< deep contacts that caused a rollback: they still collide as bodies
	btFemNarrowPhaseScratch m_scratch;

	BodyCache& cacheOf(const btFemBody* body)
	{
		BodyCache& c = m_cache[body];
		if (!c.m_surface || c.m_shared != &body->getSharedSettings())
		{
			c.m_surface.reset(new btFemSurface(body->getMesh()));
			c.m_shared = &body->getSharedSettings();
		}
		return c;
	}

	void buildBodies(const std::vector<btFemBody*>& bodies, const btFemContactSettings& s, double h);
	double bodyReach(const btFemContactSettings& s, const btFemContactBody& b) const;
	int detect(const btFemContactSettings& s, btFemContactStats& stats);
	int revertViolated(double tolerance);
	void writeBack();
	void recordContactNodes();
};

double btFemContactSolver::Impl::bodyReach(const btFemContactSettings& s, const btFemContactBody& b) const
{
	const double thickness = s.m_thickness > 0 ? s.m_thickness : s.m_thicknessRatio * b.m_meanEdge;
	return thickness + (s.m_slack > 0 ? s.m_slack : thickness);
}

void btFemContactSolver::Impl::buildBodies(const std::vector<btFemBody*>& bodies, const btFemContactSettings& s, double h)
{
	m_bodies.clear();
	m_bodies.reserve(bodies.size() * 2);
	for (btFemBody* body : bodies)
	{
		BodyCache& cache = cacheOf(body);
		btFemContactBody b;
		b.m_fem = body;
		b.m_object = body;
		b.m_surface = cache.m_surface.get();
		b.m_x = body->getPositions();
		b.m_x0 = cache.m_hasStart && cache.m_x0.size() == b.m_x.size() ? cache.m_x0 : b.m_x;
		b.m_v = body->getVelocities();
		b.m_v0 = cache.m_hasStart && cache.m_v0.size() == b.m_v.size() ? cache.m_v0 : b.m_v;
		const btFemSharedSettings& shared = body->getSharedSettings();
		const std::vector<double>& mass = shared.m_nodeMass;
		const std::vector<unsigned char>& fixed = body->getFixedFlags();
		b.m_invMass.resize(mass.size());
		b.m_weight.resize(mass.size());
		for (size_t i = 0; i < mass.size(); ++i)
		{
			b.m_invMass[i] = fixed[i] || !(mass[i] > 0) ? 0.0 : 1 / mass[i];
			b.m_weight[i] = b.m_invMass[i] == 0 ? 0.0 : (s.m_stiffnessWeighted ? 1 / shared.stepMass(i, h) : b.m_invMass[i]);
			b.m_anchored = b.m_anchored || fixed[i];
		}
		b.m_totalMass = body->getSharedSettings().m_totalMass;
		b.m_meanEdge = cache.m_surface->getMeanEdgeLength();
		m_bodies.push_back(std::move(b));
	}
}

int btFemContactSolver::Impl::detect(const btFemContactSettings& s, btFemContactStats& stats)
{
	for (btFemContactBody& b : m_bodies)
		if (b.isFem())
		{
			const double reach = bodyReach(s, b);
			b.m_surface->refit(b.m_x0, b.m_x, reach, reach);
		}
	m_contacts.clear();
	int candidates = 0;
	for (const btFemBodyPair& pair : m_pairs)
	{
		if (m_bodies[size_t(pair.m_b)].isFem())
			candidates += btFemDetectDeformablePair(m_bodies, pair, s, m_scratch, m_contacts);
		else
			candidates += btFemDetectRigidPair(m_bodies, pair, m_contacts);
	}
	stats.m_numCandidates = candidates;
	return int(m_contacts.size());
}

/// Last resort: nodes of contacts still violated go back to where they started the substep
/// (a collision-free state) and stop. Returns the number of nodes reverted.
int btFemContactSolver::Impl::revertViolated(double tolerance)
{
	int reverted = 0;
	auto revert = [&](btFemContactBody& b, int node) {
		if (b.m_invMass[size_t(node)] == 0) return;
		if (b.m_x.segment<3>(3 * node) == b.m_x0.segment<3>(3 * node) && b.m_v.segment<3>(3 * node).isZero()) return;
		b.m_x.segment<3>(3 * node) = b.m_x0.segment<3>(3 * node);
		b.m_v.segment<3>(3 * node).setZero();
		++reverted;
	};
	for (const btFemContact& c : m_contacts)
	{
		if (c.m_takeBackOnly || gap(m_bodies, c) >= -tolerance * c.m_thickness) continue;
		for (int k = 0; k < c.m_countA; ++k) revert(m_bodies[size_t(c.m_bodyA)], c.m_nodeA[size_t(k)]);
		if (m_bodies[size_t(c.m_bodyB)].isFem())
			for (int k = 0; k < c.m_countB; ++k) revert(m_bodies[size_t(c.m_bodyB)], c.m_nodeB[size_t(k)]);
	}
	return reverted;
}

void btFemContactSolver::Impl::writeBack()
{
	for (btFemContactBody& b : m_bodies)
	{
		if (!b.isFem()) continue;
		b.m_fem->setPositions(b.m_x);
		b.m_fem->setVelocities(b.m_v);
	}
}

void btFemContactSolver::Impl::recordContactNodes()
{
	// solve() has cleared every body's flag; only bodies in a contact get a mask.
	auto mark = [&](const btFemContactBody& b, const std::array<int, 3>& nodes, int count) {
		if (!b.isFem()) return;
		BodyCache& cache = m_cache[b.m_fem];
		if (!cache.m_hasContactNodes)
		{
			cache.m_contactNodes.assign(size_t(b.m_x.size() / 3), 0);
			cache.m_hasContactNodes = true;
		}
		for (int k = 0; k < count; ++k) cache.m_contactNodes[size_t(nodes[size_t(k)])] = 1;
	};
	for (const btFemContact& c : m_contacts)
	{
		if (c.m_takeBackOnly) continue;
		mark(m_bodies[size_t(c.m_bodyA)], c.m_nodeA, c.m_countA);
		mark(m_bodies[size_t(c.m_bodyB)], c.m_nodeB, c.m_countB);
	}
}

const std::vector<unsigned char>* btFemContactSolver::getContactNodes(const btFemBody* body) const
{
	auto it = m_impl->m_cache.find(body);
	return it != m_impl->m_cache.end() && it->second.m_hasContactNodes ? &it->second.m_contactNodes : nullptr;
}

btFemContactSolver::btFemContactSolver() : m_impl(new Impl) {}
btFemContactSolver::~btFemContactSolver() = default;

void btFemContactSolver::reset()
{
	m_impl.reset(new Impl);
	m_stats = btFemContactStats();
}

void btFemContactSolver::forget(const btCollisionObject* object)
{
	m_impl->m_cache.erase(static_cast<const btFemBody*>(btFemBody::upcast(object)));
	m_impl->m_rigidStart.erase(object);
	m_impl->m_warm.forget(object);
}

void btFemContactSolver::recordRigidStart(btDiscreteDynamicsWorld& world)
{
	m_impl->m_rigidStart.clear();
	if (!m_settings.m_enabled) return;
	const btAlignedObjectArray<btRigidBody*>& rigid = world.getNonStaticRigidBodies();
	for (int i = 0; i < rigid.size(); ++i) m_impl->m_rigidStart[rigid[i]] = rigid[i]->getWorldTransform();
}

void btFemContactSolver::prepareFemSolve(const std::vector<btFemBody*>& bodies, btScalar timeStep)
{
	if (!m_settings.m_enabled)
	{
		m_impl->m_warm.clear();
		return;
	}
	// Forget bodies that left the world.
	for (auto it = m_impl->m_cache.begin(); it != m_impl->m_cache.end();)
	{
		if (std::find(bodies.begin(), bodies.end(), it->first) == bodies.end())
			it = m_impl->m_cache.erase(it);
		else
			++it;
	}
	for (btFemBody* body : bodies)
	{
		Impl::BodyCache& cache = m_impl->cacheOf(body);
		cache.m_x0 = body->getPositions();
		cache.m_v0 = body->getVelocities();
		cache.m_hasStart = true;
	}
	const double factor = std::clamp(m_settings.m_warmStartFactor, 0.0, 1.0);
	if (factor > 0) m_impl->m_warm.applyForces(bodies, double(timeStep), m_settings.m_implicitContact ? m_settings.m_springRatio : 0.0, m_settings.m_warmStartReach);
}

void btFemContactSolver::solve(btDiscreteDynamicsWorld& world, const std::vector<btFemBody*>& bodies, btScalar timeStep)
{
	m_stats = btFemContactStats();
	for (auto& entry : m_impl->m_cache) entry.second.m_hasContactNodes = false;
	if (!m_settings.m_enabled || bodies.empty()) return;
	const btFemContactSettings& s = m_settings;
	Impl& impl = *m_impl;
	const auto start = Clock::now();

	impl.buildBodies(bodies, s, double(timeStep));
	impl.m_rolledBack.clear();
	double reach = 0;
	for (const btFemContactBody& b : impl.m_bodies) reach = std::max(reach, impl.bodyReach(s, b));
	btFemGatherBodyPairs(world, s, impl.m_bodies, impl.m_rigidStart, reach, impl.m_pairs);
	m_stats.m_numBodyPairs = int(impl.m_pairs.size());
	double detectSeconds = 0;

	if (!impl.m_pairs.empty())
	{
		// Rounds of detect -> (roll back) -> project until a detection finds nothing violated.
		bool clean = false;
		for (int round = 0; round < std::max(1, s.m_maxOuterIterations); ++round)
		{
			const auto detectStart = Clock::now();
			impl.detect(s, m_stats);
			detectSeconds += secondsSince(detectStart);
			m_stats.m_outerIterations = round + 1;
			double worst = 0;
			for (const btFemContact& c : impl.m_contacts)
			{
				const double violation = -gap(impl.m_bodies, c);
				worst = std::max(worst, violation / c.m_thickness);
				if (round == 0) m_stats.m_maxInitialViolation = std::max(m_stats.m_maxInitialViolation, violation);
			}
			if (worst <= s.m_positionTolerance)
			{
				clean = true;
				break;
			}
			const int rolled = round < 2 ? btFemRollbackDeepContacts(impl.m_bodies, impl.m_contacts, s.m_rollbackRatio) : 0;
			m_stats.m_numRollbacks += rolled;
			if (rolled > 0)
			{
				// The rolled-back pair may no longer touch, but it did collide: keep its contacts for the impact stage.
				impl.m_rolledBack.insert(impl.m_rolledBack.end(), impl.m_contacts.begin(), impl.m_contacts.end());
				continue;  // the motion changed: detect again from scratch
			}
			const btFemProjectionResult proj = btFemProjectContacts(impl.m_bodies, impl.m_contacts, s.m_positionIterations, s.m_positionTolerance);
			m_stats.m_positionIterations += proj.m_iterations;
		}
		if (!clean)
		{
			m_stats.m_numFallbackNodes = impl.revertViolated(s.m_fallbackViolation);
			const auto detectStart = Clock::now();
			impl.detect(s, m_stats);
			detectSeconds += secondsSince(detectStart);
			m_stats.m_positionIterations += btFemProjectContacts(impl.m_bodies, impl.m_contacts, s.m_positionIterations, s.m_positionTolerance).m_iterations;
		}
		for (const btFemContact& c : impl.m_contacts) m_stats.m_maxResidual = std::max(m_stats.m_maxResidual, -gap(impl.m_bodies, c));

		// Only touching contacts act on velocities (detection reach is thickness + slack).
		impl.m_contacts.erase(std::remove_if(impl.m_contacts.begin(), impl.m_contacts.end(),
											 [&](const btFemContact& c) { return gap(impl.m_bodies, c) > 4 * c.m_slack; }),
							  impl.m_contacts.end());
		for (const btFemContact& c : impl.m_contacts)
		{
			m_stats.m_numVertexFace += c.m_type == btFemContactType::VertexFace;
			m_stats.m_numEdgeEdge += c.m_type == btFemContactType::EdgeEdge;
			m_stats.m_numRigid += c.m_type == btFemContactType::NodeRigid;
			m_stats.m_numCcdHits += c.m_crossing;
		}
		m_stats.m_numContacts = int(impl.m_contacts.size());
	}
	else
		impl.m_contacts.clear();

	m_stats.m_numWarmStarted = impl.m_warm.match(impl.m_bodies, impl.m_contacts);
	btFemContactWarmStart::applyRigidShare(impl.m_bodies, impl.m_contacts);
	const double threshold = std::max(s.m_impactVelocityThreshold, 3.0 * double(world.getGravity().length()) * double(timeStep));
	for (btFemContact& c : impl.m_contacts)
	{
		c.m_lambdaN = c.m_warmN;
		c.m_lambdaT = c.m_warmT;
	}
	if (impl.m_rolledBack.empty())
		m_stats.m_numImpacts = btFemApplyImpacts(impl.m_bodies, impl.m_contacts, impl.m_pairs, threshold);
	else
	{
		std::vector<btFemContact> all = impl.m_contacts;
		all.insert(all.end(), impl.m_rolledBack.begin(), impl.m_rolledBack.end());
		m_stats.m_numImpacts = btFemApplyImpacts(impl.m_bodies, all, impl.m_pairs, threshold);
	}
	if (!impl.m_contacts.empty()) btFemSolveRigidModeContacts(impl.m_bodies, impl.m_contacts, s.m_velocityIterations);
	m_stats.m_velocityIterations = impl.m_contacts.empty() ? 0 : btFemSolveContactVelocities(impl.m_bodies, impl.m_contacts, s.m_velocityIterations);
	impl.m_warm.store(impl.m_bodies, impl.m_contacts, std::clamp(s.m_warmStartFactor, 0.0, 1.0));
	impl.recordContactNodes();
	impl.writeBack();
	for (auto& entry : impl.m_cache) entry.second.m_hasStart = false;

	m_stats.m_seconds = secondsSince(start);
	m_stats.m_detectSeconds = detectSeconds;
	m_stats.m_solveSeconds = m_stats.m_seconds - detectSeconds;
}
