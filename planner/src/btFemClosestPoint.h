#ifndef BT_FEM_CLOSEST_POINT_H
#define BT_FEM_CLOSEST_POINT_H

#include "contact/btFemContactGeometry.h"

#include <Eigen/Core>
#include <algorithm>

/// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
inline Eigen::Vector3d btFemClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
	const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
	const double d1 = ab.dot(ap), d2 = ac.dot(ap);
	if (d1 <= 0 && d2 <= 0) return a;
	const Eigen::Vector3d bp = p - b;
	const double d3 = ab.dot(bp), d4 = ac.dot(bp);
	if (d3 >= 0 && d4 <= d3) return b;
	const double vc = d1 * d4 - d3 * d2;
	if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
	const Eigen::Vector3d cp = p - c;
	const double d5 = ab.dot(cp), d6 = ac.dot(cp);
	if (d6 >= 0 && d5 <= d6) return c;
	const double vb = d5 * d2 - d1 * d6;
	if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
	const double va = d3 * d6 - d5 * d4;
	if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
	const double denom = 1 / (va + vb + vc);
	return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Squared distance between the segments p1-q1 and p2-q2 (the contact's closest-segment
/// parameters; a segment of zero length is its point).
inline double btFemSegmentSegmentDistanceSq(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2, const Eigen::Vector3d& q2)
{
	double s = 0, u = 0;
	btFemClosestSegmentParams(p1, q1, p2, q2, s, u);
	return ((p1 + s * (q1 - p1)) - (p2 + u * (q2 - p2))).squaredNorm();
}

/// Squared distance between the segment a-b and the triangle (t0, t1, t2), for a segment that does
/// not cross the triangle: the closest pair then has an end of the segment or a point of an edge.
inline double btFemSegmentTriangleDistanceSqNoCrossing(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& t0,
														const Eigen::Vector3d& t1, const Eigen::Vector3d& t2)
{
	double best = (btFemClosestOnTriangle(a, t0, t1, t2) - a).squaredNorm();
	best = std::min(best, (btFemClosestOnTriangle(b, t0, t1, t2) - b).squaredNorm());
	best = std::min(best, btFemSegmentSegmentDistanceSq(a, b, t0, t1));
	best = std::min(best, btFemSegmentSegmentDistanceSq(a, b, t1, t2));
	best = std::min(best, btFemSegmentSegmentDistanceSq(a, b, t2, t0));
	return best;
}

#endif
