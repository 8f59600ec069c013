#ifndef BT_FEM_PASSAGE_FORCE_H
#define BT_FEM_PASSAGE_FORCE_H

#include <LinearMath/btVector3.h>
#include <vector>

class btFemBody;

/// How hard a robot must push to get past one obstacle along its path (issue 17: who can open a
/// passage). A rough, physically motivated estimate, not a simulation; docs/planner.md.
struct btFemPassageForce
{
	int m_obstacle = -1;    ///< index into the obstacles given
	double m_depth = 0;     ///< deepest overlap of the robot's sphere (radius r about the control point) with the obstacle at rest (m)
	double m_sDeepest = 0;  ///< arc length of the path where the overlap is deepest (m)
	double m_sEnter = 0;    ///< first arc length with an overlap (m)
	double m_sExit = 0;     ///< last arc length with an overlap (m)
	double m_force = 0;     ///< estimated force needed (N)
};

/// Every obstacle the robot's sphere overlaps along `path` (sampled every `step` m), with the
/// force estimate
///
///     F = k_o sqrt(2 r delta) + alpha_o (m_o / 3) v + alpha_r m_r v
///
/// k_o = 3 E_o I / L^3 (a cantilever clamped at its fixed nodes; I = w t^3 / 12 from its principal
/// extents L >= w >= t; 0 for an obstacle without fixed nodes), sqrt(2 r delta) how far the
/// obstacle's edge has to give for the robot to slide past an overlap delta, and the two damping
/// terms the Rayleigh mass damping of the obstacle (a third of its mass moving) and of the robot
/// at speed v. The overlap is measured against the obstacle's tets at their current positions.
std::vector<btFemPassageForce> btFemEstimatePassageForces(const btFemBody& robot, double radius, const std::vector<btVector3>& path, double speed,
														  const std::vector<btFemBody*>& obstacles, double step = 0.01);

#endif
