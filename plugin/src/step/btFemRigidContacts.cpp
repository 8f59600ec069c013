// The contacts of a dynamic rigid body that moves with the FEM contact solve against static and
// kinematic objects (the ground), solved in that same solve.
//
// Bullet integrates every dynamic rigid body before the FEM step, its contacts with the ground
// included; the contact solve then moves the body again as six unknowns, pulled towards Bullet's
// pose by its inertia. Left to Bullet, the ground's response is computed for a body that is not
// yet pushed by the FEM bodies, and the solve's push then acts without any ground: a box pushed
// below its centre of mass tipped in the solve, and Bullet's next contact answered with the
// opposite spin (the box sank 1.8 cm into the plane). Barriers on its corners in the solve alone
// held the corners against the ground but left Bullet's ground impulse in the velocity as well,
// counted twice. So both go together: for every pair the solve takes, the impulses Bullet's
// solver applied through that pair's contact points this substep are taken back out of the
// body's velocity and pose, and the pair enters the solve as barriers on the body's corners
// (btFemRigidCorner.h), with lagged friction. The body's other contacts (other dynamic bodies,
// joints, concave shapes) stay Bullet's.

#include "btFemConvert.h"
#include "btFemSubstep.h"
#include "contact/btFemContactPrimitive.h"
#include "contact/btFemRigidCorner.h"

#include <BulletCollision/BroadphaseCollision/btBroadphaseInterface.h>
#include <BulletCollision/BroadphaseCollision/btDispatcher.h>
#include <BulletCollision/BroadphaseCollision/btOverlappingPairCache.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>
#include <BulletDynamics/Dynamics/btDiscreteDynamicsWorld.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace
{
using Vector6 = Eigen::Matrix<double, 6, 1>;

/// Whether rb's contact with `other` can be a term of the solve: a static or kinematic object
/// (fixed geometry there) with a convex signed distance (the corner step bound needs convexity).
bool solvable(const btFemStepContext& ctx, const btRigidBody& rb, const btCollisionObject* other)
{
	if (ctx.kinematicStart(other)) return false;  // it moves in the solve: the corner terms take the other object as fixed
	if (!other || other == &rb || btFemBody::upcast(other) || !other->isStaticOrKinematicObject()) return false;
	if (!other->hasContactResponse() || !other->getCollisionShape()) return false;
	if (!rb.checkCollideWith(other) || !other->checkCollideWith(&rb)) return false;
	return !other->getCollisionShape()->isCompound() && btFemHasSignedDistance(other->getCollisionShape());
}

}  // namespace

std::vector<const btCollisionObject*> btFemRigidNeighbours(btDiscreteDynamicsWorld& world, const btRigidBody& rb)
{
	std::vector<const btCollisionObject*> out;
	btOverlappingPairCache* cache = world.getBroadphase()->getOverlappingPairCache();
	const int numPairs = cache->getNumOverlappingPairs();
	btBroadphasePair* array = numPairs > 0 ? cache->getOverlappingPairArrayPtr() : nullptr;
	for (int p = 0; p < numPairs; ++p)
	{
		const btCollisionObject* o0 = static_cast<btCollisionObject*>(array[p].m_pProxy0->m_clientObject);
		const btCollisionObject* o1 = static_cast<btCollisionObject*>(array[p].m_pProxy1->m_clientObject);
		if (o0 == &rb) out.push_back(o1);
		if (o1 == &rb) out.push_back(o0);
	}
	btDispatcher* dispatcher = world.getDispatcher();
	for (int m = 0; m < dispatcher->getNumManifolds(); ++m)
	{
		const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
		if (manifold->getBody0() == &rb) out.push_back(manifold->getBody1());
		if (manifold->getBody1() == &rb) out.push_back(manifold->getBody0());
	}
	std::sort(out.begin(), out.end(), [](const btCollisionObject* a, const btCollisionObject* b) { return a->getWorldArrayIndex() < b->getWorldArrayIndex(); });
	out.erase(std::unique(out.begin(), out.end()), out.end());
	return out;
}

