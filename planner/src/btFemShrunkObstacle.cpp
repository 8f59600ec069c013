#include "BulletFEM/btFemShrunkObstacle.h"

#include "btFemClosestPoint.h"

#include <BulletFEM/btFemBody.h>
#include <BulletFEM/btFemError.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace
{
Eigen::Vector3d toEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

/// Runs the exact test `F(tet)` on every tet whose (enlarged) bounds the query touches.
template <class F>
struct LeafVisitor : btDbvt::ICollide
{
	F m_test;
	explicit LeafVisitor(F test) : m_test(test) {}
	void Process(const btDbvtNode* leaf) override { m_test(leaf->dataAsInt); }
};
template <class F>
LeafVisitor<F> visitLeaves(F test) { return LeafVisitor<F>(test); }

/// Slab test of the segment a + t d, t in [0, 1], against a box: the t range inside it.
bool segmentBoxRange(const Eigen::Vector3d& a, const Eigen::Vector3d& d, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
					 double& t0, double& t1)
{
	t0 = 0;
	t1 = 1;
	for (int k = 0; k < 3; ++k)
	{
		if (std::abs(d[k]) < 1e-300)
		{
			if (a[k] < lo[k] || a[k] > hi[k]) return false;
			continue;
		}
		double ta = (lo[k] - a[k]) / d[k], tb = (hi[k] - a[k]) / d[k];
		if (ta > tb) std::swap(ta, tb);
		t0 = std::max(t0, ta);
		t1 = std::min(t1, tb);
		if (t0 > t1) return false;
	}
	return true;
}
}  // namespace

btFemShrunkObstacle::btFemShrunkObstacle(const btFemBody& obstacle, const btFemObstacleShrink& shrink)
	: m_name(obstacle.getName()), m_shrink(shrink)
{
	// The shrink map x' = c + A (x - c), A = sum_k (1 - sigma_k) e_k e_k^T, applied in double.
	const Eigen::Vector3d center = toEigen(shrink.m_center);
	Eigen::Matrix3d map = Eigen::Matrix3d::Zero();
	for (int k = 0; k < 3; ++k)
	{
		if (!(shrink.m_shrink[k] >= 0 && shrink.m_shrink[k] < 1))
			throw btFemError("btFemShrunkObstacle '" + m_name + "': shrink fraction " + std::to_string(shrink.m_shrink[k]) + " along axis " +
							 std::to_string(k) + " must be in [0, 1)");
		const Eigen::Vector3d e = toEigen(shrink.m_axes[k]).normalized();
		map += (1 - shrink.m_shrink[k]) * e * e.transpose();
	}
	const Eigen::VectorXd& x = obstacle.getPositions();
	m_nodes.resize(size_t(obstacle.getNumNodes()));
	for (int i = 0; i < obstacle.getNumNodes(); ++i) m_nodes[size_t(i)] = center + map * (x.segment<3>(3 * i) - center);
	std::vector<std::array<int, 4>> tets;
	for (const btFemTetRestData& tet : obstacle.getSharedSettings().m_tets) tets.push_back(tet.m_nodes);
	build(tets);
}

btFemShrunkObstacle::btFemShrunkObstacle(const std::string& name, const std::vector<Eigen::Vector3d>& nodes,
										 const std::vector<std::array<int, 4>>& tets)
	: btFemShrunkObstacle(name, nodes, tets, {})
{
}

btFemShrunkObstacle::btFemShrunkObstacle(const std::string& name, const std::vector<Eigen::Vector3d>& nodes,
										 const std::vector<std::array<int, 4>>& tets, const std::vector<int>& points)
	: m_name(name), m_nodes(nodes), m_points(points)
{
	m_shrink.m_axes[0] = btVector3(1, 0, 0);
	m_shrink.m_axes[1] = btVector3(0, 1, 0);
	m_shrink.m_axes[2] = btVector3(0, 0, 1);
	for (int i : points)
		if (i < 0 || i >= int(nodes.size())) throw btFemError("btFemShrunkObstacle '" + m_name + "': point node " + std::to_string(i) + " out of range");
	std::vector<std::array<int, 4>> proper;
	for (const std::array<int, 4>& n : tets)
	{
		for (int i : n)
			if (i < 0 || i >= int(nodes.size()))
				throw btFemError("btFemShrunkObstacle '" + m_name + "': tet node " + std::to_string(i) + " out of range");
		const Eigen::Vector3d& p = nodes[size_t(n[0])];
		const double volume = std::abs((nodes[size_t(n[1])] - p).cross(nodes[size_t(n[2])] - p).dot(nodes[size_t(n[3])] - p));
		const double size = (nodes[size_t(n[1])] - p).norm() + (nodes[size_t(n[2])] - p).norm() + (nodes[size_t(n[3])] - p).norm();
		if (volume > 1e-12 * size * size * size) proper.push_back(n);
	}
	build(proper);
}

