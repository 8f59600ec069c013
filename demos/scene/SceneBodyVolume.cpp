#include "SceneBodyVolume.h"

#include <BulletFEM/btFemBody.h>

#include <Eigen/Geometry>

double bodyVolumeRatio(const btFemBody& body)
{
	const Eigen::VectorXd& x = body.getPositions();
	double volume = 0, rest = 0;
	for (const btFemTetRestData& t : body.getSharedSettings().m_tets)
	{
		const Eigen::Vector3d p0 = x.segment<3>(3 * t.m_nodes[0]);
		volume += (x.segment<3>(3 * t.m_nodes[1]) - p0).dot((x.segment<3>(3 * t.m_nodes[2]) - p0).cross(x.segment<3>(3 * t.m_nodes[3]) - p0)) / 6;
		rest += t.m_volume;
	}
	return volume / rest;
}
