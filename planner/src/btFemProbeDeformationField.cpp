#include "BulletFEM/btFemProbeDeformationField.h"

#include <BulletFEM/btFemBody.h>

#include <Eigen/LU>
#include <Eigen/SVD>

btFemRestPose btFemRestPose::fit(const btFemBody& body)
{
	const std::vector<Eigen::Vector3d>& rest = body.getSharedSettings().m_restPositions;
	const Eigen::VectorXd& x = body.getPositions();
	const int n = body.getNumNodes();
	btFemRestPose pose;
	for (int i = 0; i < n; ++i)
	{
		pose.m_restCentre += rest[size_t(i)];
		pose.m_currentCentre += x.segment<3>(3 * i);
	}
	pose.m_restCentre /= n;
	pose.m_currentCentre /= n;
	Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
	for (int i = 0; i < n; ++i) covariance += (rest[size_t(i)] - pose.m_restCentre) * (x.segment<3>(3 * i) - pose.m_currentCentre).transpose();
	const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
	Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
	// A proper rotation: a reflection would mirror the probes.
	flip(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
	pose.m_rotation = svd.matrixV() * flip * svd.matrixU().transpose();
	return pose;
}