void btFemShrunkObstacle::build(const std::vector<std::array<int, 4>>& tets)
{
	m_aabbMin = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
	m_aabbMax = -m_aabbMin;
	for (const std::array<int, 4>& n : tets)
		for (int i : n)
		{
			m_aabbMin = m_aabbMin.cwiseMin(m_nodes[size_t(i)]);
			m_aabbMax = m_aabbMax.cwiseMax(m_nodes[size_t(i)]);
		}
	for (int i : m_points)
	{
		m_aabbMin = m_aabbMin.cwiseMin(m_nodes[size_t(i)]);
		m_aabbMax = m_aabbMax.cwiseMax(m_nodes[size_t(i)]);
	}
	if (tets.empty() && m_points.empty()) m_aabbMin = m_aabbMax = Eigen::Vector3d::Zero();
	const double scale = std::max(1.0, (m_aabbMax - m_aabbMin).maxCoeff());
	m_tolerance = 1e-12 * scale;
	// Float leaf boxes over double geometry: enlarge them so rounding never hides a tet.
	m_pad = 1e-5 * std::max(scale, std::max(m_aabbMax.cwiseAbs().maxCoeff(), m_aabbMin.cwiseAbs().maxCoeff()));

	m_tets.resize(tets.size());
	m_tetNodes = tets;
	m_tetVolumes.resize(tets.size());
	for (size_t t = 0; t < tets.size(); ++t)
	{
		const std::array<int, 4>& n = tets[t];
		const Eigen::Vector3d p[4] = {m_nodes[size_t(n[0])], m_nodes[size_t(n[1])], m_nodes[size_t(n[2])], m_nodes[size_t(n[3])]};
		m_tetVolumes[t] = std::abs((p[1] - p[0]).cross(p[2] - p[0]).dot(p[3] - p[0])) / 6;
		Eigen::Vector3d lo = p[0], hi = p[0];
		for (int i = 0; i < 4; ++i)
		{
			// Face opposite node i; its normal is turned away from node i, whatever the tet's orientation.
			const Eigen::Vector3d& a = p[(i + 1) % 4];
			const Eigen::Vector3d& b = p[(i + 2) % 4];
			const Eigen::Vector3d& c = p[(i + 3) % 4];
			Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
			if (normal.dot(p[i] - a) > 0) normal = -normal;
			m_tets[t].m_normal[size_t(i)] = normal;
			m_tets[t].m_offset[size_t(i)] = normal.dot(a);
			lo = lo.cwiseMin(p[i]);
			hi = hi.cwiseMax(p[i]);
		}
		const Eigen::Vector3d pad = Eigen::Vector3d::Constant(m_pad);
		// The leaf data is the tet index, read back as dataAsInt (same union).
		m_tree.insert(btDbvtVolume::FromMM(toBullet(lo - pad), toBullet(hi + pad)), reinterpret_cast<void*>(t));
	}
	for (size_t i = 0; i < m_points.size(); ++i)
	{
		const Eigen::Vector3d& x = m_nodes[size_t(m_points[i])];
		const Eigen::Vector3d pad = Eigen::Vector3d::Constant(m_pad);
		m_tree.insert(btDbvtVolume::FromMM(toBullet(x - pad), toBullet(x + pad)), reinterpret_cast<void*>(m_tets.size() + i));
	}
	// No optimizeTopDown(): its bottom-up phase is cubic in the leaves per 128 block and cost more
	// than every query of a plan; the incremental inserts give a good enough tree.
}

