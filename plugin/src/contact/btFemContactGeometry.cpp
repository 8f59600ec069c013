#include "btFemContactGeometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace
{
double evalCubic(const double c[4], double t) { return ((c[3] * t + c[2]) * t + c[1]) * t + c[0]; }

/// Root of a cubic on [lo, hi] where it changes sign (bisection: robust, 60 halvings reach round-off).
double bisect(const double c[4], double lo, double hi, double flo)
{
	for (int i = 0; i < 60 && hi - lo > 1e-15; ++i)
	{
		const double mid = 0.5 * (lo + hi);
		const double fm = evalCubic(c, mid);
		if ((fm <= 0) == (flo <= 0))
		{
			lo = mid;
			flo = fm;
		}
		else
			hi = mid;
	}
	return 0.5 * (lo + hi);
}

void clampWeights(std::array<double, 3>& w)
{
	double sum = 0;
	for (double& x : w)
	{
		x = std::max(0.0, x);
		sum += x;
	}
	if (sum <= 0)
		w = {{1.0 / 3, 1.0 / 3, 1.0 / 3}};
	else
		for (double& x : w) x /= sum;
}

Eigen::Vector3d lerp(const Eigen::Vector3d x[2], double t) { return x[0] + t * (x[1] - x[0]); }

double orient(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d)
{
	return (b - a).dot((c - a).cross(d - a));
}
}  // namespace

int btFemCubicMonotonePieces(const double c[4], double breaks[4])
{
	int numBreaks = 0;
	breaks[numBreaks++] = 0;
	const double qa = 3 * c[3], qb = 2 * c[2], qc = c[1];  // the derivative
	if (std::abs(qa) > 1e-14)
	{
		const double disc = qb * qb - 4 * qa * qc;
		if (disc >= 0)
		{
			const double sq = std::sqrt(disc);
			double r1 = (-qb - sq) / (2 * qa), r2 = (-qb + sq) / (2 * qa);
			if (r1 > r2) std::swap(r1, r2);
			if (r1 > 0 && r1 < 1) breaks[numBreaks++] = r1;
			if (r2 > 0 && r2 < 1 && r2 != r1) breaks[numBreaks++] = r2;
		}
	}
	else if (std::abs(qb) > 1e-14)
	{
		const double r = -qc / qb;
		if (r > 0 && r < 1) breaks[numBreaks++] = r;
	}
	breaks[numBreaks++] = 1;
	return numBreaks;
}

int btFemCubicRootsInUnit(double c0, double c1, double c2, double c3, double roots[3])
{
	const double scale = std::max({std::abs(c0), std::abs(c1), std::abs(c2), std::abs(c3)});
	if (!(scale > 0) || !std::isfinite(scale)) return 0;  // identically zero: coplanar all along, no isolated event
	const double c[4] = {c0 / scale, c1 / scale, c2 / scale, c3 / scale};
	// Split [0, 1] at the derivative's roots so each piece is monotone; one sign change = one root.
	double breaks[4];
	const int numBreaks = btFemCubicMonotonePieces(c, breaks);
	int count = 0;
	for (int i = 0; i + 1 < numBreaks; ++i)
	{
		const double lo = breaks[i], hi = breaks[i + 1];
		const double flo = evalCubic(c, lo), fhi = evalCubic(c, hi);
		double root = -1;
		if (flo == 0)
			root = lo;
		else if ((flo < 0) != (fhi < 0) && fhi != 0)
			root = bisect(c, lo, hi, flo);
		else if (fhi == 0 && i + 2 == numBreaks)
			root = hi;
		if (root >= 0 && (count == 0 || root > roots[count - 1] + 1e-14)) roots[count++] = root;
	}
	return count;
}

