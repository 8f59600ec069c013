#include "btFemSubstep.h"
#include "btFemBodyAccess.h"
#include "btFemContactCandidates.h"
#include "btFemContactNewton.h"
#include "btFemInversionBarrier.h"
#include "btFemVolumeTerm.h"
#include "btFemStageTimer.h"
#include "btFemConvert.h"
#include "contact/btFemConservativeAdvance.h"
#include "contact/btFemConvexDistance.h"
#include "contact/btFemRigidDistance.h"

#include <BulletCollision/BroadphaseCollision/btBroadphaseInterface.h>
#include <BulletCollision/BroadphaseCollision/btOverlappingPairCache.h>
#include <BulletDynamics/ConstraintSolver/btTypedConstraint.h>
#include <BulletDynamics/Dynamics/btDiscreteDynamicsWorld.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

namespace
{
using Clock = std::chrono::steady_clock;

double bodyDhat(const btFemContactSettings& s, double meanEdge) { return s.m_distance > 0 ? s.m_distance : s.m_distanceRatio * meanEdge; }

/// Bounds of a body over the substep so far: start, its own solution and every Newton iterate.
void sweptBounds(const btFemStepBody& b, double grow, btVector3& lo, btVector3& hi)
{
	const Eigen::Vector3d g = Eigen::Vector3d::Constant(grow) + 1e-6 * (b.m_sweptMax - b.m_sweptMin);
	lo = toBullet(b.m_sweptMin - g);
	hi = toBullet(b.m_sweptMax + g);
}

void growBounds(btFemStepBody& b, const Eigen::VectorXd& x)
{
	for (Eigen::Index i = 0; i < x.size() / 3; ++i)
	{
		b.m_sweptMin = b.m_sweptMin.cwiseMin(x.segment<3>(3 * i));
		b.m_sweptMax = b.m_sweptMax.cwiseMax(x.segment<3>(3 * i));
	}
}

/// The stage rigid object of `object`, added to `rigids` if it is not there yet.
int rigidEntry(btCollisionObject* object, std::vector<btFemStepRigid>& rigids, std::map<const btCollisionObject*, int>& rigidIndex)
{
	auto found = rigidIndex.find(object);
	if (found != rigidIndex.end()) return found->second;
	btFemStepRigid r;
	r.m_object = object;
	r.m_rigid = btRigidBody::upcast(object);
	r.m_dynamic = r.m_rigid && !r.m_rigid->isStaticOrKinematicObject() && r.m_rigid->getInvMass() > 0;
	rigidIndex.emplace(object, int(rigids.size()));
	rigids.push_back(r);
	return int(rigids.size()) - 1;
}

/// Attached bodies always take part in the coupled solve, with their rigid bodies (an attachment
/// is a term of it, btFemAttachmentTerm.h); and every dynamic rigid body joined by a Bullet
/// constraint to a dynamic rigid body of the solve joins it too, so that the joint is solved
/// with the whole load it carries (btFemJointTerm.h), as does every dynamic rigid body touching
/// one (their contact is a term of the solve, btFemRigidRigidTerm.h). Returns the attachments, their m_rigid
/// indices into `rigids`.
std::vector<btFemStepAttachment> addAttachedRigids(btFemStepContext& ctx, std::vector<btFemStepRigid>& rigids,
												   std::map<const btCollisionObject*, int>& rigidIndex)
{
	std::vector<btFemStepAttachment> out;
	for (size_t b = 0; b < ctx.m_bodies.size(); ++b)
		for (const btFemAttachment& a : ctx.m_bodies[b].m_body->getAttachments())
		{
			btFemStepAttachment s;
			s.m_body = int(b);
			s.m_node = a.m_node;
			s.m_rigid = rigidEntry(a.m_rigidBody, rigids, rigidIndex);
			s.m_localPoint = toEigen(a.m_localPoint);
			out.push_back(s);
		}
	const int numConstraints = ctx.m_world->getNumConstraints();
	for (bool grew = true; grew;)
	{
		grew = false;
		// Dynamic rigid bodies touching one of the solve join it (a stack, a box pushed into another).
		if (ctx.m_settings->m_rigidContact)
			for (size_t r = 0; r < rigids.size(); ++r)
			{
				if (!rigids[r].m_dynamic || !rigids[r].m_rigid) continue;
				for (const btCollisionObject* o : btFemRigidNeighbours(*ctx.m_world, *rigids[r].m_rigid))
				{
					const btRigidBody* other = btRigidBody::upcast(o);
					if (!other || rigidIndex.count(o) || btFemBody::upcast(o) || !btFemDynamicPairSolvable(*rigids[r].m_rigid, *other)) continue;
					rigidEntry(const_cast<btCollisionObject*>(o), rigids, rigidIndex);
					grew = true;
				}
			}
		for (int c = 0; c < numConstraints; ++c)
		{
			btTypedConstraint* joint = ctx.m_world->getConstraint(c);
			if (!joint->isEnabled()) continue;
			btRigidBody* ends[2] = {&joint->getRigidBodyA(), &joint->getRigidBodyB()};
			for (int e = 0; e < 2; ++e)
			{
				auto in = rigidIndex.find(ends[e]);
				btRigidBody* other = ends[1 - e];
				if (in == rigidIndex.end() || !rigids[size_t(in->second)].m_dynamic || rigidIndex.count(other)) continue;
				if (other->isStaticOrKinematicObject() || !(other->getInvMass() > 0)) continue;
				rigidEntry(other, rigids, rigidIndex);
				grew = true;
			}
		}
	}
	return out;
}
}  // namespace

