#include "btFemConvexDistance.h"
#include "btFemConvert.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btConvexShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

namespace
{
/// A vertex of the GJK simplex of A - T: w = a - T[b].
struct SimplexVertex
{
	Eigen::Vector3d m_w;  ///< point of the Minkowski difference
	Eigen::Vector3d m_a;  ///< its point on A
	int m_b = 0;          ///< its vertex of the triangle
};

struct Simplex
{
	std::array<SimplexVertex, 4> m_v;
	std::array<double, 4> m_lambda{{1, 0, 0, 0}};
	int m_n = 0;
};

/// Replaces the simplex by the smallest subset whose hull holds the point of its hull nearest
/// the origin; `v` gets that point, m_lambda its weights. Brute force over the at most 15
/// subsets: the nearest point lies inside one face, whose affine projection of the origin then
/// has positive weights, and no face with positive weights is nearer (its point is in the hull).
void reduceSimplex(Simplex& s, Eigen::Vector3d& v)
{
	const int n = s.m_n;
	double best = std::numeric_limits<double>::infinity();
	int bestMask = 1;
	std::array<double, 4> bestWeights{{1, 0, 0, 0}};
	for (int mask = 1; mask < (1 << n); ++mask)
	{
		std::array<int, 4> idx{};
		int count = 0;
		for (int i = 0; i < n; ++i)
			if (mask & (1 << i)) idx[size_t(count++)] = i;
		const int k = count - 1;
		std::array<double, 4> w{{1, 0, 0, 0}};
		const Eigen::Vector3d& p0 = s.m_v[size_t(idx[0])].m_w;
		if (k > 0)
		{
			Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
			Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
			std::array<Eigen::Vector3d, 3> e;
			for (int j = 0; j < k; ++j) e[size_t(j)] = s.m_v[size_t(idx[size_t(j + 1)])].m_w - p0;
			double scale = 0;
			for (int i = 0; i < k; ++i)
			{
				rhs[i] = -e[size_t(i)].dot(p0);
				for (int j = 0; j < k; ++j) G(i, j) = e[size_t(i)].dot(e[size_t(j)]);
				scale = std::max(scale, G(i, i));
			}
			// A flat sub-simplex (collinear or coplanar points) has no affine projection of its own:
			// its lower faces cover it.
			const double det = G.determinant();  // the unused rows and columns are the identity's
			const double scaleK = k == 1 ? scale : k == 2 ? scale * scale : scale * scale * scale;  // (std::pow was 2.5 % of a rigid scene's run)
			if (!(std::abs(det) > 1e-12 * scaleK)) continue;
			const Eigen::Vector3d mu = G.inverse() * rhs;
			double sum = 0;
			bool inside = true;
			for (int j = 0; j < k; ++j)
			{
				w[size_t(j + 1)] = mu[j];
				sum += mu[j];
				inside = inside && mu[j] > 0;
			}
			w[0] = 1 - sum;
			if (!inside || !(w[0] > 0)) continue;
		}
		Eigen::Vector3d point = Eigen::Vector3d::Zero();
		for (int j = 0; j < count; ++j) point += w[size_t(j)] * s.m_v[size_t(idx[size_t(j)])].m_w;
		const double d = point.squaredNorm();
		if (d < best)
		{
			best = d;
			bestMask = mask;
			bestWeights = w;
			v = point;
		}
	}
	Simplex kept;
	for (int i = 0; i < n; ++i)
		if (bestMask & (1 << i)) kept.m_v[size_t(kept.m_n++)] = s.m_v[size_t(i)];
	kept.m_lambda = bestWeights;
	s = kept;
}

/// GJK distance of convex set A (its support map) to triangle T. False when they touch.
template <class SupportA>
bool gjk(const SupportA& supportA, const Eigen::Vector3d& insideA, const std::array<Eigen::Vector3d, 3>& T, double margin, btFemShapeTriangleDistance& out)
{
	auto supportT = [&](const Eigen::Vector3d& d) {
		int best = 0;
		for (int j = 1; j < 3; ++j)
			if (T[size_t(j)].dot(d) > T[size_t(best)].dot(d)) best = j;
		return best;
	};
	const Eigen::Vector3d centroid = (T[0] + T[1] + T[2]) / 3;
	Eigen::Vector3d dir = insideA - centroid;
	if (!(dir.squaredNorm() > 0)) dir = Eigen::Vector3d::UnitZ();
	Simplex simplex;
	simplex.m_v[0].m_a = supportA(-dir);
	simplex.m_v[0].m_b = supportT(dir);
	simplex.m_v[0].m_w = simplex.m_v[0].m_a - T[size_t(simplex.m_v[0].m_b)];
	simplex.m_n = 1;
	Eigen::Vector3d v = simplex.m_v[0].m_w;
	double size = 0;
	for (const Eigen::Vector3d& t : T) size = std::max(size, (t - centroid).norm());
	size = std::max(size, (insideA - centroid).norm());
	for (int iteration = 0; iteration < 64; ++iteration)
	{
		const double vv = v.squaredNorm();
		if (!(vv > 1e-28 * size * size)) return false;  // the origin is in A - T: they touch
		SimplexVertex next;
		next.m_a = supportA(-v);
		next.m_b = supportT(v);
		next.m_w = next.m_a - T[size_t(next.m_b)];
		// No support point beyond v's plane by more than round-off: |v| is the distance.
		if (vv - v.dot(next.m_w) <= 1e-13 * vv) break;
		bool repeated = false;
		for (int i = 0; i < simplex.m_n; ++i) repeated = repeated || (simplex.m_v[size_t(i)].m_w - next.m_w).squaredNorm() <= 1e-26 * size * size;
		if (repeated) break;
		simplex.m_v[size_t(simplex.m_n++)] = next;
		reduceSimplex(simplex, v);
		if (simplex.m_n == 4) return false;  // a tetrahedron around the origin
	}
	const double d = v.norm();
	if (!(d > 1e-14 * size)) return false;
	Eigen::Vector3d onA = Eigen::Vector3d::Zero();
	out.m_weights = {{0, 0, 0}};
	for (int i = 0; i < simplex.m_n; ++i)
	{
		onA += simplex.m_lambda[size_t(i)] * simplex.m_v[size_t(i)].m_a;
		out.m_weights[size_t(simplex.m_v[size_t(i)].m_b)] += simplex.m_lambda[size_t(i)];
	}
	out.m_normal = v / d;
	out.m_distance = d - margin;
	out.m_onShape = onA - margin * out.m_normal;
	return true;
}

/// The core of a convex shape in its own frame: its support point in a direction, and the
/// margin around it.
struct LocalCore
{
	enum Kind { Point, Segment, Box, Convex } m_kind = Point;
	int m_axis = 1;                                      ///< Segment: its axis
	Eigen::Vector3d m_extent = Eigen::Vector3d::Zero();  ///< Segment: half length in [m_axis]; Box: half extents
	const btConvexShape* m_convex = nullptr;             ///< Convex: Bullet's support without margin
	double m_margin = 0;

