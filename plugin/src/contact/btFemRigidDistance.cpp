#include "btFemRigidDistance.h"
#include "btFemConvert.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConcaveShape.h>
#include <BulletCollision/CollisionShapes/btConvexShape.h>
#include <BulletCollision/CollisionShapes/btPolyhedralConvexShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletCollision/CollisionShapes/btTriangleCallback.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpa2.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace
{
struct Frame
{
	Eigen::Matrix3d m_basis;
	Eigen::Vector3d m_origin;
	explicit Frame(const btTransform& t)
	{
		for (int r = 0; r < 3; ++r)
			for (int c = 0; c < 3; ++c) m_basis(r, c) = t.getBasis()[r][c];
		m_origin = toEigen(t.getOrigin());
	}
	Eigen::Vector3d toLocal(const Eigen::Vector3d& p) const { return m_basis.transpose() * (p - m_origin); }
	Eigen::Vector3d toWorld(const Eigen::Vector3d& p) const { return m_basis * p + m_origin; }
};

/// Box of half extents e centred at the origin (local frame).
void boxDistance(const Eigen::Vector3d& e, const Eigen::Vector3d& p, btFemRigidDistance& out)
{
	const Eigen::Vector3d q = p.cwiseAbs() - e;
	if (q.maxCoeff() > 0)
	{
		const Eigen::Vector3d clamped = p.cwiseMax(-e).cwiseMin(e);
		const Eigen::Vector3d d = p - clamped;
		out.m_distance = d.norm();
		out.m_normal = d / out.m_distance;
		out.m_closest = clamped;
		return;
	}
	int axis = 0;
	q.maxCoeff(&axis);  // inside: leave through the nearest face
	out.m_distance = q[axis];
	out.m_normal = Eigen::Vector3d::Zero();
	out.m_normal[axis] = p[axis] >= 0 ? 1 : -1;
	out.m_closest = p;
	out.m_closest[axis] = out.m_normal[axis] * e[axis];
}

void sphereDistance(double r, const Eigen::Vector3d& centre, const Eigen::Vector3d& p, btFemRigidDistance& out)
{
	const Eigen::Vector3d d = p - centre;
	const double len = d.norm();
	out.m_normal = len > 0 ? Eigen::Vector3d(d / len) : Eigen::Vector3d::UnitZ();
	out.m_distance = len - r;
	out.m_closest = centre + r * out.m_normal;
}

void capsuleDistance(const btCapsuleShape& capsule, const Eigen::Vector3d& p, btFemRigidDistance& out)
{
	const int axis = capsule.getUpAxis();
	const double half = capsule.getHalfHeight();
	Eigen::Vector3d centre = Eigen::Vector3d::Zero();
	centre[axis] = std::clamp(p[axis], -half, half);
	sphereDistance(capsule.getRadius(), centre, p, out);
}

bool gjkDistance(const btConvexShape& shape, const Eigen::Vector3d& p, btFemRigidDistance& out)
{
	btGjkEpaSolver2::sResults res;
	const btScalar d = btGjkEpaSolver2::SignedDistance(toBullet(p), 0, &shape, btTransform::getIdentity(), res);
	if (d == SIMD_INFINITY) return false;
	out.m_closest = toEigen(res.witnesses[0]);
	Eigen::Vector3d n = toEigen(res.normal);
	if (d < 0) n = out.m_closest - p;  // inside: leave towards the nearest surface point
	const double len = n.norm();
	if (!(len > 0)) return false;
	out.m_normal = n / len;
	out.m_distance = double(d);
	return true;
}

bool localDistance(const btCollisionShape* shape, const Eigen::Vector3d& p, btFemRigidDistance& out)
{
	switch (shape->getShapeType())
	{
		case STATIC_PLANE_PROXYTYPE:
		{
			const btStaticPlaneShape* plane = static_cast<const btStaticPlaneShape*>(shape);
			const Eigen::Vector3d n = toEigen(plane->getPlaneNormal()).normalized();
			out.m_distance = n.dot(p) - double(plane->getPlaneConstant());
			out.m_normal = n;
			out.m_closest = p - out.m_distance * n;
			return true;
		}
		case BOX_SHAPE_PROXYTYPE:
		{
			const btBoxShape* box = static_cast<const btBoxShape*>(shape);
			// Bullet's box keeps its margin inside the half extents; the surface is the full box.
			boxDistance(toEigen(box->getHalfExtentsWithMargin()), p, out);
			return true;
		}
		case SPHERE_SHAPE_PROXYTYPE:
			sphereDistance(static_cast<const btSphereShape*>(shape)->getRadius(), Eigen::Vector3d::Zero(), p, out);
			return true;
		case CAPSULE_SHAPE_PROXYTYPE:
			capsuleDistance(*static_cast<const btCapsuleShape*>(shape), p, out);
			return true;
		default:
			return shape->isConvex() && gjkDistance(*static_cast<const btConvexShape*>(shape), p, out);
	}
}

struct TriangleVisitor : btTriangleCallback
{
	const Frame* m_frame = nullptr;
	const std::function<void(const std::array<Eigen::Vector3d, 3>&, int)>* m_visit = nullptr;
	void processTriangle(btVector3* tri, int partId, int triangleIndex) override
	{
		const std::array<Eigen::Vector3d, 3> world{{m_frame->toWorld(toEigen(tri[0])), m_frame->toWorld(toEigen(tri[1])), m_frame->toWorld(toEigen(tri[2]))}};
		(*m_visit)(world, (partId << 24) ^ triangleIndex);
	}
};
}  // namespace