void btFemGatherBodies(btFemStepContext& ctx, const std::vector<btFemBody*>& bodies, btFemSurfaceCache& surfaces)
{
	ctx.m_bodies.clear();
	ctx.m_bodies.resize(bodies.size());
	for (size_t i = 0; i < bodies.size(); ++i)
	{
		btFemStepBody& b = ctx.m_bodies[i];
		b.m_body = bodies[i];
		b.m_id = bodies[i]->getId();
		b.m_x0 = bodies[i]->getPositions();
		b.m_v0 = bodies[i]->getVelocities();
		b.m_fixed = &bodies[i]->getFixedFlags();
		std::unique_ptr<btFemBodyContactCache>& cache = surfaces[b.m_id];
		if (!cache)
		{
			cache.reset(new btFemBodyContactCache);
			cache->m_surface.reset(new btFemSurface(bodies[i]->getMesh()));
		}
		b.m_cache = cache.get();
		b.m_surface = cache->m_surface.get();
		b.m_meanEdge = b.m_surface->getMeanEdgeLength();
	}
	// Sorted by stable id: pair and term order, hence every sum, never depends on addresses.
	std::sort(ctx.m_bodies.begin(), ctx.m_bodies.end(), [](const btFemStepBody& a, const btFemStepBody& b) { return a.m_id < b.m_id; });
}

namespace
{
/// Whether a body's own solution is sure to be finite and within Bullet's range, so that skipping
/// it loses no fault (the world checks every body's own solution for those, checkPredictions):
/// no inverted tet (its matrix is then positive definite), and the bound on |dv| keeps every node
/// within BT_LARGE_FLOAT. A huge force fails it, and its body is solved (and found out) alone.
bool ownSolutionIsOrdinary(const btFemStepBody& b, double h)
{
	const btFemImplicitIntegrator& integrator = btFemBodyAccess::integrator(*b.m_body);
	if (!integrator.hasTrend() || b.m_body->getLastStepStats().m_numInvertedTets > 0 || !integrator.getRhs().allFinite()) return false;
	const double reach = b.m_x0.cwiseAbs().maxCoeff() + h * (b.m_v0.cwiseAbs().maxCoeff() + integrator.ownSolutionBound(h));
	return std::isfinite(reach) && reach <= 1e-3 * double(BT_LARGE_FLOAT);
}
}  // namespace

void btFemPredict(btFemStepContext& ctx)
{
	btFemStageTimer timer(ctx.m_stats.m_predictSeconds);
	const double h = ctx.m_h;
	const bool contact = ctx.m_settings && ctx.m_settings->m_enabled && ctx.m_settings->m_startFromTrend;
	for (btFemStepBody& b : ctx.m_bodies)
	{
		btFemBodyAccess::prepareStep(*b.m_body, h, ctx.m_gravity);
		// A body in a lasting contact is solved by the coupled solve, which starts from the trend
		// of its last solutions (closer than its own solution there): its own solve is skipped,
		// and done after all if the broadphase finds it no pair (solveSeparatedBodies).
		b.m_ownSolved = !(contact && b.m_cache->m_solvedInContact && ownSolutionIsOrdinary(b, h));
		btFemBodyAccess::stats(*b.m_body).m_startedFromTrend = !b.m_ownSolved;
		if (b.m_ownSolved)
			btFemBodyAccess::solveUnconstrained(*b.m_body, h);
		else
		{
			btFemBodyAccess::startFromTrend(*b.m_body, h);
			// Where the trend turns a tet beyond m_maxRotationLag, the body's own solve re-linearises
			// there (refineNonlinear) before the coupled solve sees its system: solve it.
			const btFemImplicitIntegrator& integrator = btFemBodyAccess::integrator(*b.m_body);
			const btFemSolverSettings& settings = b.m_body->getSolverSettings();
			const Eigen::VectorXd trend = b.m_x0 + h * (b.m_v0 + integrator.getDeltaV());
			if (integrator.rotationLag(trend, b.m_body->getTetRotations(), settings.m_numThreads) > settings.m_maxRotationLag)
			{
				btFemBodyAccess::solveFromStart(*b.m_body, h);
				b.m_ownSolved = true;
				btFemBodyAccess::stats(*b.m_body).m_startedFromTrend = false;
			}
		}
		const btFemImplicitIntegrator& integrator = btFemBodyAccess::integrator(*b.m_body);
		b.m_matrix = &integrator.getMatrix();
		b.m_rhs = &integrator.getRhs();
		b.m_deltaV = integrator.getDeltaV();
		b.m_guess = integrator.getInitialGuess();
		b.m_x = b.m_x0 + h * (b.m_v0 + b.m_deltaV);
		const btFemSharedSettings& shared = b.m_body->getSharedSettings();
		b.m_stepMass.resize(shared.m_nodeMass.size());
		for (size_t n = 0; n < b.m_stepMass.size(); ++n) b.m_stepMass[n] = (*b.m_fixed)[n] ? 0.0 : shared.stepMass(n, h);
		b.m_sweptMin = b.m_sweptMax = b.m_x0.segment<3>(0);
		growBounds(b, b.m_x0);
		growBounds(b, b.m_x);
	}
}