namespace
{
std::vector<const btCollisionObject*> neighbours(btDiscreteDynamicsWorld& world, const btRigidBody& rb) { return btFemRigidNeighbours(world, rb); }

/// The velocity change (linear, angular) Bullet's constraint solver gave rb this substep through
/// its contact points with `other`: each point's normal and friction impulses (the solver writes
/// them back to the manifold), at the point's arm from the centre of mass at the solve (rb's
/// pose at the start of the substep).
Vector6 bulletContactChange(btDiscreteDynamicsWorld& world, const btRigidBody& rb, const btCollisionObject* other, const btTransform& start)
{
	const bool twoDirections = (world.getSolverInfo().m_solverMode & SOLVER_USE_2_FRICTION_DIRECTIONS) != 0;
	const btMatrix3x3& R = start.getBasis();
	const btMatrix3x3 invInertia = R.scaled(rb.getInvInertiaDiagLocal()) * R.transpose();
	btVector3 dv(0, 0, 0), dw(0, 0, 0);
	btDispatcher* dispatcher = world.getDispatcher();
	for (int m = 0; m < dispatcher->getNumManifolds(); ++m)
	{
		const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
		btScalar sign;
		if (manifold->getBody0() == &rb && manifold->getBody1() == other)
			sign = 1;  // the normal on B points from B to A: +impulse on A
		else if (manifold->getBody1() == &rb && manifold->getBody0() == other)
			sign = -1;
		else
			continue;
		for (int k = 0; k < manifold->getNumContacts(); ++k)
		{
			const btManifoldPoint& cp = manifold->getContactPoint(k);
			if (cp.getDistance() > manifold->getContactProcessingThreshold()) continue;  // not in the solver this substep
			btVector3 impulse = cp.m_normalWorldOnB * cp.m_appliedImpulse + cp.m_lateralFrictionDir1 * cp.m_appliedImpulseLateral1;
			if (twoDirections) impulse += cp.m_lateralFrictionDir2 * cp.m_appliedImpulseLateral2;
			impulse *= sign;
			const btVector3 arm = (sign > 0 ? cp.getPositionWorldOnA() : cp.getPositionWorldOnB()) - start.getOrigin();
			dv += impulse * rb.getInvMass() * rb.getLinearFactor();
			dw += (invInertia * arm.cross(impulse)) * rb.getAngularFactor();
		}
	}
	Vector6 change;
	change << toEigen(dv), toEigen(dw);
	return change;
}

btFemRigidPoses* posesOf(btFemStepContext& ctx, const btCollisionObject* o)
{
	for (btFemRigidPoses& poses : ctx.m_rigidPoses)
		if (poses.m_object == o) return &poses;
	return nullptr;
}

/// Corner points of the body's shape in its own frame; the pairs are only solvable with some.
std::vector<btFemRigidCornerPoint> localCorners(const btCollisionShape* shape)
{
	std::vector<btFemRigidCornerPoint> corners;
	btFemRigidCornerPoints(shape, corners);
	return corners;
}
}  // namespace

bool btFemDynamicPairSolvable(const btRigidBody& a, const btRigidBody& b)
{
	for (const btRigidBody* r : {&a, &b})
		if (r->isStaticOrKinematicObject() || !(r->getInvMass() > 0) || !r->hasContactResponse() || !r->getCollisionShape() ||
			!btFemHasSignedDistance(r->getCollisionShape()))
			return false;
	if (&a == &b || !a.checkCollideWith(&b) || !b.checkCollideWith(&a)) return false;
	// Both need points: a shape without (a cylinder, a cone) meets the other's faces with its
	// rim or side, which the other's points alone would not hold; such pairs stay Bullet's.
	return !localCorners(a.getCollisionShape()).empty() && !localCorners(b.getCollisionShape()).empty();
}