bool btFemHasSignedDistance(const btCollisionShape* shape)
{
	if (!shape) return false;
	if (shape->isCompound())
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		for (int i = 0; i < compound->getNumChildShapes(); ++i)
			if (btFemHasSignedDistance(compound->getChildShape(i))) return true;
		return false;
	}
	return shape->getShapeType() == STATIC_PLANE_PROXYTYPE || shape->isConvex();
}

bool btFemRigidSignedDistance(const btCollisionShape* shape, const btTransform& frame, const Eigen::Vector3d& p, btFemRigidDistance& out)
{
	if (shape->isCompound())
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		bool found = false;
		for (int i = 0; i < compound->getNumChildShapes(); ++i)
		{
			btFemRigidDistance child;
			if (!btFemRigidSignedDistance(compound->getChildShape(i), frame * compound->getChildTransform(i), p, child)) continue;
			if (!found || child.m_distance < out.m_distance) out = child;
			found = true;
		}
		return found;
	}
	const Frame f(frame);
	btFemRigidDistance local;
	if (!localDistance(shape, f.toLocal(p), local)) return false;
	out.m_distance = local.m_distance;
	out.m_normal = f.m_basis * local.m_normal;
	out.m_closest = f.toWorld(local.m_closest);
	return std::isfinite(out.m_distance);
}

void btFemForEachRigidTriangle(const btCollisionShape* shape, const btTransform& frame, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
							   const std::function<void(const std::array<Eigen::Vector3d, 3>&, int feature)>& visit)
{
	if (shape->isCompound())
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		for (int i = 0; i < compound->getNumChildShapes(); ++i)
			btFemForEachRigidTriangle(compound->getChildShape(i), frame * compound->getChildTransform(i), lo, hi, visit);
		return;
	}
	if (!shape->isConcave() || shape->getShapeType() == STATIC_PLANE_PROXYTYPE) return;
	const Frame f(frame);
	// The query box in the shape's frame: the local bounds of the world box's corners.
	Eigen::Vector3d llo = Eigen::Vector3d::Constant(1e300), lhi = Eigen::Vector3d::Constant(-1e300);
	for (int k = 0; k < 8; ++k)
	{
		const Eigen::Vector3d corner((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
		const Eigen::Vector3d local = f.toLocal(corner);
		llo = llo.cwiseMin(local);
		lhi = lhi.cwiseMax(local);
	}
	TriangleVisitor visitor;
	visitor.m_frame = &f;
	visitor.m_visit = &visit;
	static_cast<const btConcaveShape*>(shape)->processAllTriangles(&visitor, toBullet(llo), toBullet(lhi));
}

void btFemRigidCorners(const btCollisionShape* shape, const btTransform& frame, std::vector<Eigen::Vector3d>& out)
{
	if (shape->isCompound())
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		for (int i = 0; i < compound->getNumChildShapes(); ++i) btFemRigidCorners(compound->getChildShape(i), frame * compound->getChildTransform(i), out);
		return;
	}
	if (!shape->isPolyhedral()) return;
	const btPolyhedralConvexShape* poly = static_cast<const btPolyhedralConvexShape*>(shape);
	if (poly->getNumVertices() > 64) return;  // big hulls are smooth enough for their faces to meet FEM nodes
	const Frame f(frame);
	for (int i = 0; i < poly->getNumVertices(); ++i)
	{
		btVector3 v;
		poly->getVertex(i, v);
		out.push_back(f.toWorld(toEigen(v)));
	}
}
