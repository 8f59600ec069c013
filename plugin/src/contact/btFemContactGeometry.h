#ifndef BT_FEM_CONTACT_GEOMETRY_H
#define BT_FEM_CONTACT_GEOMETRY_H

// Exact primitive tests of the contact stage: point-triangle, segment-segment, and their
// continuous versions over a substep with every point moving linearly from its start to its end
// position (t in [0, 1]). Double precision throughout.

#include <Eigen/Core>
#include <array>

/// Vertex-face or edge-edge contact found by a primitive test.
struct btFemPrimitiveHit
{
	double m_toi = 1;                          ///< first time of contact in [0, 1] (1: proximity at the end)
	std::array<double, 3> m_weights{{1, 0, 0}}; ///< face barycentrics (VF) or (1 - s, s, 1 - u), u = weights[2] (EE)
	double m_edgeParamB = 0;                   ///< EE only: parameter u on edge B
	Eigen::Vector3d m_normal = Eigen::Vector3d::UnitZ(); ///< unit, from the face / edge B towards the vertex / edge A
	bool m_crossing = false;                   ///< true when found by the continuous (crossing) test
};

/// The knots 0 = t0 < ... < tk = 1 that split [0, 1] into pieces where c0 + c1 t + c2 t^2 + c3 t^3
/// is monotone (the derivative's roots inside); returns their number (2 to 4). Coefficients
/// scaled to order 1 (the tolerances on the derivative's leading terms are absolute).
int btFemCubicMonotonePieces(const double c[4], double breaks[4]);

/// Real roots of c0 + c1 t + c2 t^2 + c3 t^3 in [0, 1], ascending; returns their number (<= 3).
int btFemCubicRootsInUnit(double c0, double c1, double c2, double c3, double roots[3]);

/// Coefficients of the triple product P(t) . (B(t) x C(t)) for linearly moving vectors X(t) = X0 + t dX.
void btFemTripleProductCubic(const Eigen::Vector3d& P0, const Eigen::Vector3d& dP, const Eigen::Vector3d& B0, const Eigen::Vector3d& dB,
							 const Eigen::Vector3d& C0, const Eigen::Vector3d& dC, double coeff[4]);

/// Barycentrics (wa, wb, wc) of the projection of p onto the plane of (a, b, c); false if degenerate.
bool btFemPlaneBarycentrics(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
							std::array<double, 3>& w);

/// Barycentric weights (wa, wb, wc), >= 0 and summing to 1, of the point of triangle (a, b, c)
/// closest to p (exact Voronoi-region method).
std::array<double, 3> btFemClosestTriangleWeights(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Closest point on triangle (a, b, c) to p (exact Voronoi-region method).
Eigen::Vector3d btFemClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Parameters (s, u) of the closest points of segments p1 + s (p2 - p1) and q1 + u (q2 - q1).
void btFemClosestSegmentParams(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& q1, const Eigen::Vector3d& q2,
							   double& s, double& u);

/// Vertex p against the front (outward, CCW) side of triangle (a, b, c), start -> end.
/// Hit when the vertex starts in front (signed distance >= -backTolerance) and either ends
/// closer than `reach` above the face (proximity) or crosses it (continuous test: earliest
/// root of the coplanarity cubic whose point lies in the triangle). `baryTolerance` widens the
/// triangle slightly so a vertex through a shared edge is caught by at least one face.
bool btFemVertexFaceTest(const Eigen::Vector3d p[2], const Eigen::Vector3d a[2], const Eigen::Vector3d b[2], const Eigen::Vector3d c[2],
						 double reach, double backTolerance, double baryTolerance, btFemPrimitiveHit& hit);

/// Edge (p1, p2) of A against edge (q1, q2) of B, start -> end. Hit when the lines cross
/// with both closest points inside the segments (continuous), or end closer than `reach` with
/// interior closest points (proximity). The normal is the lines' common normal, oriented from B
/// to A by the side they started on.
bool btFemEdgeEdgeTest(const Eigen::Vector3d p1[2], const Eigen::Vector3d p2[2], const Eigen::Vector3d q1[2], const Eigen::Vector3d q2[2],
					   double reach, btFemPrimitiveHit& hit);

/// Exact point-in-tet test (orientation determinants, boundary counts as inside).
bool btFemPointInTet(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d);

#endif