namespace
{
/// Takes Bullet's response between two dynamic bodies of a new btFemRigidRigidPair out of both
/// bodies' velocities and poses, and starts both at their substep-start poses: Bullet's poses
/// (its response taken back) may overlap, and the solve must start where the two are apart
/// (the last solve's end). The inertial term still pulls each towards Bullet's pose.
void takeOverDynamicPair(btFemStepContext& ctx, btRigidBody& a, btRigidBody& b)
{
	for (int side = 0; side < 2; ++side)
	{
		btRigidBody& rb = side == 0 ? a : b;
		const btCollisionObject* other = side == 0 ? &b : &a;
		btFemRigidPoses* poses = posesOf(ctx, &rb);
		if (!poses || std::find(poses->m_takenOver.begin(), poses->m_takenOver.end(), other) != poses->m_takenOver.end()) continue;
		// Only once a substep: a later round's call must not undo what a solve did.
		const Vector6 change = bulletContactChange(*ctx.m_world, rb, other, poses->m_start);
		poses->m_takenOver.push_back(other);
		poses->m_linearVelocity -= toBullet(Eigen::Vector3d(change.head<3>()));
		poses->m_angularVelocity -= toBullet(Eigen::Vector3d(change.tail<3>()));
		poses->m_bullet = btFemDisplaceRigid(poses->m_bullet, Vector6(-ctx.m_h * change));
		poses->m_fromStart = true;
		poses->m_limited = poses->m_start;
		rb.setWorldTransform(poses->m_limited);
		rb.setInterpolationWorldTransform(poses->m_limited);
		if (rb.getMotionState()) rb.getMotionState()->setWorldTransform(poses->m_limited);
		rb.setLinearVelocity(poses->m_linearVelocity);
		rb.setAngularVelocity(poses->m_angularVelocity);
	}
}

/// Pairs of dynamic rigid bodies of ctx.m_rigids that touch (btFemRigidRigidPair), Bullet's
/// response to each taken over. True when one is new this substep.
bool takeOverDynamicPairs(btFemStepContext& ctx)
{
	ctx.m_rigidRigidPairs.clear();
	double dhat = std::numeric_limits<double>::infinity();
	for (const btFemStepPair& pair : ctx.m_pairs) dhat = std::min(dhat, pair.m_dhat);
	if (!std::isfinite(dhat)) dhat = ctx.m_settings->m_distance > 0 ? ctx.m_settings->m_distance : 1e-3;
	std::map<const btCollisionObject*, int> index;
	for (size_t r = 0; r < ctx.m_rigids.size(); ++r) index[ctx.m_rigids[r].m_object] = int(r);
	bool grew = false;
	for (size_t r = 0; r < ctx.m_rigids.size(); ++r)
	{
		const btFemStepRigid& rigid = ctx.m_rigids[r];
		if (!rigid.m_dynamic || !rigid.m_rigid) continue;
		for (const btCollisionObject* other : neighbours(*ctx.m_world, *rigid.m_rigid))
		{
			auto at = index.find(other);
			if (at == index.end() || at->second <= int(r)) continue;  // each pair once, from its lower index
			const btFemStepRigid& o = ctx.m_rigids[size_t(at->second)];
			if (!o.m_dynamic || !o.m_rigid || !btFemDynamicPairSolvable(*rigid.m_rigid, *o.m_rigid)) continue;
			btFemRigidRigidPair pair;
			pair.m_a = int(r);
			pair.m_b = at->second;
			pair.m_dhat = dhat;
			pair.m_friction = std::min(10.0, double(rigid.m_rigid->getFriction()) * double(o.m_rigid->getFriction()));
			ctx.m_rigidRigidPairs.push_back(pair);
			btFemRigidPoses* pa = posesOf(ctx, rigid.m_object);
			const bool isNew = !pa || std::find(pa->m_takenOver.begin(), pa->m_takenOver.end(), other) == pa->m_takenOver.end();
			if (isNew) grew = true;
			takeOverDynamicPair(ctx, *rigid.m_rigid, *o.m_rigid);
		}
	}
	return grew;
}
}  // namespace