namespace
{
/// Adds the pairs of the substep's earlier rounds that the broadphase did not find again to
/// `pairs` (whose rigid indices point into `rigids`). The FEM bodies' boxes only grow within a
/// substep, but a dynamic rigid body's box follows the solve's pose, so without this a pair could
/// drop out and come back, and the rounds would not be sure to end; with it every round that
/// repeats the solve has a pair or a body more than the one before, so they end.
void keepEarlierPairs(const btFemStepContext& ctx, std::vector<btFemStepPair>& pairs, std::vector<btFemStepRigid>& rigids,
					  std::map<const btCollisionObject*, int>& rigidIndex)
{
	using Key = std::tuple<int, int, const btCollisionObject*>;
	auto key = [&](const btFemStepPair& p, const std::vector<btFemStepRigid>& in) {
		return Key(p.m_a, p.m_b, p.m_rigid >= 0 ? in[size_t(p.m_rigid)].m_object : nullptr);
	};
	std::set<Key> found;
	for (const btFemStepPair& p : pairs) found.insert(key(p, rigids));
	for (const btFemStepPair& old : ctx.m_pairs)
	{
		if (found.count(key(old, ctx.m_rigids))) continue;
		btFemStepPair kept = old;
		if (old.m_rigid >= 0)
		{
			const btFemStepRigid& was = ctx.m_rigids[size_t(old.m_rigid)];
			auto at = rigidIndex.find(was.m_object);
			if (at == rigidIndex.end())
			{
				btFemStepRigid r;
				r.m_object = was.m_object;
				r.m_rigid = was.m_rigid;
				r.m_dynamic = was.m_dynamic;
				at = rigidIndex.emplace(was.m_object, int(rigids.size())).first;
				rigids.push_back(r);
			}
			kept.m_rigid = at->second;
		}
		pairs.push_back(kept);
	}
}
}  // namespace

