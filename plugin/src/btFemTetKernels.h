#ifndef BT_FEM_TET_KERNELS_H
#define BT_FEM_TET_KERNELS_H

// Per-tet corotational linear elasticity. With shape gradients b_k, the deformation gradient
// is F = sum_k x_k b_k^T; the corotated small strain is eps = sym(R^T F - I), so a rigid motion
// (F = R) gives exactly zero strain. Forces, energy and the warped stiffness R K R^T all follow
// from eps and the rotated gradients R b_k, without storing a 12x12 matrix per tet.

#include "BulletFEM/btFemSharedSettings.h"
#include "material/btFemHyperelasticKernel.h"

#include <Eigen/Core>
#include <Eigen/LU>

namespace btFemTetKernels
{
inline Eigen::Vector3d node(const Eigen::VectorXd& x, int i) { return x.segment<3>(3 * i); }

inline Eigen::Matrix3d deformationGradient(const btFemTetRestData& t, const Eigen::VectorXd& x)
{
	Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
	for (int k = 0; k < 4; ++k) F.noalias() += node(x, t.m_nodes[size_t(k)]) * t.m_gradients.col(k).transpose();
	return F;
}

/// Isotropic linear stress of a (symmetric) small strain.
inline Eigen::Matrix3d stress(const btFemTetRestData& t, const Eigen::Matrix3d& strain)
{
	return t.m_lambda * strain.trace() * Eigen::Matrix3d::Identity() + 2 * t.m_mu * strain;
}

inline Eigen::Matrix3d corotatedStrain(const Eigen::Matrix3d& R, const Eigen::Matrix3d& F)
{
	const Eigen::Matrix3d G = R.transpose() * F - Eigen::Matrix3d::Identity();
	return 0.5 * (G + G.transpose());
}

/// Strain energy V (mu eps:eps + lambda/2 tr(eps)^2).
inline double energy(const btFemTetRestData& t, const Eigen::Matrix3d& strain)
{
	const double tr = strain.trace();
	return t.m_volume * (t.m_mu * strain.squaredNorm() + 0.5 * t.m_lambda * tr * tr);
}

/// Adds the elastic forces f_k = -V R sigma b_k of one tet to `forces`.
inline void addElasticForces(const btFemTetRestData& t, const Eigen::Matrix3d& R, const Eigen::Matrix3d& F, Eigen::VectorXd& forces)
{
	const Eigen::Matrix3d P = t.m_volume * (R * stress(t, corotatedStrain(R, F)));
	for (int k = 0; k < 4; ++k) forces.segment<3>(3 * t.m_nodes[size_t(k)]).noalias() -= P * t.m_gradients.col(k);
}

/// The 16 blocks of the warped stiffness R K R^T:
/// K_ab = V (lambda r_a r_b^T + mu r_b r_a^T + mu (b_a . b_b) I), r = R b.
inline void warpedStiffness(const btFemTetRestData& t, const Eigen::Matrix3d& R, Eigen::Matrix3d blocks[16])
{
	const Eigen::Matrix<double, 3, 4> r = R * t.m_gradients;
	const Eigen::Matrix4d dots = t.m_gradients.transpose() * t.m_gradients;
	for (int a = 0; a < 4; ++a)
		for (int b = 0; b < 4; ++b)
			blocks[a * 4 + b] = t.m_volume * (t.m_lambda * r.col(a) * r.col(b).transpose() + t.m_mu * r.col(b) * r.col(a).transpose() +
											  t.m_mu * dots(a, b) * Eigen::Matrix3d::Identity());
}
/// A tet's strain energy V Psi(F) under its own model: the corotated one with rotation R, or
/// its hyperelastic energy (R unused).
inline double tetEnergy(const btFemTetRestData& t, const Eigen::Matrix3d& R, const Eigen::Matrix3d& F)
{
	if (t.m_model == btFemMaterialModel::Corotational) return energy(t, corotatedStrain(R, F));
	return t.m_volume * btFemHyperelastic::energyDensity(t.m_model, t.m_lambda, t.m_mu, F);
}
/// The 16 blocks of a tet's stiffness at rest under its own model (what the planner's linear
/// probes use): the warped stiffness with R = I, or the hyperelastic Hessian at F = I. Every
/// model has linear elasticity's there, so all give the same blocks to rounding.
inline void restStiffness(const btFemTetRestData& t, Eigen::Matrix3d blocks[16])
{
	if (t.m_model == btFemMaterialModel::Corotational)
	{
		for (int a = 0; a < 4; ++a)
			for (int b = 0; b < 4; ++b)
			{
				const Eigen::Vector3d ga = t.m_gradients.col(a), gb = t.m_gradients.col(b);
				blocks[a * 4 + b] = t.m_volume * (t.m_mu * ga.dot(gb) * Eigen::Matrix3d::Identity() + t.m_mu * gb * ga.transpose() + t.m_lambda * ga * gb.transpose());
			}
		return;
	}
	btFemHyperelastic::Linearisation lin;
	btFemHyperelastic::linearise(t.m_model, t.m_lambda, t.m_mu, Eigen::Matrix3d::Identity(), t.m_gradients, t.m_volume, lin);
	for (int a = 0; a < 4; ++a)
		for (int b = 0; b < 4; ++b) blocks[a * 4 + b] = lin.m_stiffness.block<3, 3>(3 * a, 3 * b);
}
}  // namespace btFemTetKernels

#endif