btFemShrunkObstacle::~btFemShrunkObstacle() = default;

void btFemShrunkObstacle::getAabb(btVector3& aabbMin, btVector3& aabbMax) const
{
	aabbMin = toBullet(m_aabbMin);
	aabbMax = toBullet(m_aabbMax);
}

double btFemShrunkObstacle::getVolume() const
{
	double volume = 0;
	for (double v : m_tetVolumes) volume += v;
	return volume;
}

bool btFemShrunkObstacle::tetContains(int tet, const Eigen::Vector3d& p, double slack) const
{
	const TetPlanes& planes = m_tets[size_t(tet)];
	for (int i = 0; i < 4; ++i)
		if (planes.m_normal[size_t(i)].dot(p) > planes.m_offset[size_t(i)] + slack) return false;
	return true;
}

bool btFemShrunkObstacle::tetClipSegment(int tet, const Eigen::Vector3d& a, const Eigen::Vector3d& d, double slack, double& t0) const
{
	// The segment part inside a convex tet is the intersection of the four half-space t ranges.
	const TetPlanes& planes = m_tets[size_t(tet)];
	double lo = 0, hi = 1;
	for (int i = 0; i < 4; ++i)
	{
		const double room = planes.m_offset[size_t(i)] + slack - planes.m_normal[size_t(i)].dot(a);
		const double rate = planes.m_normal[size_t(i)].dot(d);
		if (std::abs(rate) < 1e-300)
		{
			if (room < 0) return false;
			continue;
		}
		const double t = room / rate;
		if (rate > 0) hi = std::min(hi, t);
		else lo = std::max(lo, t);
		if (lo > hi) return false;
	}
	t0 = lo;
	return true;
}

double btFemShrunkObstacle::tetDistance(int tet, const Eigen::Vector3d& p) const
{
	if (tetContains(tet, p, m_tolerance)) return 0;
	const std::array<int, 4>& n = m_tetNodes[size_t(tet)];
	double best = std::numeric_limits<double>::infinity();
	for (int i = 0; i < 4; ++i)
	{
		const Eigen::Vector3d& a = m_nodes[size_t(n[size_t((i + 1) % 4)])];
		const Eigen::Vector3d& b = m_nodes[size_t(n[size_t((i + 2) % 4)])];
		const Eigen::Vector3d& c = m_nodes[size_t(n[size_t((i + 3) % 4)])];
		best = std::min(best, (btFemClosestOnTriangle(p, a, b, c) - p).squaredNorm());
	}
	return std::sqrt(best);
}

