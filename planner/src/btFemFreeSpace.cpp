#include "btFemFreeSpace.h"

#include <algorithm>

btFemFreeSpace::btFemFreeSpace(const Eigen::Vector3d& boundsMin, const Eigen::Vector3d& boundsMax,
							   std::vector<const btFemShrunkObstacle*> obstacles, std::vector<const btFemRigidObstacle*> rigid,
							   double clearance)
	: m_boundsMin(boundsMin), m_boundsMax(boundsMax), m_obstacles(std::move(obstacles)), m_rigid(std::move(rigid)), m_clearance(clearance)
{
}

bool btFemFreeSpace::inBounds(const Eigen::Vector3d& p) const
{
	return (p.array() >= m_boundsMin.array()).all() && (p.array() <= m_boundsMax.array()).all();
}

int btFemFreeSpace::blockingObstacle(const Eigen::Vector3d& p) const
{
	for (size_t i = 0; i < m_obstacles.size(); ++i)
		if (m_obstacles[i]->contains(p, distanceKept(i))) return int(i);
	for (size_t i = 0; i < m_rigid.size(); ++i)
		if (m_rigid[i]->contains(p, distanceKept(m_obstacles.size() + i))) return int(m_obstacles.size() + i);
	for (size_t i = 0; i < m_penalties.size(); ++i)
		if (m_penalties[i].contains(p, m_clearance)) return int(m_obstacles.size() + m_rigid.size() + i);
	return -1;
}

bool btFemFreeSpace::isSegmentFree(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* lastFree) const
{
	// The box is convex: a segment between two points inside it stays inside.
	double first = 2;
	if (!inBounds(a)) first = 0;
	else if (!inBounds(b)) first = 1;  // only reachable with lastFree: the end itself is out
	for (size_t i = 0; i < m_obstacles.size(); ++i)
	{
		double t = 2;
		if (!m_obstacles[i]->intersectsSegment(a, b, lastFree ? &t : nullptr, distanceKept(i)))
			continue;
		if (!lastFree) return false;
		first = std::min(first, t);
	}
	for (size_t i = 0; i < m_rigid.size(); ++i)
	{
		double t = 2;
		if (!m_rigid[i]->intersectsSegment(a, b, lastFree ? &t : nullptr, distanceKept(m_obstacles.size() + i))) continue;
		if (!lastFree) return false;
		first = std::min(first, t);
	}
	for (const btFemPenaltyRegion& region : m_penalties)
	{
		double t = 2;
		if (!region.intersectsSegment(a, b, lastFree ? &t : nullptr, m_clearance)) continue;
		if (!lastFree) return false;
		first = std::min(first, t);
	}
	if (first > 1) return true;
	if (lastFree) *lastFree = std::max(0.0, first - 1e-9);
	return false;
}