void btFemTripleProductCubic(const Eigen::Vector3d& P0, const Eigen::Vector3d& dP, const Eigen::Vector3d& B0, const Eigen::Vector3d& dB,
							 const Eigen::Vector3d& C0, const Eigen::Vector3d& dC, double coeff[4])
{
	const Eigen::Vector3d B0xC0 = B0.cross(C0), B0xdC = B0.cross(dC), dBxC0 = dB.cross(C0), dBxdC = dB.cross(dC);
	coeff[0] = P0.dot(B0xC0);
	coeff[1] = P0.dot(B0xdC + dBxC0) + dP.dot(B0xC0);
	coeff[2] = P0.dot(dBxdC) + dP.dot(B0xdC + dBxC0);
	coeff[3] = dP.dot(dBxdC);
}

bool btFemPlaneBarycentrics(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
							std::array<double, 3>& w)
{
	const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = p - a;
	const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
	const double denom = d00 * d11 - d01 * d01;
	if (!(denom > 1e-30 * d00 * d11)) return false;
	const double v = (d11 * d20 - d01 * d21) / denom;
	const double u = (d00 * d21 - d01 * d20) / denom;
	w = {{1 - v - u, v, u}};
	return true;
}

std::array<double, 3> btFemClosestTriangleWeights(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
	// Ericson, Real-Time Collision Detection, 5.1.5.
	const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
	const double d1 = ab.dot(ap), d2 = ac.dot(ap);
	if (d1 <= 0 && d2 <= 0) return {{1, 0, 0}};
	const Eigen::Vector3d bp = p - b;
	const double d3 = ab.dot(bp), d4 = ac.dot(bp);
	if (d3 >= 0 && d4 <= d3) return {{0, 1, 0}};
	const double vc = d1 * d4 - d3 * d2;
	if (vc <= 0 && d1 >= 0 && d3 <= 0)
	{
		const double t = d1 / (d1 - d3);
		return {{1 - t, t, 0}};
	}
	const Eigen::Vector3d cp = p - c;
	const double d5 = ab.dot(cp), d6 = ac.dot(cp);
	if (d6 >= 0 && d5 <= d6) return {{0, 0, 1}};
	const double vb = d5 * d2 - d1 * d6;
	if (vb <= 0 && d2 >= 0 && d6 <= 0)
	{
		const double t = d2 / (d2 - d6);
		return {{1 - t, 0, t}};
	}
	const double va = d3 * d6 - d5 * d4;
	if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
	{
		const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
		return {{0, 1 - t, t}};
	}
	const double denom = 1 / (va + vb + vc);
	return {{1 - (vb + vc) * denom, vb * denom, vc * denom}};
}

Eigen::Vector3d btFemClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
	const std::array<double, 3> w = btFemClosestTriangleWeights(p, a, b, c);
	return w[0] * a + w[1] * b + w[2] * c;
}

void btFemClosestSegmentParams(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2, const Eigen::Vector3d& q1, const Eigen::Vector3d& q2,
							   double& s, double& u)
{
	// Ericson 5.1.9.
	const Eigen::Vector3d d1 = p2 - p1, d2 = q2 - q1, r = p1 - q1;
	const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
	if (a <= 1e-300 && e <= 1e-300)
	{
		s = u = 0;
		return;
	}
	if (a <= 1e-300)
	{
		s = 0;
		u = std::clamp(f / e, 0.0, 1.0);
		return;
	}
	const double c = d1.dot(r);
	if (e <= 1e-300)
	{
		u = 0;
		s = std::clamp(-c / a, 0.0, 1.0);
		return;
	}
	const double b = d1.dot(d2), denom = a * e - b * b;
	s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
	u = (b * s + f) / e;
	if (u < 0)
	{
		u = 0;
		s = std::clamp(-c / a, 0.0, 1.0);
	}
	else if (u > 1)
	{
		u = 1;
		s = std::clamp((b - c) / a, 0.0, 1.0);
	}
}

