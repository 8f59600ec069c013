#include "btFemRigidCorner.h"
#include "btFemConservativeAdvance.h"
#include "btFemContactPrimitive.h"
#include "btFemConvert.h"

#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <algorithm>
#include <cmath>

void btFemRigidCornerPoints(const btCollisionShape* shape, std::vector<btFemRigidCornerPoint>& out)
{
	out.clear();
	if (shape->getShapeType() == SPHERE_SHAPE_PROXYTYPE)
	{
		out.push_back({Eigen::Vector3d::Zero(), double(static_cast<const btSphereShape*>(shape)->getRadius())});
		return;
	}
	if (shape->getShapeType() == CAPSULE_SHAPE_PROXYTYPE)
	{
		const btCapsuleShape* capsule = static_cast<const btCapsuleShape*>(shape);
		Eigen::Vector3d end = Eigen::Vector3d::Zero();
		end[capsule->getUpAxis()] = double(capsule->getHalfHeight());
		out.push_back({end, double(capsule->getRadius())});
		out.push_back({-end, double(capsule->getRadius())});
		return;
	}
	std::vector<Eigen::Vector3d> corners;
	btFemRigidCorners(shape, btTransform::getIdentity(), corners);
	for (const Eigen::Vector3d& c : corners) out.push_back({c, 0.0});
}

double btFemRigidCornerOffset(const btFemRigidPair& pair, const btTransform& start, const btFemRigidCornerPoint& corner)
{
	btFemRigidDistance d;
	const Eigen::Vector3d point = toEigen(start * toBullet(corner.m_local));
	if (!btFemRigidSignedDistance(pair.m_other->getCollisionShape(), pair.m_other->getWorldTransform(), point, d)) return corner.m_radius;
	const double gap = d.m_distance - corner.m_radius;
	return corner.m_radius + (gap <= 0 ? gap - 0.01 * pair.m_dhat : 0.0);
}

bool btFemRigidCornerDistance(const btFemRigidPair& pair, const btTransform& pose, const Eigen::Vector3d& local, double offset,
							  btFemRigidDistance& out, Eigen::Vector3d& point)
{
	point = toEigen(pose * toBullet(local));
	if (!btFemRigidSignedDistance(pair.m_other->getCollisionShape(), pair.m_other->getWorldTransform(), point, out)) return false;
	out.m_distance -= offset;
	return true;
}

double btFemRigidCornerStepBound(double d0, const Eigen::Vector3d& normal, const Eigen::Vector3d& dt, const Eigen::Vector3d& dtheta,
								 const Eigen::Vector3d& arm, double keep)
{
	if (!(d0 > 0)) return 0.0;
	// |R(phi) r - r - phi k x r| <= phi^2 / 2 (1 + phi) |r| for a rotation by phi <= |dtheta|.
	const double phi = dtheta.norm();
	const double q = 0.5 * phi * phi * (1 + phi) * arm.norm();
	const double slope = normal.dot(dt + dtheta.cross(arm));
	const double room = (1 - keep) * d0;  // the bound may fall by this much
	// Smallest alpha > 0 with room + slope alpha - q alpha^2 = 0.
	double alpha;
	if (q > 0)
		alpha = (slope + std::sqrt(slope * slope + 4 * q * room)) / (2 * q);
	else
		alpha = slope >= 0 ? 1.0 : room / -slope;
	return std::min(1.0, std::max(0.0, alpha));
}

double btFemRigidCornerMotionBound(const btFemRigidPair& pair, const btTransform& from, const btTransform& to, const Eigen::Vector3d& local,
								   double offset, double keep)
{
	btFemRigidDistance d;
	Eigen::Vector3d point;
	if (!btFemRigidCornerDistance(pair, from, local, offset, d, point) || !(d.m_distance > 0)) return 1.0;
	// Lipschitz bound of the distance in t: the corner moves at most |dc| + angle |r|.
	const double angle = btFemRotationVector(to.getRotation(), from.getRotation()).norm();
	const double lipschitz = toEigen(to.getOrigin() - from.getOrigin()).norm() + angle * local.norm();
	return btFemConservativeAdvance(d.m_distance, lipschitz, keep, [&](double t, double& dist) {
		if (!btFemRigidCornerDistance(pair, btFemInterpolatePose(from, to, t), local, offset, d, point)) return false;
		dist = d.m_distance;
		return true;
	});
}
