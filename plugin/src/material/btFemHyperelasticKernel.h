#ifndef BT_FEM_HYPERELASTIC_KERNEL_H
#define BT_FEM_HYPERELASTIC_KERNEL_H

// The per-tet kernel of the hyperelastic models (btFemMaterialModel other than Corotational):
// energy density, first Piola-Kirchhoff stress and the stiffness of one tet from its
// deformation gradient F, with the Hessian projected to positive semi-definite through its
// analytic eigensystem (btFemIsotropicEnergy.h), so every step system stays SPD whatever F is.
// The corotational model keeps its own kernel (btFemTetKernels.h): the stiffness-warped matrix
// of the paper, which is not its energy's Hessian.

#include "BulletFEM/btFemMaterial.h"

#include <Eigen/Core>

namespace btFemHyperelastic
{
/// One tet's energy, stress and stiffness at a deformation F (its linearisation there).
struct Linearisation
{
	double m_energyDensity = 0;                       ///< Psi(F) (J/m^3), 0 at rest
	Eigen::Matrix3d m_stress;                         ///< P = dPsi/dF (Pa)
	Eigen::Matrix<double, 12, 12> m_stiffness;        ///< V B^T [dP/dF]_+ B: node a's 3 rows at 3a (N/m)
};

/// Psi(F) of `model` (not Corotational) with small-strain Lame parameters lambda, mu.
double energyDensity(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F);
/// P(F) = dPsi/dF.
Eigen::Matrix3d firstPiolaStress(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F);
/// Psi, P and the tet's projected stiffness (`gradients` b_a the rest shape gradients, `volume` V).
void linearise(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, const Eigen::Matrix<double, 3, 4>& gradients,
			   double volume, Linearisation& out);
/// dP/dF as a 9x9 matrix on column-major vec(F), from the eigensystem; `project` clamps its
/// negative eigenvalues to 0 (what linearise uses). For tests and diagnostics.
Eigen::Matrix<double, 9, 9> stressDerivative(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, bool project);
/// F = U diag(s) V^T with U, V proper rotations and s sorted by magnitude, |s_0| >= |s_1| >= |s_2|;
/// only s_2 may be negative (an inverted F).
void signedSvd(const Eigen::Matrix3d& F, Eigen::Matrix3d& U, Eigen::Vector3d& s, Eigen::Matrix3d& V);
}  // namespace btFemHyperelastic

#endif