bool btFemFindBodyPairs(btFemStepContext& ctx)
{
	const auto start = Clock::now();
	const btFemContactSettings& s = *ctx.m_settings;
	btBroadphaseInterface* broadphase = ctx.m_world->getBroadphase();
	btDispatcher* dispatcher = ctx.m_world->getDispatcher();
	std::map<const btCollisionObject*, int> femIndex;
	for (size_t i = 0; i < ctx.m_bodies.size(); ++i)
	{
		btFemStepBody& b = ctx.m_bodies[i];
		femIndex[b.m_body] = int(i);
		if (!b.m_body->getBroadphaseHandle()) continue;
		btVector3 lo, hi;
		sweptBounds(b, bodyDhat(s, b.m_meanEdge), lo, hi);
		broadphase->setAabb(b.m_body->getBroadphaseHandle(), lo, hi, dispatcher);
	}
	// A dynamic rigid body moves with the contact solve: its box covers where Bullet put it and
	// where the solve has it now (a later round then finds the FEM bodies it was pushed towards).
	double maxDhat = 0;
	for (const btFemStepBody& b : ctx.m_bodies) maxDhat = std::max(maxDhat, bodyDhat(s, b.m_meanEdge));
	for (const btFemRigidPoses& poses : ctx.m_rigidPoses)
	{
		btCollisionObject* o = const_cast<btCollisionObject*>(poses.m_object);  // the world's own object: its broadphase box is ours to set
		if (!o->getBroadphaseHandle() || !o->getCollisionShape()) continue;
		btVector3 lo, hi, lo1, hi1;
		o->getCollisionShape()->getAabb(poses.m_bullet, lo, hi);
		for (const btTransform& T : {poses.m_limited, o->getWorldTransform()})
		{
			o->getCollisionShape()->getAabb(T, lo1, hi1);
			lo.setMin(lo1);
			hi.setMax(hi1);
		}
		const btScalar g = btScalar(maxDhat);
		const btVector3 grow(g, g, g);
		broadphase->setAabb(o->getBroadphaseHandle(), lo - grow, hi + grow, dispatcher);
	}
	// A kinematic body swept through the substep: its box covers where it starts and ends.
	for (const auto& [object, startPose] : ctx.m_kinematicStart)
	{
		btCollisionObject* o = const_cast<btCollisionObject*>(object);
		if (!o->getBroadphaseHandle() || !o->getCollisionShape()) continue;
		btVector3 lo, hi, lo1, hi1;
		o->getCollisionShape()->getAabb(startPose, lo, hi);
		o->getCollisionShape()->getAabb(o->getWorldTransform(), lo1, hi1);
		lo.setMin(lo1);
		hi.setMax(hi1);
		const btScalar g = btScalar(maxDhat);
		broadphase->setAabb(o->getBroadphaseHandle(), lo - btVector3(g, g, g), hi + btVector3(g, g, g), dispatcher);
	}
	broadphase->calculateOverlappingPairs(dispatcher);

	std::vector<btFemStepPair> pairs;
	std::vector<btFemStepRigid> rigids;
	std::map<const btCollisionObject*, int> rigidIndex;
	btOverlappingPairCache* cache = broadphase->getOverlappingPairCache();
	const int numPairs = cache->getNumOverlappingPairs();
	btBroadphasePair* array = numPairs > 0 ? cache->getOverlappingPairArrayPtr() : nullptr;
	for (int p = 0; p < numPairs; ++p)
	{
		btCollisionObject* o0 = static_cast<btCollisionObject*>(array[p].m_pProxy0->m_clientObject);
		btCollisionObject* o1 = static_cast<btCollisionObject*>(array[p].m_pProxy1->m_clientObject);
		auto i0 = femIndex.find(o0), i1 = femIndex.find(o1);
		if (i0 == femIndex.end() && i1 == femIndex.end()) continue;
		if (!o0->hasContactResponse() || !o1->hasContactResponse()) continue;
		if (!o0->checkCollideWith(o1) || !o1->checkCollideWith(o0)) continue;
		if (i0 == femIndex.end()) std::swap(o0, o1), std::swap(i0, i1);
		btFemStepPair pair;
		pair.m_a = i0->second;
		const btFemStepBody& A = ctx.m_bodies[size_t(pair.m_a)];
		if (i1 != femIndex.end())
		{
			pair.m_b = i1->second;
			if (pair.m_b < pair.m_a) std::swap(pair.m_a, pair.m_b);
			pair.m_dhat = bodyDhat(s, std::min(A.m_meanEdge, ctx.m_bodies[size_t(i1->second)].m_meanEdge));
		}
		else
		{
			if (!s.m_rigidContact || btFemBody::upcast(o1) || !o1->getCollisionShape()) continue;  // an FEM body not stepped (isolated)
			pair.m_rigid = rigidEntry(o1, rigids, rigidIndex);
			pair.m_dhat = bodyDhat(s, A.m_meanEdge);
		}
		pair.m_friction = std::min(10.0, double(o0->getFriction()) * double(o1->getFriction()));
		pairs.push_back(pair);
	}
	keepEarlierPairs(ctx, pairs, rigids, rigidIndex);
	std::vector<btFemStepAttachment> attachments = addAttachedRigids(ctx, rigids, rigidIndex);
	// Rigid objects in the order of their world index, pairs by (a, b, rigid): a stable order.
	std::vector<int> order(rigids.size());
	for (size_t i = 0; i < order.size(); ++i) order[i] = int(i);
	std::sort(order.begin(), order.end(), [&](int x, int y) { return rigids[size_t(x)].m_object->getWorldArrayIndex() < rigids[size_t(y)].m_object->getWorldArrayIndex(); });
	std::vector<int> rank(rigids.size());
	ctx.m_rigids.clear();
	for (size_t i = 0; i < order.size(); ++i)
	{
		rank[size_t(order[i])] = int(i);
		ctx.m_rigids.push_back(rigids[size_t(order[i])]);
	}
	for (btFemStepPair& pair : pairs)
		if (pair.m_rigid >= 0) pair.m_rigid = rank[size_t(pair.m_rigid)];
	for (btFemStepAttachment& a : attachments) a.m_rigid = rank[size_t(a.m_rigid)];
	ctx.m_attachments = attachments;
	std::sort(pairs.begin(), pairs.end(), [](const btFemStepPair& x, const btFemStepPair& y) {
		return std::make_tuple(x.m_a, x.m_b, x.m_rigid) < std::make_tuple(y.m_a, y.m_b, y.m_rigid);
	});
	bool grew = false;
	for (const btFemStepPair& pair : pairs)
		for (int b : {pair.m_a, pair.m_b})
			if (b >= 0 && !ctx.m_bodies[size_t(b)].m_inContact)
			{
				ctx.m_bodies[size_t(b)].m_inContact = true;
				grew = true;
			}
	for (const btFemStepAttachment& a : attachments)
		if (!ctx.m_bodies[size_t(a.m_body)].m_inContact)
		{
			ctx.m_bodies[size_t(a.m_body)].m_inContact = true;
			grew = true;
		}
	if (pairs.size() > ctx.m_pairs.size()) grew = true;  // the earlier pairs are kept: it can only grow
	ctx.m_pairs = pairs;
	ctx.m_stats.m_numBodyPairs = int(pairs.size());
	const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
	ctx.m_stats.m_detectSeconds += seconds;
	ctx.m_stats.m_pairSeconds += seconds;
	return grew;
}

