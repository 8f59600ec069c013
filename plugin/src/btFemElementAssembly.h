#ifndef BT_FEM_ELEMENT_ASSEMBLY_H
#define BT_FEM_ELEMENT_ASSEMBLY_H

#include "BulletFEM/btFemSharedSettings.h"
#include "btFemBlockMatrix.h"

#include <Eigen/Core>
#include <vector>

/// The per-step tet work of the implicit integrator in two passes:
///
/// 1. elementPass, one tet at a time (any order, tets split over threads; each tet writes only
///    its own record): F, the polar rotation, the corner forces, the corner damping forces and
///    the rotated gradients r_a = R b_a of the warped stiffness.
/// 2. gatherRows, one node (matrix row) at a time (rows split over threads): the row's blocks
///    K_ab = V (lambda r_a r_b^T + mu r_b r_a^T + mu (r_a . r_b) I) of every tet around the node
///    and the node's summed corner forces, each from those tets in ascending tet order.
///
/// Every row is written once, in place, from records of nearby tets, instead of 16 scattered
/// read-modify-writes a tet over ~30 colours; and since each sum runs over a fixed list, the
/// result is the same for any thread count without colouring.
class btFemElementAssembly
{
public:
	explicit btFemElementAssembly(const btFemSharedSettings& shared);

	/// With `x`: F, the rotation when `updateRotations` (else `rotations` is read), the inverted
	/// count (det F <= 0) and the corner forces f_el = -V R sigma b_a. With `v`: the corner damping
	/// forces (beta + h) K'_t v_t. Always r = R b and the block scales (stiffCoeff + stiffDampingCoeff
	/// beta) V lambda, mu. Returns the number of inverted tets (0 without x). With `spinAhead` > 0
	/// (and updateRotations, x and v) each rotation is advanced by the tet's spin over that time:
	/// R = exp(spinAhead w) polar(F), w the skew part of the spatial velocity gradient. A new
	/// rotation within `hold` of the tet's current one (largest entry of the difference) is not
	/// taken; `turned`, when given, gets the number of tets whose rotation changed.
	int elementPass(const Eigen::VectorXd* x, const Eigen::VectorXd* v, std::vector<Eigen::Matrix3d>& rotations, bool updateRotations,
					double stiffCoeff, double stiffDampingCoeff, double h, int threads, double spinAhead = 0, double hold = 0, int* turned = nullptr);
	/// Row i of A = massCoeff M + massDampingCoeff alpha M + sum_t scale_t K'_t (when `matrix`),
	/// and node i of the corner force sums of the last elementPass (when the vectors are given;
	/// elasticForces needs a pass with x, dampingForce one with v).
	void gatherRows(double massCoeff, double massDampingCoeff, btFemBlockMatrix* matrix, Eigen::VectorXd* elasticForces,
					Eigen::VectorXd* dampingForce, int threads) const;

	size_t memoryBytes() const;

private:
	/// What elementPass leaves for gatherRows, per tet.
	struct TetRecord
	{
		Eigen::Matrix<double, 3, 4> m_rotatedGradients;  ///< r_a = R b_a
		Eigen::Matrix<double, 3, 4> m_elasticForce;      ///< f_el of each corner
		Eigen::Matrix<double, 3, 4> m_dampingForce;      ///< (beta + h) (K'_t v_t) of each corner
		double m_lambdaScale = 0;                        ///< stiffness coefficient * V lambda
		double m_muScale = 0;                            ///< stiffness coefficient * V mu
	};

	const btFemSharedSettings& m_shared;
	std::vector<TetRecord> m_records;
	std::vector<int> m_nodeTetStart;  ///< tets around node i: m_nodeTets[m_nodeTetStart[i] .. m_nodeTetStart[i+1])
	std::vector<int> m_nodeTets;      ///< 4 * tet + corner, ascending tet within a node
};

#endif
