#ifndef BT_FEM_DIRECT_SOLVE_H
#define BT_FEM_DIRECT_SOLVE_H

// Exact solve of one body's step system A dv = b over its free nodes, by the block sparse LDL^T
// (btFemBlockLdlt, AMD ordering on the node graph). Used for small bodies instead of CG
// (btFemSolverSettings::m_directSolveMaxNodes), as CG's fallback when it hits its iteration cap
// (a mesh with slivers makes the system badly conditioned for the block preconditioners), and
// as a body's own preconditioner in the contact solve.

#include "btFemBlockLdlt.h"
#include "btFemBlockMatrix.h"

#include <Eigen/Core>
#include <vector>

/// Scratch kept between steps. The structure and the factorisation's ordering and symbolic
/// analysis depend only on the pattern and the fixed nodes, so they are built once and each
/// later step only writes values and factorises numerically.
struct btFemDirectSolveWorkspace
{
	std::vector<unsigned char> m_fixed;                ///< fixed flags the structure was built for
	const btFemSparsityPattern* m_pattern = nullptr;   ///< pattern the structure was built for
	std::vector<int> m_freeIndex;                      ///< node -> index among the free nodes, -1 if fixed
	std::vector<int> m_slotBlock;                      ///< per factorisation slot: the block of A it is read from
	btFemBlockLdlt m_ldlt;                             ///< A restricted to the free nodes
	bool m_factored = false;                           ///< m_ldlt holds a factorisation of the current structure
	Eigen::VectorXd m_rhs, m_solution;                 ///< b and dv restricted to the free DOFs
};

/// Solves A dv = b over the free nodes (dv = 0 on fixed ones). Returns false, leaving dv
/// unchanged, if the factorisation fails (A not positive definite on the free DOFs) or the
/// result is not finite. On success `relativeResidual` is |A dv - b| / max(|b|, referenceNorm)
/// over the free rows. Without `refactor`, the factorisation already in `work` is used if it was
/// built for A's pattern and these fixed nodes (the caller knows A has not changed since).
bool btFemSolveDirect(const btFemBlockMatrix& A, const Eigen::VectorXd& b, Eigen::VectorXd& dv, const std::vector<unsigned char>& fixed,
					  double referenceNorm, btFemDirectSolveWorkspace& work, double& relativeResidual, bool refactor = true);

/// Factorises A over its free nodes into `work` (for repeated btFemApplyDirect); false if A is
/// not positive definite there.
bool btFemFactorizeDirect(const btFemBlockMatrix& A, const std::vector<unsigned char>& fixed, btFemDirectSolveWorkspace& work);
/// Multiply-adds of one btFemSolveDirect of A (the structure is analysed here if it is not yet);
/// 0 when A has no free node or cannot be analysed.
double btFemDirectOperationCount(const btFemBlockMatrix& A, const std::vector<unsigned char>& fixed, btFemDirectSolveWorkspace& work);
/// x = A^-1 b with the factorisation of the last btFemFactorizeDirect (x = 0 on fixed nodes).
void btFemApplyDirect(btFemDirectSolveWorkspace& work, const Eigen::VectorXd& b, Eigen::VectorXd& x);

#endif
