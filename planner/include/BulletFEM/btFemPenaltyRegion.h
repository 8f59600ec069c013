#ifndef BT_FEM_PENALTY_REGION_H
#define BT_FEM_PENALTY_REGION_H

#include <Eigen/Core>

/// A ball the guide-path search keeps the point robot out of (issue 14): a place where the robot
/// got stuck, so that the re-planned path goes another way. It is solid for the search only, not
/// an obstacle: isPointFree() ignores it, and a ball that holds the start or the goal is clipped
/// for that search so that both stay outside it (btFemGuidePathPlanner::addPenaltyRegion).
struct btFemPenaltyRegion
{
	Eigen::Vector3d m_center = Eigen::Vector3d::Zero(); ///< centre (m)
	double m_radius = 0;                                ///< radius (m), > 0

	/// True if p is within m_radius + inflation of the centre.
	bool contains(const Eigen::Vector3d& p, double inflation = 0) const;
	/// True if the segment a-b comes within m_radius + inflation of the centre; `entry`, if given,
	/// receives the parameter t in [0, 1] of the first such point.
	bool intersectsSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* entry = nullptr, double inflation = 0) const;
};

#endif
