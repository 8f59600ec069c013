#ifndef BT_FEM_FREE_SPACE_H
#define BT_FEM_FREE_SPACE_H

#include <BulletFEM/btFemPenaltyRegion.h>
#include <BulletFEM/btFemRigidObstacle.h>
#include <BulletFEM/btFemShrunkObstacle.h>

#include <Eigen/Core>
#include <vector>

/// The guide path's free space: a box minus the shrunk obstacles and the rigid ones, with a clearance.
///
/// The search keeps `clearance` (a few micrometres, see btFemGuidePathPlanner.cpp) away from every
/// shrunk tet, so that rounding the planned waypoints to btScalar cannot put them, or the segments
/// between them, inside an obstacle.
class btFemFreeSpace
{
public:
	btFemFreeSpace(const Eigen::Vector3d& boundsMin, const Eigen::Vector3d& boundsMax, std::vector<const btFemShrunkObstacle*> obstacles,
				   std::vector<const btFemRigidObstacle*> rigid, double clearance);

	/// Extra distance kept from each obstacle on top of the clearance (m; issue 14's clearance for
	/// rigid, unshrinkable and core obstacles): one value per shrunk obstacle, then one per rigid
	/// one. Empty (the default): none.
	void setInflations(std::vector<double> inflations) { m_inflations = std::move(inflations); }
	/// Clearance plus obstacle i's inflation (shrunk obstacles first, then rigid).
	double distanceKept(size_t i) const { return m_clearance + (i < m_inflations.size() ? m_inflations[i] : 0.0); }

	bool inBounds(const Eigen::Vector3d& p) const;
	/// Index of an obstacle containing p (within the clearance), or -1: shrunk obstacles first,
	/// then the rigid ones (index - number of shrunk obstacles).
	int blockingObstacle(const Eigen::Vector3d& p) const;
	bool isFree(const Eigen::Vector3d& p) const { return inBounds(p) && blockingObstacle(p) < 0; }
	/// True if the whole segment is free; otherwise `lastFree` (if given) receives a parameter in
	/// [0, 1) before the first blocked point.
	bool isSegmentFree(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* lastFree = nullptr) const;
	/// Balls the search keeps out of as well (issue 14, re-planning after a stall); their index in
	/// blockingObstacle follows the rigid obstacles'.
	void setPenaltyRegions(std::vector<btFemPenaltyRegion> regions) { m_penalties = std::move(regions); }

private:
	Eigen::Vector3d m_boundsMin, m_boundsMax;       ///< the scene box
	std::vector<const btFemShrunkObstacle*> m_obstacles; ///< not owned
	std::vector<const btFemRigidObstacle*> m_rigid;      ///< not owned
	double m_clearance;                             ///< kept from every tet (m)
	std::vector<double> m_inflations;               ///< per obstacle, on top of m_clearance (m)
	std::vector<btFemPenaltyRegion> m_penalties;    ///< solid for the search only
};

#endif