namespace
{
/// How much deeper (m) a node already inside a rigid shape may end a substep: the round-off of
/// Bullet's float poses (1e-7 relative at 1 m), so that sliding along a face is not stopped.
constexpr double kInsideTolerance = 1e-7;

/// How far along [0, 1] of the rigid motion `from -> to` node position p stays clear.
double rigidMotionBound(const btCollisionShape* shape, const btTransform& from, const btTransform& to, const Eigen::Vector3d& p, double keep)
{
	btFemRigidDistance d;
	if (!btFemRigidSignedDistance(shape, from, p, d)) return 1.0;
	if (!(d.m_distance > 0))
	{
		// Touching or inside at the start (an overlapping start, or an earlier substep's bound
		// ending a round-off inside: stress seed 753, 9.4e-7 m in a box that then moved 1.1 mm
		// further in): there is no room to advance in, so the motion may only not take it deeper.
		// 0 makes the caller take the approach along this node's normal out of the motion.
		btFemRigidDistance end;
		if (!btFemRigidSignedDistance(shape, to, p, end)) return 1.0;
		return end.m_distance >= d.m_distance - kInsideTolerance ? 1.0 : 0.0;
	}
	// Lipschitz bound of the distance in t: the shape's points move at most |dc| + |dtheta| r.
	const double r = (p - toEigen(from.getOrigin())).norm() + d.m_distance;
	const btQuaternion dq = to.getRotation() * from.getRotation().inverse();
	const double angle = std::abs(double(dq.getAngleShortestPath()));
	const double lipschitz = toEigen(to.getOrigin() - from.getOrigin()).norm() + angle * r;
	return btFemConservativeAdvance(d.m_distance, lipschitz, keep, [&](double t, double& dist) {
		if (!btFemRigidSignedDistance(shape, btFemInterpolatePose(from, to, t), p, d)) return false;
		dist = d.m_distance;
		return true;
	});
}
}  // namespace

namespace
{
/// The rigid surface against the FEM body's boundary faces at their start positions: how far
/// along the motion T0 -> T1 the shape keeps `keep` of its start distance to every face inside
/// [lo, hi] (a smooth shape would otherwise pass between the nodes). `normal` gets the shape's
/// outward normal towards the limiting face when one limits the motion below `alpha`.
double faceMotionBound(const btFemStepBody& b, const btCollisionShape* shape, const btTransform& T0, const btTransform& T1, const Eigen::Vector3d& lo,
					   const Eigen::Vector3d& hi, double keep, Eigen::Vector3d& normal)
{
	double alpha = 1;
	btVector3 centre;
	btScalar radius;
	shape->getBoundingSphere(centre, radius);
	const double r = double(radius) + double(centre.length());
	const btQuaternion dq = T1.getRotation() * T0.getRotation().inverse();
	const double lipschitz = toEigen(T1.getOrigin() - T0.getOrigin()).norm() + std::abs(double(dq.getAngleShortestPath())) * r;
	if (!(lipschitz > 0)) return 1.0;
	for (const btFemTetMesh::Triangle& t : b.m_surface->getTriangles())
	{
		const std::array<Eigen::Vector3d, 3> tri{{b.m_x0.segment<3>(3 * t[0]), b.m_x0.segment<3>(3 * t[1]), b.m_x0.segment<3>(3 * t[2])}};
		const Eigen::Vector3d tlo = tri[0].cwiseMin(tri[1]).cwiseMin(tri[2]), thi = tri[0].cwiseMax(tri[1]).cwiseMax(tri[2]);
		if ((thi.array() < lo.array()).any() || (tlo.array() > hi.array()).any()) continue;
		btFemShapeTriangleDistance d;
		if (!btFemShapePartsTriangle(shape, T0, tri, d) || !(d.m_distance > 0)) continue;  // touching at the start: the solve's offset holds it
		if (d.m_distance * (1 - keep) >= lipschitz) continue;  // the whole motion cannot bring it within keep of its distance
		const double bound = btFemConservativeAdvance(d.m_distance, lipschitz, keep, [&](double s, double& dist) {
			btFemShapeTriangleDistance at;
			if (!btFemShapePartsTriangle(shape, btFemInterpolatePose(T0, T1, s), tri, at)) return false;
			dist = at.m_distance;
			return true;
		});
		if (bound >= alpha) continue;
		alpha = bound;
		btFemShapeTriangleDistance end;
		if (btFemShapePartsTriangle(shape, btFemInterpolatePose(T0, T1, bound), tri, end)) normal = -end.m_normal;
	}
	return alpha;
}

/// Smallest rigidMotionBound over the FEM surface nodes near the motion; `normal` gets the
/// outward normal of the rigid shape at the limiting node.
double rigidMotionBound(const btFemStepContext& ctx, const btRigidBody& rb, const btTransform& T0, const btTransform& T1, Eigen::Vector3d& normal)
{
	const btCollisionShape* shape = rb.getCollisionShape();
	btVector3 lo0, hi0, lo1, hi1;
	shape->getAabb(T0, lo0, hi0);
	shape->getAabb(T1, lo1, hi1);
	lo0.setMin(lo1);
	hi0.setMax(hi1);
	double alpha = btFemRigidPairMotionBound(ctx, rb, T0, T1, normal);
	for (const btFemStepBody& b : ctx.m_bodies)
	{
		if (!b.m_body->checkCollideWith(&rb) || !rb.checkCollideWith(b.m_body)) continue;
		const double reach = bodyDhat(*ctx.m_settings, b.m_meanEdge);
		const Eigen::Vector3d lo = toEigen(lo0) - Eigen::Vector3d::Constant(reach), hi = toEigen(hi0) + Eigen::Vector3d::Constant(reach);
		for (int node : b.m_surface->getNodes())
		{
			const Eigen::Vector3d p = b.m_x0.segment<3>(3 * node);
			if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
			const double bound = rigidMotionBound(shape, T0, T1, p, ctx.m_settings->m_ccdKeep);
			if (bound >= alpha) continue;
			alpha = bound;
			btFemRigidDistance d;
			if (btFemRigidSignedDistance(shape, T1, p, d)) normal = d.m_normal;
		}
		alpha = std::min(alpha, faceMotionBound(b, shape, T0, T1, lo, hi, ctx.m_settings->m_ccdKeep, normal));
	}
	return alpha;
}
}  // namespace