	Eigen::Vector3d support(const Eigen::Vector3d& d) const
	{
		switch (m_kind)
		{
			case Point: return Eigen::Vector3d::Zero();
			case Segment:
			{
				Eigen::Vector3d p = Eigen::Vector3d::Zero();
				p[m_axis] = d[m_axis] >= 0 ? m_extent[m_axis] : -m_extent[m_axis];
				return p;
			}
			case Box: return Eigen::Vector3d(d.x() >= 0 ? m_extent.x() : -m_extent.x(), d.y() >= 0 ? m_extent.y() : -m_extent.y(), d.z() >= 0 ? m_extent.z() : -m_extent.z());
			default: return toEigen(m_convex->localGetSupportingVertexWithoutMargin(toBullet(d)));
		}
	}
};

bool localCore(const btCollisionShape* shape, LocalCore& core)
{
	switch (shape->getShapeType())
	{
		case SPHERE_SHAPE_PROXYTYPE:
			core.m_kind = LocalCore::Point;
			core.m_margin = static_cast<const btSphereShape*>(shape)->getRadius();
			return true;
		case CAPSULE_SHAPE_PROXYTYPE:
		{
			const btCapsuleShape* capsule = static_cast<const btCapsuleShape*>(shape);
			core.m_kind = LocalCore::Segment;
			core.m_margin = capsule->getRadius();
			core.m_axis = capsule->getUpAxis();
			core.m_extent[core.m_axis] = capsule->getHalfHeight();
			return true;
		}
		case BOX_SHAPE_PROXYTYPE:
			// Bullet's box keeps its margin inside the half extents; the surface is the full box.
			core.m_kind = LocalCore::Box;
			core.m_extent = toEigen(static_cast<const btBoxShape*>(shape)->getHalfExtentsWithMargin());
			core.m_margin = 0;
			return true;
		default:
			if (!shape->isConvex()) return false;
			core.m_kind = LocalCore::Convex;
			core.m_convex = static_cast<const btConvexShape*>(shape);
			core.m_margin = core.m_convex->getMargin();
			return true;
	}
}
}  // namespace

bool btFemHasConvexCore(const btCollisionShape* shape) { return shape && shape->isConvex() && !shape->isCompound(); }

bool btFemShapeTriangle(const btCollisionShape* shape, const btTransform& frame, const std::array<Eigen::Vector3d, 3>& tri, btFemShapeTriangleDistance& out)
{
	if (!btFemHasConvexCore(shape)) return false;
	LocalCore core;
	if (!localCore(shape, core)) return false;
	Eigen::Matrix3d R;
	for (int r = 0; r < 3; ++r)
		for (int c = 0; c < 3; ++c) R(r, c) = frame.getBasis()[r][c];
	const Eigen::Vector3d origin = toEigen(frame.getOrigin());
	auto world = [&](const Eigen::Vector3d& d) { return Eigen::Vector3d(R * core.support(R.transpose() * d) + origin); };
	return gjk(world, origin, tri, core.m_margin, out);
}

bool btFemShapePartsTriangle(const btCollisionShape* shape, const btTransform& frame, const std::array<Eigen::Vector3d, 3>& tri, btFemShapeTriangleDistance& out)
{
	if (!shape->isCompound()) return btFemShapeTriangle(shape, frame, tri, out);
	const btCompoundShape* compound = static_cast<const btCompoundShape*>(shape);
	bool found = false;
	for (int i = 0; i < compound->getNumChildShapes(); ++i)
	{
		const btCollisionShape* child = compound->getChildShape(i);
		if (!btFemHasConvexCore(child) && !child->isCompound()) continue;
		btFemShapeTriangleDistance d;
		if (!btFemShapePartsTriangle(child, frame * compound->getChildTransform(i), tri, d)) return false;
		if (!found || d.m_distance < out.m_distance) out = d;
		found = true;
	}
	return found;
}
