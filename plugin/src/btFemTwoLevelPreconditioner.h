#ifndef BT_FEM_TWO_LEVEL_PRECONDITIONER_H
#define BT_FEM_TWO_LEVEL_PRECONDITIONER_H

#include "btFemBlockMatrix.h"

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <vector>

/// Two-level preconditioner for the filtered FEM system: block Jacobi plus an exact coarse
/// solve on the rigid-body modes of node aggregates (unsmoothed aggregation with the
/// elasticity near-null space), combined additively
///   M^-1 = D^-1 + Q,  Q = P (P^T A P)^-1 P^T,
/// which is SPD (D^-1 SPD on the free unknowns, Q positive semi-definite) and costs no extra
/// matrix product per CG iteration.
///
/// Why: block Jacobi alone needs O(length / element size) CG iterations on long, stiff bodies,
/// because their low modes (bending, twisting) are smooth. Each aggregate's 3 translations and
/// 3 rotations represent those modes, so the iteration count no longer grows with refinement.
///
/// Aggregates depend only on the matrix pattern and the fixed set (rebuilt when either
/// changes); the modes use the current positions; the coarse matrix P^T A P is rebuilt and
/// refactorised (sparse LDLT, symbolic analysis kept) every time update() is called.
class btFemTwoLevelPreconditioner
{
public:
	/// Prepares the coarse level for matrix A (fixed rows and columns treated as removed).
	/// Returns false when the coarse factorisation failed (the caller then falls back to Jacobi).
	bool update(const btFemBlockMatrix& A, const Eigen::VectorXd& positions, const std::vector<unsigned char>& fixed, int aggregateSize,
				int threads);
	/// z = M^-1 r; `inverseDiagonal` is the block-Jacobi part D^-1 (zero at fixed nodes).
	void apply(const std::vector<Eigen::Matrix3d>& inverseDiagonal, const Eigen::VectorXd& r, Eigen::VectorXd& z, int threads);
	/// apply() with the prolongation fused into the block-Jacobi pass; returns r . z (summed over
	/// fixed node chunks).
	double applyDot(const std::vector<Eigen::Matrix3d>& inverseDiagonal, const Eigen::VectorXd& r, Eigen::VectorXd& z, int threads);

	/// True when the aggregates were built for this pattern, fixed set and aggregate size.
	bool builtFor(const btFemSparsityPattern& pattern, const std::vector<unsigned char>& fixed, int aggregateSize) const
	{
		return m_pattern == &pattern && m_aggregateSize == aggregateSize && m_fixed == fixed;
	}
	int numAggregates() const { return int(m_numModes.size()); }
	int numCoarseDofs() const { return m_numCoarseDofs; }
	size_t memoryBytes() const;

private:
	void buildAggregates(const btFemSparsityPattern& pattern, const std::vector<unsigned char>& fixed, int aggregateSize);
	void buildCoarsePattern(const btFemSparsityPattern& pattern);
	/// Arms of the rotation modes and the number of modes of each aggregate; true if the counts changed.
	bool computeModes(const Eigen::VectorXd& positions);
	void buildCoarseMatrixLayout();
	void assembleCoarse(const btFemBlockMatrix& A, int threads);
	/// c = P^T r.
	void restrictVector(const Eigen::VectorXd& r, Eigen::VectorXd& c, int threads) const;
	/// z = P c (overwrites; zero at fixed nodes).
	void prolong(const Eigen::VectorXd& c, Eigen::VectorXd& z, int threads) const;
	/// z = Q r.
	void coarseCorrection(const Eigen::VectorXd& r, Eigen::VectorXd& z, int threads);

	using Block6 = Eigen::Matrix<double, 6, 6>;
	const btFemSparsityPattern* m_pattern = nullptr; ///< pattern the aggregates were built for
	std::vector<unsigned char> m_fixed;              ///< fixed set the aggregates were built for
	int m_aggregateSize = 0;                         ///< target size they were built for
	std::vector<int> m_nodeAggregate;                ///< aggregate of each node, -1 when fixed
	std::vector<int> m_aggregateStart;               ///< CSR: nodes of aggregate a at m_aggregateNodes[start[a] .. start[a+1])
	std::vector<int> m_aggregateNodes;               ///< nodes, aggregate by aggregate, ascending
	std::vector<int> m_coarseRowStart;               ///< CSR of aggregate adjacency (coarse block pattern)
	std::vector<int> m_coarseColumn;                 ///< neighbouring aggregate of each coarse block
	std::vector<int> m_fineToCoarse;                 ///< coarse block of each fine block (-1: touches a fixed node)
	std::vector<Eigen::Vector3d> m_arm;              ///< (x_i - centroid) / radius of each node's aggregate
	std::vector<int> m_numModes;                     ///< 6, or 3 when the aggregate's nodes are (nearly) collinear
	std::vector<int> m_coarseOffset;                 ///< first coarse unknown of each aggregate
	int m_numCoarseDofs = 0;
	std::vector<Block6> m_coarseBlocks;              ///< P_I^T A P_J in coarse-pattern order
	std::vector<int> m_valueIndex;                   ///< 36 per coarse block: index into the sparse matrix values, -1 above the diagonal
	Eigen::SparseMatrix<double> m_coarse;            ///< lower triangle of P^T A P
	Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> m_factor; ///< its factorisation
	bool m_analysed = false;                         ///< symbolic analysis done for the current layout
	Eigen::VectorXd m_rc, m_ec, m_c;                ///< scratch
};

#endif
