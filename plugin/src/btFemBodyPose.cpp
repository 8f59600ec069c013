// btFemBody::getCenterOfMassTransform: a rigid-body view of a deforming body, for code written
// for btRigidBody (HelloWorld prints getWorldTransform().getOrigin(); an FEM body's world
// transform must stay the identity because its nodes are in world coordinates).
#include "BulletFEM/btFemBody.h"

#include "btFemConvert.h"
#include "btFemRotation.h"

#include <Eigen/Core>
#include <Eigen/LU>  // Matrix3d::inverse

btTransform btFemBody::getCenterOfMassTransform() const
{
	const std::vector<double>& mass = m_shared->m_nodeMass;
	const double totalMass = m_shared->m_totalMass;
	Eigen::Vector3d current = Eigen::Vector3d::Zero(), rest = Eigen::Vector3d::Zero();
	for (int i = 0; i < getNumNodes(); ++i)
	{
		current += mass[size_t(i)] * m_positions.segment<3>(3 * i);
		rest += mass[size_t(i)] * m_shared->m_restPositions[size_t(i)];
	}
	current /= totalMass;
	rest /= totalMass;
	// The rotation of the body's overall deformation gradient: F = Apq Aqq^-1 is the
	// mass-weighted least-squares affine map from rest to current offsets (Mueller et al. 2005,
	// shape matching), and R its polar rotation. Polar(Apq) alone would mistake a stretch of a
	// shape whose mass is not spread isotropically for a rotation.
	Eigen::Matrix3d Apq = Eigen::Matrix3d::Zero(), Aqq = Eigen::Matrix3d::Zero();
	for (int i = 0; i < getNumNodes(); ++i)
	{
		const Eigen::Vector3d q = m_shared->m_restPositions[size_t(i)] - rest;
		Apq += mass[size_t(i)] * (m_positions.segment<3>(3 * i) - current) * q.transpose();
		Aqq += mass[size_t(i)] * q * q.transpose();
	}
	const Eigen::Matrix3d R = btFemPolarRotationSvd(Apq * Aqq.inverse());  // Aqq > 0: tets have volume
	btMatrix3x3 basis;
	for (int r = 0; r < 3; ++r)
		for (int c = 0; c < 3; ++c) basis[r][c] = btScalar(R(r, c));
	// Like btRigidBody's centre-of-mass transform: origin at the centre of mass, so it maps an
	// offset X - C from the rest centre of mass to R (X - C) + c.
	return btTransform(basis, toBullet(current));
}