bool btFemVertexFaceTest(const Eigen::Vector3d p[2], const Eigen::Vector3d a[2], const Eigen::Vector3d b[2], const Eigen::Vector3d c[2],
						 double reach, double backTolerance, double baryTolerance, btFemPrimitiveHit& hit)
{
	// Conservative cull: the distance can shrink at most by how far the points move.
	const double motion = (p[1] - p[0]).norm() + std::max({(a[1] - a[0]).norm(), (b[1] - b[0]).norm(), (c[1] - c[0]).norm()});
	if ((p[0] - btFemClosestPointOnTriangle(p[0], a[0], b[0], c[0])).norm() > motion + reach + backTolerance) return false;
	const Eigen::Vector3d n0 = (b[0] - a[0]).cross(c[0] - a[0]), n1 = (b[1] - a[1]).cross(c[1] - a[1]);
	const double len0 = n0.norm(), len1 = n1.norm();
	if (!(len0 > 0) || !(len1 > 0)) return false;
	const double d0 = (p[0] - a[0]).dot(n0) / len0;
	if (d0 < -backTolerance) return false;  // started behind the face: not an approach from outside
	const double d1 = (p[1] - a[1]).dot(n1) / len1;
	if (d1 > reach) return false;
	std::array<double, 3> w;
	if (d1 >= 0)
	{
		if (!btFemPlaneBarycentrics(p[1], a[1], b[1], c[1], w)) return false;
		if (std::min({w[0], w[1], w[2]}) < -baryTolerance) return false;
		clampWeights(w);
		hit.m_toi = 1;
		hit.m_weights = w;
		hit.m_normal = n1 / len1;
		hit.m_crossing = false;
		return true;
	}
	// Ended behind the plane: find when it crossed, and whether it crossed inside the triangle.
	double coeff[4];
	btFemTripleProductCubic(p[0] - a[0], (p[1] - a[1]) - (p[0] - a[0]), b[0] - a[0], (b[1] - a[1]) - (b[0] - a[0]), c[0] - a[0],
							(c[1] - a[1]) - (c[0] - a[0]), coeff);
	double roots[4];
	int count = 0;
	if (d0 <= 0) roots[count++] = 0;  // within the back tolerance: it is (just) behind already
	double cubicRoots[3];
	const int numCubic = btFemCubicRootsInUnit(coeff[0], coeff[1], coeff[2], coeff[3], cubicRoots);
	for (int i = 0; i < numCubic; ++i) roots[count++] = cubicRoots[i];
	for (int i = 0; i < count; ++i)
	{
		const double t = roots[i];
		const Eigen::Vector3d pt = lerp(p, t), at = lerp(a, t), bt = lerp(b, t), ct = lerp(c, t);
		if (!btFemPlaneBarycentrics(pt, at, bt, ct, w)) continue;
		if (std::min({w[0], w[1], w[2]}) < -baryTolerance) continue;
		const Eigen::Vector3d nt = (bt - at).cross(ct - at);
		clampWeights(w);
		hit.m_toi = t;
		hit.m_weights = w;
		hit.m_normal = nt.norm() > 1e-12 * len1 ? Eigen::Vector3d(nt.normalized()) : Eigen::Vector3d(n1 / len1);
		hit.m_crossing = true;
		return true;
	}
	return false;
}

