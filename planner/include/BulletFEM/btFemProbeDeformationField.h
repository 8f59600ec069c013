#ifndef BT_FEM_PROBE_DEFORMATION_FIELD_H
#define BT_FEM_PROBE_DEFORMATION_FIELD_H

#include "btFemDeformationField.h"
#include "btFemObstacleProbes.h"

#include <Eigen/Core>
#include <memory>
#include <string>

class btFemBody;

/// The best rigid motion from an obstacle's rest nodes to its current nodes (Kabsch): the probes
/// live in the rest frame, and this places them where the obstacle is now.
struct btFemRestPose
{
	Eigen::Matrix3d m_rotation = Eigen::Matrix3d::Identity(); ///< current = R (rest - c_rest) + c_current
	Eigen::Vector3d m_restCentre = Eigen::Vector3d::Zero();    ///< c_rest: mean rest node
	Eigen::Vector3d m_currentCentre = Eigen::Vector3d::Zero(); ///< c_current: mean current node

	/// The fit of `body`'s current node positions to its rest positions.
	static btFemRestPose fit(const btFemBody& body);
	Eigen::Vector3d toCurrent(const Eigen::Vector3d& rest) const { return m_rotation * (rest - m_restCentre) + m_currentCentre; }
	Eigen::Vector3d toRest(const Eigen::Vector3d& current) const { return m_rotation.transpose() * (current - m_currentCentre) + m_restCentre; }
};

/// btFemDeformationField of the physical shrink: the elastic energy of the cheapest admissible
/// push at the robot's centre, interpolated (trilinear) between the FEM probes of the obstacle, at
/// its current pose. 0 where the robot's sphere holds no node of the obstacle.
class btFemProbeDeformationField : public btFemDeformationField
{
public:
	btFemProbeDeformationField(const std::string& name, std::shared_ptr<const btFemObstacleProbes> probes, const btFemRestPose& pose)
		: m_name(name), m_probes(std::move(probes)), m_pose(pose)
	{
	}
	double energyAt(const Eigen::Vector3d& p) const override { return m_probes->energyAtRest(m_pose.toRest(p)); }
	const std::string& getName() const override { return m_name; }
	const btFemObstacleProbes& getProbes() const { return *m_probes; }
	const btFemRestPose& getPose() const { return m_pose; }

private:
	std::string m_name;                                 ///< the obstacle's name
	std::shared_ptr<const btFemObstacleProbes> m_probes; ///< shared with the cache
	btFemRestPose m_pose;                               ///< rest frame -> current frame
};

#endif