bool btFemTakeOverRigidContacts(btFemStepContext& ctx)
{
	ctx.m_rigidPairs.clear();
	ctx.m_rigidRigidPairs.clear();
	if (!ctx.m_settings->m_rigidContact) return false;
	bool grew = false;
	for (size_t r = 0; r < ctx.m_rigids.size(); ++r)
	{
		const btFemStepRigid& rigid = ctx.m_rigids[r];
		btFemRigidPoses* poses = posesOf(ctx, rigid.m_object);
		if (!rigid.m_dynamic || !rigid.m_rigid || !poses || !rigid.m_rigid->isActive() || localCorners(rigid.m_object->getCollisionShape()).empty()) continue;
		btRigidBody& rb = *rigid.m_rigid;
		double dhat = std::numeric_limits<double>::infinity();
		for (const btFemStepPair& pair : ctx.m_pairs)
			if (pair.m_rigid == int(r)) dhat = std::min(dhat, pair.m_dhat);
		if (!std::isfinite(dhat)) continue;
		std::vector<const btCollisionObject*> added;
		for (const btCollisionObject* other : neighbours(*ctx.m_world, rb))
		{
			if (!solvable(ctx, rb, other)) continue;
			btFemRigidPair pair;
			pair.m_rigid = int(r);
			pair.m_other = other;
			pair.m_dhat = dhat;
			pair.m_friction = std::min(10.0, double(rb.getFriction()) * double(other->getFriction()));
			ctx.m_rigidPairs.push_back(pair);
			if (std::find(poses->m_takenOver.begin(), poses->m_takenOver.end(), other) == poses->m_takenOver.end()) added.push_back(other);
		}
		if (added.empty()) continue;
		grew = true;
		// Bullet's response to the new pairs out of its velocity, and out of its pose with it.
		Vector6 change = Vector6::Zero();
		for (const btCollisionObject* other : added)
		{
			change += bulletContactChange(*ctx.m_world, rb, other, poses->m_start);
			poses->m_takenOver.push_back(other);
		}
		poses->m_linearVelocity -= toBullet(Eigen::Vector3d(change.head<3>()));
		poses->m_angularVelocity -= toBullet(Eigen::Vector3d(change.tail<3>()));
		poses->m_bullet = btFemDisplaceRigid(poses->m_bullet, Vector6(-ctx.m_h * change));
		poses->m_limited = poses->m_fromStart ? poses->m_start : btFemLimitRigidPose(ctx, rb, poses->m_start, poses->m_bullet);
		rb.setWorldTransform(poses->m_limited);
		rb.setInterpolationWorldTransform(poses->m_limited);
		if (rb.getMotionState()) rb.getMotionState()->setWorldTransform(poses->m_limited);
		rb.setLinearVelocity(poses->m_linearVelocity);
		rb.setAngularVelocity(poses->m_angularVelocity);
	}
	// Last: a body of a dynamic pair starts the solve at its substep-start pose, whatever the
	// static pairs above limited it to.
	grew = takeOverDynamicPairs(ctx) || grew;
	return grew;
}

double btFemRigidPairMotionBound(const btFemStepContext& ctx, const btRigidBody& rb, const btTransform& T0, const btTransform& T1, Eigen::Vector3d& normal)
{
	double alpha = 1;
	std::vector<btFemRigidCornerPoint> corners;
	for (const btFemRigidPair& pair : ctx.m_rigidPairs)
	{
		if (ctx.m_rigids[size_t(pair.m_rigid)].m_object != &rb) continue;
		if (corners.empty()) corners = localCorners(rb.getCollisionShape());
		for (const btFemRigidCornerPoint& corner : corners)
		{
			const double offset = btFemRigidCornerOffset(pair, T0, corner);
			const double bound = btFemRigidCornerMotionBound(pair, T0, T1, corner.m_local, offset, ctx.m_settings->m_ccdKeep);
			if (bound >= alpha) continue;
			alpha = bound;
			btFemRigidDistance d;
			Eigen::Vector3d point;
			if (btFemRigidCornerDistance(pair, T1, corner.m_local, offset, d, point)) normal = d.m_normal;
		}
	}
	return alpha;
}
