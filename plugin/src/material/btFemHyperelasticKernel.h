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

/// Psi(F) of `model` (not Corotational) with small-strain Lame parameters lambda, mu: in closed
/// form from I_C and J (stable neo-Hookean) or from F's polar rotation R (fixed corotated,
/// mu |F - R|^2 + ...), no SVD.
double energyDensity(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F);
/// P(F) = dPsi/dF, in closed form likewise: mu'(1 - 1/(I_C + 1)) F + lambda'(J - alpha) cof F, or
/// 2 mu (F - R) + lambda (J - 1) cof F.
Eigen::Matrix3d firstPiolaStress(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F);
/// The tet's projected stiffness V B^T [dP/dF]_+ B (`gradients` b_a the rest shape gradients,
/// `volume` V) from the analytic eigensystem. `frame`, when given, is the right singular frame V
/// of the tet's last stiffness and gets this one's: the SVD then starts from it (warmStartedSvd).
void projectedStiffness(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, const Eigen::Matrix<double, 3, 4>& gradients,
						double volume, Eigen::Matrix<double, 12, 12>& stiffness, Eigen::Matrix3d* frame = nullptr);
/// Psi, P and the projected stiffness together.
void linearise(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, const Eigen::Matrix<double, 3, 4>& gradients,
			   double volume, Linearisation& out, Eigen::Matrix3d* frame = nullptr);
/// dP/dF as a 9x9 matrix on column-major vec(F), from the eigensystem; `project` clamps its
/// negative eigenvalues to 0 (what linearise uses). For tests and diagnostics.
Eigen::Matrix<double, 9, 9> stressDerivative(btFemMaterialModel model, double lambda, double mu, const Eigen::Matrix3d& F, bool project);
/// F = U diag(s) V^T with U, V proper rotations and s sorted by magnitude, |s_0| >= |s_1| >= |s_2|;
/// only s_2 may be negative (an inverted F).
void signedSvd(const Eigen::Matrix3d& F, Eigen::Matrix3d& U, Eigen::Vector3d& s, Eigen::Matrix3d& V);
/// The same decomposition (s unsorted, all > 0) for a well-conditioned, uninverted F, from the
/// eigenvectors of F^T F found by cyclic Jacobi rotations starting at the frame in V (a tet's
/// last one: F^T F is then nearly diagonal in it). Falls back to signedSvd (sorted) for an
/// inverted or nearly flat F, or when the rotations do not converge.
void warmStartedSvd(const Eigen::Matrix3d& F, Eigen::Matrix3d& U, Eigen::Vector3d& s, Eigen::Matrix3d& V);
}  // namespace btFemHyperelastic

#endif