bool btFemEdgeEdgeTest(const Eigen::Vector3d p1[2], const Eigen::Vector3d p2[2], const Eigen::Vector3d q1[2], const Eigen::Vector3d q2[2],
					   double reach, btFemPrimitiveHit& hit)
{
	const double kParallel = 1e-3;  // below this sin(angle) the common normal is ill-defined: vertex-face covers it
	const double kEndMargin = 0.02; // proximity closest points this close to an end belong to vertex-face
	auto normalAt = [&](double t, Eigen::Vector3d& m, double& f) {
		const Eigen::Vector3d e1 = lerp(p2, t) - lerp(p1, t), e2 = lerp(q2, t) - lerp(q1, t);
		m = e1.cross(e2);
		f = (lerp(q1, t) - lerp(p1, t)).dot(m);
		return m.norm() > kParallel * e1.norm() * e2.norm();
	};
	// Conservative cull, as for vertex-face: segments farther apart than they can move stay apart.
	{
		const double motion = std::max((p1[1] - p1[0]).norm(), (p2[1] - p2[0]).norm()) + std::max((q1[1] - q1[0]).norm(), (q2[1] - q2[0]).norm());
		double s0, u0;
		btFemClosestSegmentParams(p1[0], p2[0], q1[0], q2[0], s0, u0);
		const double d0 = ((p1[0] + s0 * (p2[0] - p1[0])) - (q1[0] + u0 * (q2[0] - q1[0]))).norm();
		if (d0 > motion + reach) return false;
	}
	Eigen::Vector3d m0, m1;
	double f0, f1;
	if (!normalAt(0, m0, f0) || f0 == 0) return false;
	const double side = f0 > 0 ? 1 : -1;
	const bool ok1 = normalAt(1, m1, f1);
	if ((f1 > 0) == (f0 > 0) && f1 != 0)
	{
		// No crossing of the lines: proximity at the end, interior closest points only.
		if (!ok1 || std::abs(f1) / m1.norm() > reach) return false;
		double s, u;
		btFemClosestSegmentParams(p1[1], p2[1], q1[1], q2[1], s, u);
		// Near an end the closest feature is a vertex: vertex-face covers it, and the lines'
		// normal there is arbitrary (an edge of a side face meeting the contact face would push sideways).
		if (s <= kEndMargin || s >= 1 - kEndMargin || u <= kEndMargin || u >= 1 - kEndMargin) return false;
		const Eigen::Vector3d pa = p1[1] + s * (p2[1] - p1[1]), pb = q1[1] + u * (q2[1] - q1[1]);
		if ((pa - pb).norm() > reach) return false;
		hit.m_toi = 1;
		hit.m_weights = {{1 - s, s, 1 - u}};
		hit.m_edgeParamB = u;
		hit.m_normal = -side * m1.normalized();
		hit.m_crossing = false;
		return true;
	}
	double coeff[4];
	btFemTripleProductCubic(q1[0] - p1[0], (q1[1] - p1[1]) - (q1[0] - p1[0]), p2[0] - p1[0], (p2[1] - p1[1]) - (p2[0] - p1[0]), q2[0] - q1[0],
							(q2[1] - q1[1]) - (q2[0] - q1[0]), coeff);
	double roots[3];
	const int count = btFemCubicRootsInUnit(coeff[0], coeff[1], coeff[2], coeff[3], roots);
	for (int i = 0; i < count; ++i)
	{
		const double t = roots[i];
		Eigen::Vector3d m;
		double f;
		if (!normalAt(t, m, f)) continue;
		const Eigen::Vector3d a1 = lerp(p1, t), a2 = lerp(p2, t), b1 = lerp(q1, t), b2 = lerp(q2, t);
		double s, u;
		btFemClosestSegmentParams(a1, a2, b1, b2, s, u);
		if (s <= 0 || s >= 1 || u <= 0 || u >= 1) continue;
		const double gap = ((a1 + s * (a2 - a1)) - (b1 + u * (b2 - b1))).norm();
		if (gap > reach + 1e-9 * (a2 - a1).norm()) continue;  // lines met, segments did not
		hit.m_toi = t;
		hit.m_weights = {{1 - s, s, 1 - u}};
		hit.m_edgeParamB = u;
		// Push back towards where the meeting points came from: at a rim, where an edge of a
		// side face comes down onto the other body's rim edge, that is up (resting on the rim),
		// whereas the lines' common normal would be sideways.
		const Eigen::Vector3d from = (p1[0] + s * (p2[0] - p1[0])) - (q1[0] + u * (q2[0] - q1[0]));
		hit.m_normal = from.norm() > 1e-6 * (a2 - a1).norm() ? Eigen::Vector3d(from.normalized()) : Eigen::Vector3d(-side * m.normalized());
		hit.m_crossing = true;
		return true;
	}
	return false;
}

bool btFemPointInTet(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d)
{
	const double o = orient(a, b, c, d);
	if (o == 0) return false;
	const double s = o > 0 ? 1 : -1;
	return s * orient(p, b, c, d) >= 0 && s * orient(a, p, c, d) >= 0 && s * orient(a, b, p, d) >= 0 && s * orient(a, b, c, p) >= 0;
}
