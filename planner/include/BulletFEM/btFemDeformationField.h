#ifndef BT_FEM_DEFORMATION_FIELD_H
#define BT_FEM_DEFORMATION_FIELD_H

#include <Eigen/Core>
#include <string>

/// What the guide path knows of one soft obstacle beyond its solid part (issue 14): the elastic
/// energy the obstacle is predicted to hold while the robot's centre is at a point.
///
/// The shrink (heuristic or physical) decides where the point robot may go at all; this field
/// prices where it goes. The energy-aware objective (btFemEnergyObjective) integrates it along a
/// motion. A heuristic shrink gets a field from the obstacle's stiffness and how deep the robot's
/// sphere reaches into it; the physical shrink gets one from its FEM probes.
class btFemDeformationField
{
public:
	virtual ~btFemDeformationField() = default;
	/// Elastic energy (J) stored in the obstacle with the robot's centre at p; 0 where the robot's
	/// sphere does not reach the obstacle. Finite everywhere outside the obstacle's solid part.
	virtual double energyAt(const Eigen::Vector3d& p) const = 0;
	/// Name of the obstacle (for messages and metrics).
	virtual const std::string& getName() const = 0;
};

#endif
