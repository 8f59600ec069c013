#include "BulletFEM/btFemPenaltyRegion.h"

#include <algorithm>
#include <cmath>

bool btFemPenaltyRegion::contains(const Eigen::Vector3d& p, double inflation) const
{
	const double r = m_radius + inflation;
	return (p - m_center).squaredNorm() <= r * r;
}

bool btFemPenaltyRegion::intersectsSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* entry, double inflation) const
{
	// |a + t d - c|^2 = r^2 is a quadratic in t; the segment meets the ball when its smaller root
	// lies in [0, 1], or when a is already inside.
	const double r = m_radius + inflation;
	const Eigen::Vector3d f = a - m_center, d = b - a;
	const double c = f.squaredNorm() - r * r;
	if (c <= 0)
	{
		if (entry) *entry = 0;
		return true;
	}
	const double dd = d.squaredNorm();
	if (dd == 0) return false;
	const double half = f.dot(d);
	const double discriminant = half * half - dd * c;
	if (half >= 0 || discriminant < 0) return false;  // moving away, or passing outside
	const double t = (-half - std::sqrt(discriminant)) / dd;
	if (t > 1) return false;
	if (entry) *entry = std::max(0.0, t);
	return true;
}