btTransform btFemLimitRigidPose(const btFemStepContext& ctx, const btRigidBody& rb, const btTransform& T0, const btTransform& bullet)
{
	if (!rb.getCollisionShape() || !rb.hasContactResponse() || !btFemHasSignedDistance(rb.getCollisionShape())) return bullet;
	btTransform T1 = bullet;
	Eigen::Vector3d normal = Eigen::Vector3d::Zero();
	if (btFemRigidPairMotionBound(ctx, rb, T0, T1, normal) < 1)
	{
		// Towards a static object whose contact the solve took over (the ground): Bullet's
		// translation without its approach along that object's normal, at the start's rotation,
		// i.e. sliding at the start's distances (on a plane exactly). The solve's contact then
		// takes the approach out of the velocity, and its lagged friction sees the start's normal
		// forces, as the FEM nodes' friction does.
		const double towards = std::max(0.0, -toEigen(T1.getOrigin() - T0.getOrigin()).dot(normal));
		T1 = btTransform(T0.getRotation(), T1.getOrigin() + toBullet(towards * normal));
	}
	const double alpha = rigidMotionBound(ctx, rb, T0, T1, normal);
	if (alpha >= 1) return T1;
	// First only take back the part of the translation towards the FEM node that limits it,
	// so the rest of Bullet's motion (sliding, its own contacts' corrections) stays; if that
	// is not enough, the whole motion is cut at the bound.
	const Eigen::Vector3d delta = toEigen(T1.getOrigin() - T0.getOrigin());
	const double towards = std::max(0.0, -delta.dot(normal));
	btTransform T(T1.getRotation(), T1.getOrigin() + toBullet((1 - alpha) * towards * normal));
	Eigen::Vector3d unused;
	const double again = rigidMotionBound(ctx, rb, T0, T, unused);
	if (again < 1) T = btFemInterpolatePose(T0, T, again);
	return T;
}

void btFemLimitRigidMotion(btFemStepContext& ctx, const std::vector<std::pair<btRigidBody*, btTransform>>& start)
{
	if (!ctx.m_settings->m_rigidContact) return;
	for (const auto& [rb, T0] : start)
	{
		btFemRigidPoses poses;
		poses.m_object = rb;
		poses.m_bullet = rb->getWorldTransform();
		poses.m_start = T0;
		poses.m_linearVelocity = rb->getLinearVelocity();
		poses.m_angularVelocity = rb->getAngularVelocity();
		poses.m_limited = btFemLimitRigidPose(ctx, *rb, T0, poses.m_bullet);
		ctx.m_rigidPoses.push_back(poses);
		if (poses.m_limited == poses.m_bullet) continue;
		rb->setWorldTransform(poses.m_limited);
		rb->setInterpolationWorldTransform(poses.m_limited);
		if (rb->getMotionState()) rb->getMotionState()->setWorldTransform(poses.m_limited);
	}
}

