#ifndef BT_FEM_PRINCIPAL_STRESS_H
#define BT_FEM_PRINCIPAL_STRESS_H

// The stress fracture compares with a material's toughness: a tet's Cauchy stress under its own
// model, and its largest eigenvalue with the direction it pulls along.

#include "BulletFEM/btFemSharedSettings.h"
#include "btFemRotation.h"
#include "btFemTetKernels.h"

#include <Eigen/Eigenvalues>

/// The largest principal stress of a tet and its unit direction (world frame).
struct btFemPrincipalStress
{
	double m_value = 0;                            ///< largest eigenvalue of the Cauchy stress (Pa)
	Eigen::Vector3d m_direction = Eigen::Vector3d::UnitX(); ///< its unit eigenvector
	bool m_valid = false;                          ///< false for an inverted or flat tet (no stress defined)
};

/// Cauchy stress of tet t at positions x. Corotational: the linear stress of the corotated strain
/// turned back to the world, R sigma(eps) R^T (what the stiffness-warped forces act with; its
/// principal values are those of the strain's stress). Hyperelastic: P F^T / det F of the model's
/// first Piola stress (symmetric for these isotropic energies). `rotationGuess` warm-starts the
/// polar decomposition (the tet's rotation of the last substep).
inline btFemPrincipalStress btFemTetPrincipalStress(const btFemTetRestData& t, const Eigen::VectorXd& x, const Eigen::Matrix3d& rotationGuess)
{
	btFemPrincipalStress out;
	const Eigen::Matrix3d F = btFemTetKernels::deformationGradient(t, x);
	const double J = F.determinant();
	if (!(J > 1e-6) || !F.allFinite()) return out;
	Eigen::Matrix3d sigma;
	if (t.m_model == btFemMaterialModel::Corotational)
	{
		const Eigen::Matrix3d R = btFemPolarRotation(F, rotationGuess);
		sigma = R * btFemTetKernels::stress(t, btFemTetKernels::corotatedStrain(R, F)) * R.transpose();
	}
	else
	{
		const Eigen::Matrix3d P = btFemHyperelastic::firstPiolaStress(t.m_model, t.m_lambda, t.m_mu, F);
		sigma = P * F.transpose() / J;
	}
	Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
	eigen.compute(0.5 * (sigma + sigma.transpose()));
	out.m_value = eigen.eigenvalues()(2);
	out.m_direction = eigen.eigenvectors().col(2).normalized();
	out.m_valid = std::isfinite(out.m_value) && out.m_direction.allFinite();
	return out;
}

#endif
