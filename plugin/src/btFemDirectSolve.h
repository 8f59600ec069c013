#ifndef BT_FEM_DIRECT_SOLVE_H
#define BT_FEM_DIRECT_SOLVE_H

// Fallback of the implicit step: when CG hits its iteration cap (a mesh with slivers makes the
// system badly conditioned for the block preconditioners), a small system is solved exactly by
// a sparse LDL^T factorisation (Eigen's SimplicialLDLT, AMD ordering) of its free rows.

#include "btFemBlockMatrix.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <vector>

/// Scratch kept between steps. The matrix structure and the factorisation's ordering and
/// symbolic analysis depend only on the pattern and the fixed nodes, so they are built once and
/// each later step only writes values and factorises numerically.
struct btFemDirectSolveWorkspace
{
	std::vector<unsigned char> m_fixed;                ///< fixed flags the structure was built for
	const btFemSparsityPattern* m_pattern = nullptr;   ///< pattern the structure was built for
	std::vector<int> m_freeIndex;                      ///< node -> index among the free nodes, -1 if fixed
	std::vector<int> m_valueSlot;                      ///< per (block, r, c) of a stored entry: its index in the matrix values, in fill order
	Eigen::SparseMatrix<double> m_matrix;              ///< lower triangle of A restricted to the free DOFs
	Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> m_ldlt; ///< analysed once per structure
	Eigen::VectorXd m_rhs, m_solution;                 ///< b and dv restricted to the free DOFs
};

/// Solves A dv = b over the free nodes (dv = 0 on fixed ones). Returns false, leaving dv
/// unchanged, if the factorisation fails (A not positive definite on the free DOFs) or the
/// result is not finite. On success `relativeResidual` is |A dv - b| / max(|b|, referenceNorm).
bool btFemSolveDirect(const btFemBlockMatrix& A, const Eigen::VectorXd& b, Eigen::VectorXd& dv, const std::vector<unsigned char>& fixed,
					  double referenceNorm, btFemDirectSolveWorkspace& work, double& relativeResidual);

/// Factorises A over its free nodes into `work` (for repeated btFemApplyDirect); false if A is
/// not positive definite there.
bool btFemFactorizeDirect(const btFemBlockMatrix& A, const std::vector<unsigned char>& fixed, btFemDirectSolveWorkspace& work);
/// x = A^-1 b with the factorisation of the last btFemFactorizeDirect (x = 0 on fixed nodes).
void btFemApplyDirect(btFemDirectSolveWorkspace& work, const Eigen::VectorXd& b, Eigen::VectorXd& x);

#endif
