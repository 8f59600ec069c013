#include "BulletFEM/btFemObstacleShrinker.h"

#include "btFemMaterialMean.h"

#include <BulletFEM/btFemBody.h>
#include <BulletFEM/btFemError.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace
{
void requireParameter(bool ok, const char* field, double value, const char* rule)
{
	if (!ok || !std::isfinite(value))
		throw btFemError(std::string("btFemShrinkParameters: ") + field + " = " + std::to_string(value) + " must be " + rule);
}

btVector3 toBullet(const Eigen::Vector3d& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

/// Mean and covariance of the current node positions, every node weighted alike. (Lumped masses
/// would tilt the axes: a Kuhn split gives the nodes on its diagonal more tets, and so more mass,
/// than their mirror images, while the node set of a structured mesh keeps the body's symmetry.)
void nodeMoments(const btFemBody& body, Eigen::Vector3d& mean, Eigen::Matrix3d& covariance)
{
	const Eigen::VectorXd& x = body.getPositions();
	const int n = body.getNumNodes();
	mean.setZero();
	for (int i = 0; i < n; ++i) mean += x.segment<3>(3 * i);
	mean /= n;
	covariance.setZero();
	for (int i = 0; i < n; ++i)
	{
		const Eigen::Vector3d r = x.segment<3>(3 * i) - mean;
		covariance += r * r.transpose();
	}
	covariance /= n;
}
}  // namespace

void btFemShrinkParameters::validate() const
{
	requireParameter(m_maxShrink >= 0 && m_maxShrink < 1, "m_maxShrink", m_maxShrink, "in [0, 1)");
	requireParameter(m_extentExponent >= 0, "m_extentExponent", m_extentExponent, ">= 0");
	requireParameter(m_halfShrinkStiffnessRatio > 0, "m_halfShrinkStiffnessRatio", m_halfShrinkStiffnessRatio, "> 0");
	requireParameter(m_rigidStiffnessRatio > 0, "m_rigidStiffnessRatio", m_rigidStiffnessRatio, "> 0");
}

btVector3 btFemObstacleShrink::apply(const btVector3& x) const
{
	const btVector3 r = x - m_center;
	btVector3 out = m_center;
	for (int k = 0; k < 3; ++k) out += btScalar(1 - m_shrink[k]) * r.dot(m_axes[k]) * m_axes[k];
	return out;
}

btFemObstacleShrinker::btFemObstacleShrinker(const btFemShrinkParameters& parameters) : m_parameters(parameters)
{
	m_parameters.validate();
}

double btFemObstacleShrinker::stiffnessFactor(double stiffnessRatio) const
{
	const double rigid = m_parameters.m_rigidStiffnessRatio;
	if (!(stiffnessRatio < rigid)) return 0;  // also NaN: treat as rigid, never shrink by accident
	const double half = m_parameters.m_halfShrinkStiffnessRatio;
	auto g = [half](double r) { return 1 / (1 + r / half); };
	// Subtracting g(rigid) makes phi continuous at the limit instead of jumping to 0.
	return std::max(0.0, (g(std::max(0.0, stiffnessRatio)) - g(rigid)) / (1 - g(rigid)));
}

double btFemObstacleShrinker::meanYoungsModulus(const btFemBody& body)
{
	return btFemVolumeWeightedMean(body, [](const btFemMaterial& m) { return m.m_youngsModulus; });
}

btFemObstacleShrink btFemObstacleShrinker::computeShrink(const btFemBody& obstacle, double robotYoungsModulus) const
{
	if (!(robotYoungsModulus > 0) || !std::isfinite(robotYoungsModulus))
		throw btFemError("btFemObstacleShrinker::computeShrink: robot Young's modulus " + std::to_string(robotYoungsModulus) + " must be > 0");
	Eigen::Vector3d mean;
	Eigen::Matrix3d covariance;
	nodeMoments(obstacle, mean, covariance);
	Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
	Eigen::Matrix3d axes = eigen.eigenvectors();  // ascending eigenvalues
	axes.col(0).swap(axes.col(2));                // longest first
	if (axes.determinant() < 0) axes.col(2) = -axes.col(2);

	// Extent of the nodes along each axis; the shrink is about the middle of that extent so that
	// both faces of a plate move in by the same amount.
	const Eigen::VectorXd& x = obstacle.getPositions();
	Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
	for (int i = 0; i < obstacle.getNumNodes(); ++i)
	{
		const Eigen::Vector3d q = axes.transpose() * (x.segment<3>(3 * i) - mean);
		lo = lo.cwiseMin(q);
		hi = hi.cwiseMax(q);
	}
	btFemObstacleShrink shrink;
	shrink.m_center = toBullet(mean + axes * (0.5 * (lo + hi)));
	shrink.m_stiffnessRatio = meanYoungsModulus(obstacle) / robotYoungsModulus;
	shrink.m_stiffnessFactor = stiffnessFactor(shrink.m_stiffnessRatio);
	const Eigen::Vector3d extents = hi - lo;
	const double longest = extents.maxCoeff();
	for (int k = 0; k < 3; ++k)
	{
		shrink.m_axes[k] = toBullet(axes.col(k));
		shrink.m_extents[k] = extents[k];
		const double relative = longest > 0 ? extents[k] / longest : 0;
		shrink.m_shrink[k] = m_parameters.m_maxShrink * shrink.m_stiffnessFactor * std::pow(relative, m_parameters.m_extentExponent);
	}
	return shrink;
}
