#include "BulletFEM/btFemRigidObstacle.h"

#include "contact/btFemRigidDistance.h"

#include <BulletCollision/CollisionDispatch/btCollisionObject.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletFEM/btFemError.h>

#include <algorithm>
#include <cmath>

namespace
{
/// Every leaf shape of `shape` with its world frame (a compound's children, recursively).
template <class Visit>
void forEachLeaf(const btCollisionShape* shape, const btTransform& frame, const Visit& visit)
{
	if (shape->isCompound())
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		for (int i = 0; i < compound->getNumChildShapes(); ++i) forEachLeaf(compound->getChildShape(i), frame * compound->getChildTransform(i), visit);
		return;
	}
	visit(shape, frame);
}

double leafDistance(const btCollisionShape* shape, const btTransform& frame, const Eigen::Vector3d& p)
{
	btFemRigidDistance d;
	if (!btFemRigidSignedDistance(shape, frame, p, d)) return 1e300;  // no inside: checked at construction
	return d.m_distance;
}

/// Golden-section search of the minimum of a convex function over [0, 1]: the parameter and value.
template <class F>
std::pair<double, double> convexMinimum(const F& f)
{
	const double ratio = 0.5 * (std::sqrt(5.0) - 1);
	double lo = 0, hi = 1, x1 = hi - ratio * (hi - lo), x2 = lo + ratio * (hi - lo), f1 = f(x1), f2 = f(x2);
	for (int i = 0; i < 60 && hi - lo > 1e-12; ++i)
	{
		if (f1 < f2)
			hi = x2, x2 = x1, f2 = f1, x1 = hi - ratio * (hi - lo), f1 = f(x1);
		else
			lo = x1, x1 = x2, f1 = f2, x2 = lo + ratio * (hi - lo), f2 = f(x2);
	}
	std::pair<double, double> best{0, f(0)};
	for (double t : {1.0, x1, x2})
	{
		const double v = f(t);
		if (v < best.second) best = {t, v};
	}
	return best;
}
}  // namespace

btFemRigidObstacle::btFemRigidObstacle(const btCollisionObject* object, std::string name) : m_object(object), m_name(std::move(name))
{
	if (!object) throw btFemError("btFemRigidObstacle '" + m_name + "': null object");
	bool ok = object->getCollisionShape() != nullptr;
	if (ok)
		forEachLeaf(object->getCollisionShape(), btTransform::getIdentity(),
					[&](const btCollisionShape* leaf, const btTransform&) { ok = ok && btFemHasSignedDistance(leaf); });
	if (!ok)
		throw btFemError("btFemRigidObstacle '" + m_name +
						 "': its shape has no inside (a concave triangle mesh?); the guide path needs planes or convex shapes");
}

double btFemRigidObstacle::signedDistance(const Eigen::Vector3d& p) const
{
	double d = 1e300;
	forEachLeaf(m_object->getCollisionShape(), m_object->getWorldTransform(),
				[&](const btCollisionShape* leaf, const btTransform& frame) { d = std::min(d, leafDistance(leaf, frame, p)); });
	return d;
}

bool btFemRigidObstacle::contains(const Eigen::Vector3d& p, double inflation) const { return signedDistance(p) <= inflation; }

bool btFemRigidObstacle::intersectsSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* entry, double inflation) const
{
	double first = 2;
	forEachLeaf(m_object->getCollisionShape(), m_object->getWorldTransform(), [&](const btCollisionShape* leaf, const btTransform& frame) {
		const auto along = [&](double t) { return leafDistance(leaf, frame, a + t * (b - a)) - inflation; };
		const std::pair<double, double> lowest = convexMinimum(along);
		if (lowest.second > 0) return;
		// along(0) > 0 >= along(t*): convexity puts one crossing in (0, t*); bisect it from the free side.
		double lo = 0, hi = lowest.first;
		if (along(0) <= 0) hi = 0;
		for (int i = 0; i < 60 && hi - lo > 1e-12; ++i)
		{
			const double mid = 0.5 * (lo + hi);
			(along(mid) > 0 ? lo : hi) = mid;
		}
		first = std::min(first, lo);
	});
	if (first > 1) return false;
	if (entry) *entry = first;
	return true;
}
