// The solver-independent penetration measure: surface nodes against other bodies' tets.
#include "BulletFEM/btFemPenetration.h"
#include "BulletFEM/btFemBody.h"

#include "btFemContactGeometry.h"
#include "btFemRigidDistance.h"

#include <BulletCollision/BroadphaseCollision/btDbvt.h>
#include <BulletCollision/CollisionDispatch/btCollisionWorld.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/CollisionShapes/btStaticPlaneShape.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpa2.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

namespace
{
Eigen::Vector3d node(const btFemBody& b, int i) { return b.getPositions().segment<3>(3 * i); }
btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
Eigen::Vector3d toEigenP(const btVector3& v) { return Eigen::Vector3d(double(v.x()), double(v.y()), double(v.z())); }

std::vector<int> surfaceNodes(const btFemBody& b)
{
	std::vector<int> nodes;
	for (const auto& t : b.getMesh().getBoundaryTriangles()) nodes.insert(nodes.end(), t.begin(), t.end());
	std::sort(nodes.begin(), nodes.end());
	nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
	return nodes;
}

/// Tets of one body in a btDbvt at the current positions: "is this point inside the body?".
class TetLocator
{
public:
	explicit TetLocator(const btFemBody& body) : m_body(body)
	{
		const auto& tets = body.getMesh().getTets();
		for (size_t e = 0; e < tets.size(); ++e)
		{
			Eigen::Vector3d lo = node(body, tets[e][0]), hi = lo;
			for (int k = 1; k < 4; ++k)
			{
				lo = lo.cwiseMin(node(body, tets[e][size_t(k)]));
				hi = hi.cwiseMax(node(body, tets[e][size_t(k)]));
			}
			const Eigen::Vector3d grow = 1e-6 * (hi - lo) + Eigen::Vector3d::Constant(1e-9);
			m_tree.insert(btDbvtVolume::FromMM(toBullet(lo - grow), toBullet(hi + grow)), reinterpret_cast<void*>(intptr_t(e)));
		}
	}
	bool contains(const Eigen::Vector3d& p) const
	{
		if (!m_tree.m_root) return false;
		struct Query : btDbvt::ICollide
		{
			const TetLocator* m_self;
			Eigen::Vector3d m_p;
			bool m_inside = false;
			void Process(const btDbvtNode* leaf) override
			{
				if (m_inside) return;
				const auto& t = m_self->m_body.getMesh().getTet(int(reinterpret_cast<intptr_t>(leaf->data)));
				const btFemBody& b = m_self->m_body;
				m_inside = btFemPointInTet(m_p, node(b, t[0]), node(b, t[1]), node(b, t[2]), node(b, t[3]));
			}
		} query;
		query.m_self = this;
		query.m_p = p;
		const btVector3 q = toBullet(p);
		m_tree.collideTV(m_tree.m_root, btDbvtVolume::FromMM(q, q), query);
		return query.m_inside;
	}
	/// Distance to the body's boundary surface.
	double surfaceDistance(const Eigen::Vector3d& p) const
	{
		double best = std::numeric_limits<double>::infinity();
		for (const auto& t : m_body.getMesh().getBoundaryTriangles())
			best = std::min(best, (p - btFemClosestPointOnTriangle(p, node(m_body, t[0]), node(m_body, t[1]), node(m_body, t[2]))).norm());
		return best;
	}

private:
	const btFemBody& m_body;
	btDbvt m_tree;
};

void consider(btFemPenetrationResult& r, double depth, const btFemBody* body, int n, const btCollisionObject* other)
{
	++r.m_numPenetratingNodes;
	if (depth <= r.m_depth) return;
	r.m_depth = depth;
	r.m_body = body;
	r.m_node = n;
	r.m_other = other;
	r.m_point = body->getNodePosition(n);
}

bool aabbOverlap(const btFemBody& a, const btFemBody& b)
{
	btVector3 lo0, hi0, lo1, hi1;
	a.getAabb(lo0, hi0);
	b.getAabb(lo1, hi1);
	return lo0.x() <= hi1.x() && lo1.x() <= hi0.x() && lo0.y() <= hi1.y() && lo1.y() <= hi0.y() && lo0.z() <= hi1.z() && lo1.z() <= hi0.z();
}

void femAgainstFem(const std::vector<const btFemBody*>& bodies, btFemPenetrationResult& r)
{
	for (const btFemBody* other : bodies)
	{
		std::unique_ptr<TetLocator> locator;
		for (const btFemBody* body : bodies)
		{
			if (body == other || !aabbOverlap(*body, *other)) continue;
			if (!locator) locator.reset(new TetLocator(*other));
			for (int n : surfaceNodes(*body))
			{
				const Eigen::Vector3d p = node(*body, n);
				if (locator->contains(p)) consider(r, locator->surfaceDistance(p), body, n, other);
			}
		}
	}
}

/// Unit directions spread evenly over the sphere (Fibonacci lattice).
std::vector<Eigen::Vector3d> directions(int n)
{
	std::vector<Eigen::Vector3d> out;
	for (int i = 0; i < n; ++i)
	{
		const double z = 1 - 2 * (i + 0.5) / n, phi = i * M_PI * (3 - std::sqrt(5.0)), s = std::sqrt(1 - z * z);
		out.emplace_back(s * std::cos(phi), s * std::sin(phi), z);
	}
	return out;
}

/// World points on the surface of a convex shape at pose T, about `spacing` apart.
void convexSurfacePoints(const btCollisionShape* shape, const btTransform& T, double spacing, std::vector<Eigen::Vector3d>& out)
{
	auto world = [&](const Eigen::Vector3d& p) { return toEigenP(T * toBullet(p)); };
	auto ball = [&](const Eigen::Vector3d& centre, double r, int axis, int side) {
		const int n = std::max(64, int(4 * M_PI * r * r / (spacing * spacing)));
		for (const Eigen::Vector3d& u : directions(n))
			if (side == 0 || u[axis] * side >= 0) out.push_back(world(centre + r * u));
	};
	switch (shape->getShapeType())
	{
		case SPHERE_SHAPE_PROXYTYPE: ball(Eigen::Vector3d::Zero(), static_cast<const btSphereShape*>(shape)->getRadius(), 2, 0); return;
		case CAPSULE_SHAPE_PROXYTYPE:
		{
			const btCapsuleShape* c = static_cast<const btCapsuleShape*>(shape);
			const int axis = c->getUpAxis();
			const double r = c->getRadius(), half = c->getHalfHeight();
			Eigen::Vector3d top = Eigen::Vector3d::Zero();
			top[axis] = half;
			ball(top, r, axis, 1);
			ball(-top, r, axis, -1);
			const int around = std::max(16, int(2 * M_PI * r / spacing)), along = std::max(2, int(2 * half / spacing) + 1);
			for (int i = 0; i < around; ++i)
				for (int j = 0; j < along; ++j)
				{
					Eigen::Vector3d p = Eigen::Vector3d::Zero();
					p[(axis + 1) % 3] = r * std::cos(2 * M_PI * i / around);
					p[(axis + 2) % 3] = r * std::sin(2 * M_PI * i / around);
					p[axis] = -half + 2 * half * j / (along - 1);
					out.push_back(world(p));
				}
			return;
		}
		case BOX_SHAPE_PROXYTYPE:
		{
			const btVector3 e = static_cast<const btBoxShape*>(shape)->getHalfExtentsWithMargin();
			for (int axis = 0; axis < 3; ++axis)
				for (int side = -1; side <= 1; side += 2)
				{
					const int u = (axis + 1) % 3, v = (axis + 2) % 3;
					const int nu = std::max(2, int(2 * e[u] / spacing) + 1), nv = std::max(2, int(2 * e[v] / spacing) + 1);
					for (int i = 0; i < nu; ++i)
						for (int j = 0; j < nv; ++j)
						{
							Eigen::Vector3d p;
							p[axis] = side * e[axis];
							p[u] = -e[u] + 2 * e[u] * i / (nu - 1);
							p[v] = -e[v] + 2 * e[v] * j / (nv - 1);
							out.push_back(world(p));
						}
				}
			return;
		}
		default:
		{
			// Where a ray from the centre of its box leaves the shape (bisection on the signed distance).
			btVector3 lo, hi;
			shape->getAabb(btTransform::getIdentity(), lo, hi);
			const Eigen::Vector3d centre = toEigenP((lo + hi) * 0.5f);
			const double reach = double((hi - lo).length());
			const int n = std::min(2000, std::max(200, int(M_PI * reach * reach / (spacing * spacing))));
			for (const Eigen::Vector3d& u : directions(n))
			{
				double in = 0, outside = reach;
				for (int k = 0; k < 30; ++k)
				{
					const double mid = 0.5 * (in + outside);
					btFemRigidDistance d;
					if (!btFemRigidSignedDistance(shape, btTransform::getIdentity(), centre + mid * u, d)) return;
					(d.m_distance < 0 ? in : outside) = mid;
				}
				out.push_back(world(centre + in * u));
			}
		}
	}
}

/// The surface points of every convex part of `shape` (a compound's children too).
void rigidSurfacePoints(const btCollisionShape* shape, const btTransform& T, double spacing, std::vector<Eigen::Vector3d>& out)
{
	if (shape->isCompound())
	{
		const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
		for (int i = 0; i < compound->getNumChildShapes(); ++i) rigidSurfacePoints(compound->getChildShape(i), T * compound->getChildTransform(i), spacing, out);
		return;
	}
	if (shape->isConvex()) convexSurfacePoints(shape, T, spacing, out);
}

void rigidAgainstFem(const std::vector<const btFemBody*>& fem, const std::vector<const btCollisionObject*>& rigid, btFemPenetrationResult& r)
{
	for (const btCollisionObject* object : rigid)
	{
		const btCollisionShape* shape = object->getCollisionShape();
		if (!shape->isConvex() && !shape->isCompound()) continue;
		btVector3 rlo, rhi;
		object->getCollisionShape()->getAabb(object->getWorldTransform(), rlo, rhi);
		std::vector<Eigen::Vector3d> points;
		for (const btFemBody* body : fem)
		{
			if (!body->checkCollideWith(object) || !object->checkCollideWith(body)) continue;  // not meant to collide (an attached pair)
			btVector3 lo, hi;
			body->getAabb(lo, hi);
			if (lo.x() > rhi.x() || rlo.x() > hi.x() || lo.y() > rhi.y() || rlo.y() > hi.y() || lo.z() > rhi.z() || rlo.z() > hi.z()) continue;
			if (points.empty())
			{
				btVector3 centre;
				btScalar radius;
				shape->getBoundingSphere(centre, radius);
				rigidSurfacePoints(shape, object->getWorldTransform(), double(radius) / 40, points);
			}
			std::unique_ptr<TetLocator> locator;
			for (const Eigen::Vector3d& p : points)
			{
				if (p.x() < lo.x() || p.y() < lo.y() || p.z() < lo.z() || p.x() > hi.x() || p.y() > hi.y() || p.z() > hi.z()) continue;
				if (!locator) locator.reset(new TetLocator(*body));
				if (!locator->contains(p)) continue;
				++r.m_numPenetratingRigidPoints;
				const double depth = locator->surfaceDistance(p);
				if (depth <= r.m_depth) continue;
				r.m_depth = depth;
				r.m_body = nullptr;
				r.m_node = -1;
				r.m_other = body;
				r.m_rigidInside = object;
				r.m_point = toBullet(p);
			}
		}
	}
}
}  // namespace