bool btFemGuardInversion(btFemStepContext& ctx)
{
	bool marked = false;
	const bool barrier = ctx.m_settings->m_inversionBarrier;
	for (btFemStepBody& b : ctx.m_bodies)
		if (!b.m_inContact && ((barrier && btFemNearInversion(b.m_body->getSharedSettings(), b.m_x0, b.m_x)) || btFemNeedsVolumeSolve(*b.m_body, b.m_x)))
		{
			b.m_inContact = true;
			marked = true;
		}
	return marked;
}

namespace
{
/// Bodies that btFemPredict started from their trend but have no pair now are solved alone after
/// all; returns true if one was (its own motion may reach a body its trend did not).
bool solveSeparatedBodies(btFemStepContext& ctx)
{
	btFemStageTimer timer(ctx.m_stats.m_predictSeconds);
	bool solved = false;
	for (btFemStepBody& b : ctx.m_bodies)
	{
		if (b.m_ownSolved || b.m_inContact) continue;
		btFemBodyAccess::solveFromStart(*b.m_body, ctx.m_h);
		btFemBodyAccess::stats(*b.m_body).m_startedFromTrend = false;
		b.m_ownSolved = true;
		const Eigen::VectorXd& dv = btFemBodyAccess::integrator(*b.m_body).getDeltaV();
		if (!dv.allFinite())
		{
			b.m_inContact = true;  // the coupled solve then solves it from its (finite) trend
			continue;
		}
		b.m_deltaV = dv;
		b.m_x = b.m_x0 + ctx.m_h * (b.m_v0 + b.m_deltaV);
		growBounds(b, b.m_x);
		solved = true;
	}
	return solved;
}
}  // namespace

void btFemSolveContactRounds(btFemStepContext& ctx)
{
	bool again = btFemFindBodyPairs(ctx);
	while (solveSeparatedBodies(ctx)) again = btFemFindBodyPairs(ctx) || again;
	std::vector<Eigen::VectorXd> freeDv(ctx.m_bodies.size());
	for (size_t i = 0; i < ctx.m_bodies.size(); ++i) freeDv[i] = ctx.m_bodies[i].m_deltaV;
	again = btFemGuardInversion(ctx) || again;
	btFemTakeOverRigidContacts(ctx);
	// The rounds go on while the last solve's iterates reached a body or an object that was not in
	// it: stopping earlier would leave that pair out of the barrier, and nothing would keep the
	// pair apart. The set of pairs only grows (keepEarlierPairs), so this ends.
	while (again)
	{
		// A new round restarts from every body's own solution, with the grown set of pairs.
		for (size_t i = 0; i < ctx.m_bodies.size(); ++i)
			if (ctx.m_bodies[i].m_inContact) ctx.m_bodies[i].m_deltaV = freeDv[i];
		ctx.m_stats.m_newtonIterations = ctx.m_stats.m_cgIterations = ctx.m_stats.m_lineSearchCuts = ctx.m_stats.m_candidateSearches = 0;
		btFemSolveContact(ctx);
		++ctx.m_stats.m_rounds;
		again = btFemFindBodyPairs(ctx);  // the iterates' bounds may reach bodies the first sweep did not
		again = btFemTakeOverRigidContacts(ctx) || again;  // or a rigid body pushed towards a new static object
	}
	int inContact = 0;
	for (const btFemStepBody& b : ctx.m_bodies) inContact += b.m_inContact ? 1 : 0;
	ctx.m_stats.m_numBodiesInContact = inContact;
}

void btFemCommit(btFemStepContext& ctx)
{
	for (btFemStepBody& b : ctx.m_bodies)
	{
		btFemBodyAccess::commitStep(*b.m_body, ctx.m_h, b.m_deltaV);
		b.m_cache->m_solvedInContact = b.m_inContact;
	}
}

namespace
{
/// Flags the FEM nodes of a primitive's terms in `held` (per stage body); true if any was not flagged yet.
bool holdPrimitiveNodes(const btFemContactPrimitive& p, std::vector<std::vector<unsigned char>>& held)
{
	bool grew = false;
	auto hold = [&](int body, int node) {
		unsigned char& h = held[size_t(body)][size_t(node)];
		grew = grew || !h;
		h = 1;
	};
	for (int t = 0; t < p.m_numTerms; ++t) hold(p.m_terms[size_t(t)].m_body, p.m_terms[size_t(t)].m_node);
	return grew;
}
}  // namespace

