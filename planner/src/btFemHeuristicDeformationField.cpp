#include "BulletFEM/btFemHeuristicDeformationField.h"

#include "btFemClosestPoint.h"
#include "btFemMaterialMean.h"

#include <BulletFEM/btFemBody.h>
#include <BulletFEM/btFemObstacleShrinker.h>

#include <algorithm>
#include <cmath>

namespace
{
double meanPoissonRatio(const btFemBody& body)
{
	return btFemVolumeWeightedMean(body, [](const btFemMaterial& m) { return m.m_poissonRatio; });
}

/// (1 - nu^2) / E: a body's half of the Hertz contact compliance (1/Pa).
double contactCompliance(const btFemBody& body)
{
	const double nu = meanPoissonRatio(body);
	return (1 - nu * nu) / btFemObstacleShrinker::meanYoungsModulus(body);
}
}  // namespace

btFemHeuristicDeformationField::btFemHeuristicDeformationField(const btFemBody& obstacle, const btFemBody& robot, double radius)
	: m_name(obstacle.getName()), m_radius(radius)
{
	const double co = contactCompliance(obstacle), cr = contactCompliance(robot);
	m_eStar = 1 / (co + cr);
	m_share = co / (co + cr);
	m_youngsModulus = btFemObstacleShrinker::meanYoungsModulus(obstacle);
	// The principal frame of the shrinker with nothing removed: the obstacle as it is now.
	btFemObstacleShrink frame = btFemObstacleShrinker().computeShrink(obstacle, m_youngsModulus);
	for (double& s : frame.m_shrink) s = 0;
	m_solid = std::make_unique<btFemShrunkObstacle>(obstacle, frame);
	double e[3] = {frame.m_extents[0], frame.m_extents[1], frame.m_extents[2]};
	std::sort(e, e + 3);
	m_inertia = e[1] * e[0] * e[0] * e[0] / 12;  // I = w t^3 / 12: bending about the thin axis
	for (int n = 0; n < obstacle.getNumNodes(); ++n)
	{
		m_fixedFlags.push_back(obstacle.isNodeFixed(n));
		if (obstacle.isNodeFixed(n)) m_fixed.push_back(m_solid->getNodes()[size_t(n)]);
	}
	m_triangles = obstacle.getMesh().getBoundaryTriangles();
	for (const std::array<int, 3>& t : m_triangles)
	{
		const std::vector<Eigen::Vector3d>& x = m_solid->getNodes();
		const Eigen::Vector3d c = (x[size_t(t[0])] + x[size_t(t[1])] + x[size_t(t[2])]) / 3;
		m_triangleCentres.push_back(c);
		m_triangleRadii.push_back(std::max({(x[size_t(t[0])] - c).norm(), (x[size_t(t[1])] - c).norm(), (x[size_t(t[2])] - c).norm()}));
	}
}

btFemHeuristicDeformationField::~btFemHeuristicDeformationField() = default;

double btFemHeuristicDeformationField::depthAt(const Eigen::Vector3d& p, Eigen::Vector3d* contact) const
{
	int face = -1;
	return depthAndFace(p, contact, face);
}

double btFemHeuristicDeformationField::depthAndFace(const Eigen::Vector3d& p, Eigen::Vector3d* contact, int& face) const
{
	face = -1;
	if (!m_solid->contains(p, m_radius)) return 0;  // quick, conservative: the sphere misses every tet
	const std::vector<Eigen::Vector3d>& x = m_solid->getNodes();
	double distance = HUGE_VAL;
	for (size_t i = 0; i < m_triangles.size(); ++i)
	{
		// A triangle whose bounding sphere is farther than the best so far cannot be nearer.
		if ((p - m_triangleCentres[i]).norm() - m_triangleRadii[i] >= distance) continue;
		const std::array<int, 3>& t = m_triangles[i];
		const Eigen::Vector3d q = btFemClosestOnTriangle(p, x[size_t(t[0])], x[size_t(t[1])], x[size_t(t[2])]);
		const double d = (p - q).norm();
		if (d >= distance) continue;
		distance = d;
		face = int(i);
		if (contact) *contact = q;
	}
	return m_solid->contains(p) ? m_radius + distance : m_radius - distance;
}

double btFemHeuristicDeformationField::bendingStiffnessAt(const Eigen::Vector3d& q) const
{
	if (m_fixed.empty()) return 0;
	double nearest = HUGE_VAL;
	for (const Eigen::Vector3d& f : m_fixed) nearest = std::min(nearest, (q - f).squaredNorm());
	// At the clamp itself nothing bends (infinite stiffness: the contact alone gives way).
	if (!(nearest > 0)) return HUGE_VAL;
	const double length = std::sqrt(nearest);
	return 3 * m_youngsModulus * m_inertia / (length * length * length);
}

double btFemHeuristicDeformationField::contactForce(double eStar, double r, double delta)
{
	if (delta <= 0) return 0;
	if (delta <= r) return (4.0 / 3.0) * eStar * std::sqrt(r * delta) * delta;
	// The contact radius sqrt(r delta) reaches the sphere's radius at delta = r; deeper, the sphere
	// presses like a flat punch of radius r, stiffness 2 E* r (= Hertz's slope there).
	return (4.0 / 3.0) * eStar * r * r + 2 * eStar * r * (delta - r);
}

double btFemHeuristicDeformationField::contactEnergy(double eStar, double r, double delta)
{
	if (delta <= 0) return 0;
	if (delta <= r) return (8.0 / 15.0) * eStar * std::sqrt(r * delta) * delta * delta;
	const double beyond = delta - r;
	return (8.0 / 15.0) * eStar * r * r * r + (4.0 / 3.0) * eStar * r * r * beyond + eStar * r * beyond * beyond;
}

double btFemHeuristicDeformationField::energyForDepth(double delta, double k) const
{
	if (delta <= 0 || k <= 0) return 0;
	if (std::isinf(k)) return m_share * contactEnergy(m_eStar, m_radius, delta);
	// Same force through both springs: F_contact(d) = k (delta - d), d in [0, delta]; the left side
	// rises and the right falls, so bisection finds the one root.
	double lo = 0, hi = delta;
	for (int i = 0; i < 50; ++i)  // 2^-50: to double precision
	{
		const double mid = 0.5 * (lo + hi);
		if (contactForce(m_eStar, m_radius, mid) < k * (delta - mid)) lo = mid;
		else hi = mid;
	}
	const double local = 0.5 * (lo + hi), bend = delta - local;
	return m_share * contactEnergy(m_eStar, m_radius, local) + 0.5 * k * bend * bend;
}

double btFemHeuristicDeformationField::energyAt(const Eigen::Vector3d& p) const
{
	Eigen::Vector3d contact = p;
	int face = -1;
	const double delta = depthAndFace(p, &contact, face);
	if (!(delta > 0)) return 0;
	// Pushed on a face whose nodes are all fixed: that spot cannot bend away, only the contact gives.
	const bool clamped = face >= 0 && m_fixedFlags[size_t(m_triangles[size_t(face)][0])] && m_fixedFlags[size_t(m_triangles[size_t(face)][1])] &&
						 m_fixedFlags[size_t(m_triangles[size_t(face)][2])];
	return energyForDepth(delta, clamped ? HUGE_VAL : bendingStiffnessAt(contact));
}