btFemPenetrationResult btFemMeasurePenetration(const std::vector<const btFemBody*>& bodies)
{
	btFemPenetrationResult r;
	femAgainstFem(bodies, r);
	return r;
}

btFemPenetrationResult btFemMeasurePenetration(const std::vector<btFemBody*>& bodies)
{
	return btFemMeasurePenetration(std::vector<const btFemBody*>(bodies.begin(), bodies.end()));
}

btFemPenetrationResult btFemMeasurePenetration(const btCollisionWorld& world)
{
	std::vector<const btFemBody*> fem;
	std::vector<const btCollisionObject*> rigid;
	const btCollisionObjectArray& objects = world.getCollisionObjectArray();
	for (int i = 0; i < objects.size(); ++i)
	{
		if (const btFemBody* b = btFemBody::upcast(objects[i]))
			fem.push_back(b);
		else if (objects[i]->getCollisionShape() && objects[i]->hasContactResponse())
			rigid.push_back(objects[i]);
	}
	btFemPenetrationResult r = btFemMeasurePenetration(fem);
	for (const btFemBody* body : fem)
	{
		const std::vector<int> nodes = surfaceNodes(*body);
		for (const btCollisionObject* object : rigid)
		{
			if (!body->checkCollideWith(object) || !object->checkCollideWith(body)) continue;  // not meant to collide (an attached pair)
			const btCollisionShape* shape = object->getCollisionShape();
			const btTransform& T = object->getWorldTransform();
			for (int n : nodes)
			{
				const btVector3 p = body->getNodePosition(n);
				double depth = 0;
				if (shape->getShapeType() == STATIC_PLANE_PROXYTYPE)
				{
					const btStaticPlaneShape* plane = static_cast<const btStaticPlaneShape*>(shape);
					depth = -(double(plane->getPlaneNormal().normalized().dot(T.inverse() * p)) - double(plane->getPlaneConstant()));
				}
				else if (shape->isConvex())
				{
					btGjkEpaSolver2::sResults res;
					const btScalar d = btGjkEpaSolver2::SignedDistance(p, 0, static_cast<const btConvexShape*>(shape), T, res);
					if (d != SIMD_INFINITY) depth = -double(d);
				}
				if (depth > 0) consider(r, depth, body, n, object);
			}
		}
	}
	rigidAgainstFem(fem, rigid, r);
	return r;
}