void btFemApplyConstraints(btFemStepContext& ctx)
{
	btFemStageTimer timer(ctx.m_stats.m_constraintSeconds);
	// The volume projection moves every free node of a region, so near a contact it can push a
	// vertex through a face. It holds the nodes in contact; if CCD finds that it would still bring a
	// pair closer than the solve's line search allows, the nodes of those pairs are held too and it
	// projects again (an active set: the volume is restored by the nodes that are free to move).
	const size_t numBodies = ctx.m_bodies.size();
	std::vector<Eigen::VectorXd> x(numBodies), v(numBodies), disp(numBodies);
	std::vector<std::vector<unsigned char>> held(numBodies);
	for (size_t i = 0; i < numBodies; ++i)
	{
		btFemStepBody& b = ctx.m_bodies[i];
		x[i] = b.m_body->getPositions();
		v[i] = b.m_body->getVelocities();
		held[i] = b.m_contactNodes.size() == size_t(b.m_body->getNumNodes()) ? b.m_contactNodes : std::vector<unsigned char>(size_t(b.m_body->getNumNodes()), 0);
	}
	const int kMaxRounds = 6;
	std::vector<btFemContactPrimitive> prims;
	std::vector<int> limiting;
	// The step-metric projection moves interior nodes too; where it keeps reaching new tets near
	// inversion (a crushed, noisy start: stress seed 698) the rounds run out, and the mass metric,
	// which moves only the nodes a region's volume depends on, is tried before a partial projection.
	bool inStepMetric = true;
	const std::vector<std::vector<unsigned char>> contactHeld = held;
	for (int round = 0;; ++round)
	{
		bool moved = false;
		for (size_t i = 0; i < numBodies; ++i)
		{
			btFemStepBody& b = ctx.m_bodies[i];
			disp[i].resize(0);
			if (!b.m_body->isVolumeConstraintEnabled())
			{
				btFemBodyAccess::projectVolume(*b.m_body, nullptr);  // records the volume error
				continue;
			}
			btFemBodyAccess::positions(*b.m_body) = x[i];
			btFemBodyAccess::velocities(*b.m_body) = v[i];
			btFemBodyAccess::projectVolume(*b.m_body, &held[i], inStepMetric);
			disp[i] = b.m_body->getPositions() - x[i];
			moved = moved || disp[i].squaredNorm() > 0;
		}
		if (!moved) return;
		// The projection may flatten a tet through zero volume as well: the nodes of a tet it would
		// squeeze below J = 0.01 (or a tenth of its J) are held like contact nodes. Measured on the
		// stress set: without it a 1.7 kPa bunny had 3-16 tets a substep inverted by the projection
		// alone (seed 114); holding every tet it would squeeze to a tenth left a noisy start 5 % off
		// its volume (seed 74); a floor of 1e-4 or 1e-3 let an inverted start gain 12 % (seed 153).
		std::vector<double> alpha(numBodies, 1.0);
		bool grew = false;
		for (size_t i = 0; i < numBodies; ++i)
		{
			if (!disp[i].size() || !ctx.m_settings->m_inversionBarrier) continue;
			const btFemSharedSettings& shared = ctx.m_bodies[i].m_body->getSharedSettings();
			alpha[i] = btFemInversionStepBound(shared, x[i], disp[i], 0.1 * btFemInversionBarrier::kActivation, &limiting);
			for (int t : limiting)
				for (int node : shared.m_tets[size_t(t)].m_nodes)
					if (!held[i][size_t(node)]) held[i][size_t(node)] = 1, grew = true;
		}
		// Contact CCD over the bodies of the solve (the others touch nothing).
		double contactAlpha = 1;
		if (!ctx.m_pairs.empty())
		{
			std::vector<Eigen::VectorXd> contactDisp(numBodies);
			for (size_t i = 0; i < numBodies; ++i)
			{
				ctx.m_bodies[i].m_x = x[i];
				if (ctx.m_bodies[i].m_inContact) contactDisp[i] = disp[i];
			}
			btFemCandidatesOf(ctx, contactDisp, prims);
			btFemIterateView from{&ctx.m_bodies, &contactDisp, 0.0};
			for (const btFemContactPrimitive& p : prims)
			{
				const double bound = btFemPrimitiveStepBound(ctx, from, p, ctx.m_settings->m_ccdKeep);
				contactAlpha = std::min(contactAlpha, bound);
				if (bound >= 1) continue;
				btFemContactPrimitive evaluated = p;
				if (btFemEvaluatePrimitive(ctx, from, evaluated) && holdPrimitiveNodes(evaluated, held)) grew = true;
			}
		}
		bool limited = false;
		for (size_t i = 0; i < numBodies; ++i)
		{
			if (ctx.m_bodies[i].m_inContact) alpha[i] = std::min(alpha[i], contactAlpha);
			limited = limited || alpha[i] < 1;
		}
		if (!limited) return;
		if (grew && round + 1 < kMaxRounds) continue;
		if (inStepMetric)
		{
			inStepMetric = false;
			held = contactHeld;
			round = -1;
			continue;
		}
		// Out of rounds: the part of the projection CCD allows.
		for (size_t i = 0; i < numBodies; ++i)
		{
			if (!disp[i].size() || alpha[i] >= 1) continue;
			btFemBody& body = *ctx.m_bodies[i].m_body;
			btFemBodyAccess::positions(body) = x[i] + alpha[i] * disp[i];
			btFemBodyAccess::velocities(body) = v[i] + alpha[i] * (body.getVelocities() - v[i]);
			btFemBodyAccess::updateAabb(body);
		}
		return;
	}
}
