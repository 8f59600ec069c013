#ifndef BT_FEM_ELEMENT_ASSEMBLY_H
#define BT_FEM_ELEMENT_ASSEMBLY_H

#include "BulletFEM/btFemSharedSettings.h"
#include "btFemBlockMatrix.h"

#include <Eigen/Core>
#include <vector>

/// The per-step tet work of the implicit integrator in two passes, through each tet's material
/// kernel (btFemTetKernels.h for the corotational model, btFemHyperelasticKernel.h for the others):
///
/// 1. elementPass, one tet at a time (any order, tets split over threads; each tet writes only
///    its own record): F, the polar rotation, the corner forces, the corner damping forces and
///    the rotated gradients r_a = R b_a of the warped stiffness; for a hyperelastic tet, its
///    linearisation (energy, stress and projected 12x12 stiffness at a point) instead of r.
/// 2. gatherRows, one node (matrix row) at a time (rows split over threads): the row's blocks
///    K_ab = V (lambda r_a r_b^T + mu r_b r_a^T + mu (r_a . r_b) I) of every tet around the node
///    and the node's summed corner forces, each from those tets in ascending tet order.
///
/// Every row is written once, in place, from records of nearby tets, instead of 16 scattered
/// read-modify-writes a tet over ~30 colours; and since each sum runs over a fixed list, the
/// result is the same for any thread count without colouring.
/// What one element pass reads and computes (see btFemElementAssembly::elementPass).
struct btFemElementPassInput
{
	const Eigen::VectorXd* m_positions = nullptr;           ///< x: F and the corner forces (none without)
	const Eigen::VectorXd* m_velocities = nullptr;          ///< v: the corner damping forces (none without)
	const Eigen::VectorXd* m_linearisationPoint = nullptr;  ///< hyperelastic tets: linearise here instead of at x
	bool m_updateRotations = false;  ///< corotational tets: R = polar(F(x)) (else `rotations` is read)
	bool m_linearise = false;        ///< hyperelastic tets: a new linearisation (else x's exact forces, and K kept)
	double m_stiffCoeff = 0;         ///< the blocks' scale: stiffCoeff + stiffDampingCoeff beta
	double m_stiffDampingCoeff = 0;
	double m_h = 0;                  ///< the damping forces' (beta + h)
	int m_threads = 1;
	double m_spinAhead = 0;          ///< advance each new rotation by the tet's spin over this time (s)
	double m_hold = 0;               ///< keep a tet's rotation when the new one is within this
	double m_stiffnessHold = 0;      ///< a hyperelastic tet keeps its stiffness while F is within this of where it was taken
};

class btFemElementAssembly
{
public:
	explicit btFemElementAssembly(const btFemSharedSettings& shared);

	/// Corotational tets. With x: F, the rotation when m_updateRotations (else `rotations` is
	/// read), the inverted count (det F <= 0) and the corner forces f_el = -V R sigma b_a. With v:
	/// the corner damping forces (beta + h) K'_t v_t. Always r = R b and the block scales
	/// (stiffCoeff + stiffDampingCoeff beta) V lambda, mu. With m_spinAhead > 0 (and
	/// m_updateRotations, x and v) each rotation is advanced by the tet's spin over that time:
	/// R = exp(spinAhead w) polar(F), w the skew part of the spatial velocity gradient. A new
	/// rotation within m_hold of the tet's current one (largest entry of the difference) is not
	/// taken.
	/// Hyperelastic tets. With m_linearise: a new linearisation at m_linearisationPoint (or x),
	/// and the corner forces of that quadratic model at x (x's exact forces when x is the
	/// point; its K is kept while F stays within m_stiffnessHold of K's own); without, x's exact
	/// forces and the last linearisation's K. With v: (beta + h) K v_t.
	/// Returns the number of inverted tets (0 without x); `turned`, when given, gets the number of
	/// tets whose rotation or linearisation changed.
	int elementPass(const btFemElementPassInput& in, std::vector<Eigen::Matrix3d>& rotations, int* turned = nullptr);
	/// Row i of A = massCoeff M + massDampingCoeff alpha M + sum_t scale_t K'_t (when `matrix`),
	/// and node i of the corner force sums of the last elementPass (when the vectors are given;
	/// elasticForces needs a pass with x, dampingForce one with v).
	void gatherRows(double massCoeff, double massDampingCoeff, btFemBlockMatrix* matrix, Eigen::VectorXd* elasticForces,
					Eigen::VectorXd* dampingForce, int threads) const;

	/// Whether any tet has a hyperelastic model (otherwise the passes are the corotational ones alone).
	bool hasHyperelasticTets() const { return !m_hyper.empty(); }
	bool isHyperelastic(size_t tet) const { return !m_hyperSlot.empty() && m_hyperSlot[tet] >= 0; }
	/// A hyperelastic tet's distance from its linearisation at deformation F: the largest entry
	/// of F - F_lin (the model's error grows with its cube).
	double linearisationLag(size_t tet, const Eigen::Matrix3d& F) const;
	/// A hyperelastic tet's V Psi(F(x)) less its linearised (quadratic) model's energy at x.
	double energyGap(size_t tet, const Eigen::VectorXd& x) const;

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
		double m_hyperScale = 0;                         ///< a hyperelastic tet's stiffness coefficient (its K holds V)
	};

	/// A hyperelastic tet's linearisation at its corner positions X, the quadratic model
	///   V Psi(x) ~ m_energy - m_force . (x_t - m_corners) + 1/2 (x_t - m_corners)^T K (x_t - m_corners).
	struct HyperRecord
	{
		Eigen::Matrix<double, 3, 4> m_corners;         ///< X: the tet's node positions there
		Eigen::Matrix3d m_deformation;                 ///< F(X)
		Eigen::Matrix3d m_stiffnessDeformation;        ///< the F that m_stiffness was computed at (within m_stiffnessHold of F(X))
		Eigen::Matrix3d m_frame = Eigen::Matrix3d::Identity();  ///< its right singular frame V (the next SVD's warm start)
		Eigen::Matrix<double, 3, 4> m_force;           ///< -V P(F(X)) b_a of each corner
		double m_energy = 0;                           ///< V Psi(F(X))
		Eigen::Matrix<double, 12, 12> m_stiffness;     ///< V B^T [dP/dF]_+ B at m_stiffnessDeformation
	};

	/// Linearises hyperelastic tet `e` at the corners of `point`: energy and force there, and the
	/// stiffness anew unless F is within `stiffnessHold` of the stiffness's own. True if it was.
	bool lineariseTet(size_t e, const Eigen::VectorXd& point, double stiffnessHold);
	/// elementPass's work on hyperelastic tet `e`; adds to the pass's inverted and turned counts.
	void hyperelasticTet(size_t e, const btFemElementPassInput& in, int& inverted, int& turned);

	const btFemSharedSettings& m_shared;
	std::vector<TetRecord> m_records;
	std::vector<int> m_nodeTetStart;  ///< tets around node i: m_nodeTets[m_nodeTetStart[i] .. m_nodeTetStart[i+1])
	std::vector<int> m_nodeTets;      ///< 4 * tet + corner, ascending tet within a node
	std::vector<int> m_hyperSlot;     ///< each tet's index into m_hyper, -1 for a corotational tet (empty: none is hyperelastic)
	std::vector<HyperRecord> m_hyper; ///< the hyperelastic tets' linearisations
};

#endif