double btFemShrunkObstacle::tetSegmentDistance(int tet, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const
{
	double t0;
	if (tetClipSegment(tet, a, b - a, m_tolerance, t0)) return 0;
	const std::array<int, 4>& n = m_tetNodes[size_t(tet)];
	double best = std::numeric_limits<double>::infinity();
	for (int i = 0; i < 4; ++i)
		best = std::min(best, btFemSegmentTriangleDistanceSqNoCrossing(a, b, m_nodes[size_t(n[size_t((i + 1) % 4)])], m_nodes[size_t(n[size_t((i + 2) % 4)])],
																	   m_nodes[size_t(n[size_t((i + 3) % 4)])]));
	return std::sqrt(best);
}

double btFemShrunkObstacle::leafSegmentDistance(int leaf, const Eigen::Vector3d& a, const Eigen::Vector3d& b) const
{
	if (leaf < int(m_tets.size())) return tetSegmentDistance(leaf, a, b);
	const Eigen::Vector3d& x = m_nodes[size_t(m_points[size_t(leaf) - m_tets.size()])];
	return std::sqrt(btFemSegmentSegmentDistanceSq(a, b, x, x));
}

bool btFemShrunkObstacle::contains(const Eigen::Vector3d& p, double inflation) const
{
	const double slack = m_tolerance + std::max(0.0, inflation);
	if (m_tets.empty() && m_points.empty()) return false;
	if ((p.array() < m_aabbMin.array() - slack).any() || (p.array() > m_aabbMax.array() + slack).any()) return false;
	bool inside = false;
	auto visitor = visitLeaves([&](int leaf) {
		if (inside) return;
		if (leaf >= int(m_tets.size())) inside = (m_nodes[size_t(m_points[size_t(leaf) - m_tets.size()])] - p).norm() <= slack;
		else if (leaf < m_numCentreSpaceTets) inside = tetContains(leaf, p, m_tolerance);
		else inside = inflation > 0 ? tetDistance(leaf, p) <= slack : tetContains(leaf, p, slack);
	});
	const Eigen::Vector3d grow = Eigen::Vector3d::Constant(std::max(0.0, inflation) + m_pad);
	m_tree.collideTV(m_tree.m_root, btDbvtVolume::FromMM(toBullet(p - grow), toBullet(p + grow)), visitor);
	return inside;
}

bool btFemShrunkObstacle::intersectsSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* entry, double inflation) const
{
	if (m_tets.empty() && m_points.empty()) return false;
	if (inflation > 0) return intersectsInflated(a, b, entry, inflation);
	const double slack = m_tolerance;
	const Eigen::Vector3d d = b - a;
	double boxIn, boxOut;
	const Eigen::Vector3d tol = Eigen::Vector3d::Constant(slack);
	if (!segmentBoxRange(a, d, m_aabbMin - tol, m_aabbMax + tol, boxIn, boxOut)) return false;
	bool hit = false;
	double first = 2;
	auto visitor = visitLeaves([&](int leaf) {
		double t;
		if ((hit && !entry) || leaf >= int(m_tets.size()) || !tetClipSegment(leaf, a, d, slack, t)) return;
		hit = true;
		first = std::min(first, t);
	});
	const Eigen::Vector3d from = a + boxIn * d, to = a + boxOut * d;
	if ((to - from).norm() <= 1e-12 * std::max(1.0, from.norm()))
		m_tree.collideTV(m_tree.m_root, btDbvtVolume::FromMM(toBullet(from.cwiseMin(to)), toBullet(from.cwiseMax(to))), visitor);
	else
		btDbvt::rayTest(m_tree.m_root, toBullet(from), toBullet(to), visitor);
	if (hit && entry) *entry = first;
	return hit;
}

bool btFemShrunkObstacle::intersectsInflated(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* entry, double inflation) const
{
	// The capsule of radius `inflation` about the segment against every tet and point whose box its
	// box touches, by exact distance. The entry is the shortest prefix that comes that close
	// (bisection: a prefix's distance only falls as it grows).
	const double slack = m_tolerance + inflation;
	const Eigen::Vector3d tol = Eigen::Vector3d::Constant(slack);
	double boxIn, boxOut;
	if (!segmentBoxRange(a, b - a, m_aabbMin - tol, m_aabbMax + tol, boxIn, boxOut)) return false;
	std::vector<int> hits;
	double firstCentre = 2;
	auto visitor = visitLeaves([&](int leaf) {
		if ((!hits.empty() && !entry)) return;
		if (leaf < m_numCentreSpaceTets)
		{
			double t;
			if (!tetClipSegment(leaf, a, b - a, m_tolerance, t)) return;
			firstCentre = std::min(firstCentre, t);
			hits.push_back(leaf);
		}
		else if (leafSegmentDistance(leaf, a, b) <= slack)
			hits.push_back(leaf);
	});
	const Eigen::Vector3d grow = Eigen::Vector3d::Constant(slack + m_pad);
	m_tree.collideTV(m_tree.m_root, btDbvtVolume::FromMM(toBullet(a.cwiseMin(b) - grow), toBullet(a.cwiseMax(b) + grow)), visitor);
	if (hits.empty()) return false;
	if (entry)
	{
		double first = std::min(1.0, firstCentre);
		for (int leaf : hits)
		{
			if (leaf < m_numCentreSpaceTets) continue;
			if (leafSegmentDistance(leaf, a, a) <= slack)
			{
				first = 0;
				break;
			}
			double lo = 0, hi = first;
			if (leafSegmentDistance(leaf, a, a + hi * (b - a)) > slack) continue;
			for (int i = 0; i < 50; ++i)
			{
				const double mid = 0.5 * (lo + hi);
				(leafSegmentDistance(leaf, a, a + mid * (b - a)) <= slack ? hi : lo) = mid;
			}
			first = std::min(first, hi);
		}
		*entry = first;
	}
	return true;
}
