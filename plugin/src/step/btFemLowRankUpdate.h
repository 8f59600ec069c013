#ifndef BT_FEM_LOW_RANK_UPDATE_H
#define BT_FEM_LOW_RANK_UPDATE_H

// A factorised matrix H0 corrected for a change confined to a few of its block rows,
// H = H0 + P^T D P with P selecting the blocks S that the change touches, by the Woodbury
// identity:
//
//   H^-1 r = z - Y D (I + G D)^-1 P z,   z = H0^-1 r,  Y = H0^-1 P^T,  G = P Y.
//
// Why: between two Newton iterations of a contact solve only the contact terms of the Newton
// matrix change (the bodies' own blocks are fixed within a substep), and they change by orders
// of magnitude as gaps close, so a kept factorisation stops being a good PCG preconditioner
// after one step (measured on a ball resting on a box: 1 iteration with a fresh factorisation,
// 7-10 with the one of the iteration before). The terms touch a few surface nodes: the
// correction costs three solves per such node, once per factorisation (the columns of Y are
// kept), and a dense system the size of S per Newton iteration, far less than refactorising.

#include <Eigen/Core>
#include <Eigen/LU>
#include <functional>
#include <vector>

/// A 3x3 block of a symmetric matrix's lower triangle, at block (row, col), row >= col; a
/// diagonal block is whole.
struct btFemBlockTriplet
{
	int m_row = 0;
	int m_col = 0;
	Eigen::Matrix3d m_value = Eigen::Matrix3d::Zero();
};

class btFemLowRankUpdate
{
public:
	using Solve = std::function<void(const Eigen::VectorXd& b, Eigen::VectorXd& x)>;  ///< x = H0^-1 b

	/// Forgets the kept columns and the correction (H0 was refactorised).
	void clear();
	/// Sets D from its lower-triangle blocks (duplicates summed, blocks of zero dropped) for an H0
	/// of `numDofs` unknowns. False, with no correction set, when the new columns of Y and the
	/// dense system would cost more than `maxCost` multiply-adds (refactorising is cheaper) or
	/// the system is singular. `solveCost`: multiply-adds of one solve with H0.
	bool set(std::vector<btFemBlockTriplet> change, int numDofs, const Solve& solve, double solveCost, double maxCost);
	/// z = H0^-1 r in, H^-1 r out.
	void apply(Eigen::VectorXd& z) const;
	/// Unknowns the correction touches (0: none set, H = H0).
	int size() const { return int(m_dofs.size()); }
	/// Multiply-adds apply() adds to a solve.
	double applyCost() const;

private:
	// Row-major dense types: not the MatrixXd instantiations libompl carries (built with other
	// Eigen settings, which ours would interpose; docs/contact.md, the volume projection).
	using Dense = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

	/// Computes the columns of Y for the blocks of S not kept yet.
	void addColumns(const std::vector<int>& blocks, int numDofs, const Solve& solve);

	std::vector<int> m_columnOf;            ///< block -> its first column in m_columns, -1 if none kept
	std::vector<Eigen::VectorXd> m_columns; ///< H0^-1 e_d for the kept blocks' DOFs d
	std::vector<int> m_dofs;                ///< the DOFs of S, in order
	Dense m_y;                              ///< Y: the kept columns of S's DOFs
	Dense m_d;                              ///< D on S
	Eigen::PartialPivLU<Dense> m_lu;        ///< I + G D, factorised
	mutable Eigen::VectorXd m_t;            ///< apply() scratch
};

#endif
