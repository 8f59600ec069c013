#ifndef BT_FEM_BLOCK_LDLT_H
#define BT_FEM_BLOCK_LDLT_H

// Sparse LDL^T of a symmetric positive definite matrix made of 3x3 blocks (one block row per
// node; a rigid body's six unknowns are two block rows), A = P^T L D L^T P with L unit lower
// block-triangular and D block diagonal. The same up-looking algorithm as a scalar LDL^T
// (Davis's LDL, Eigen's SimplicialLDLT), on blocks: one index lookup moves 9 numbers, and the
// inner products are fixed-size 3x3 kernels. On the FEM step matrices that is several times
// fewer instructions than the scalar factorisation of the same matrix.
//
// Use: analyze() once per pattern (fill-reducing ordering on the block graph, elimination tree,
// column counts), then per matrix: write the blocks by slot, factorize(), solve() any number of
// right-hand sides.

#include <Eigen/Core>
#include <utility>
#include <vector>

class btFemBlockLdlt
{
public:
	/// A lower-triangle block entry (row >= col, block indices). A diagonal block is stored whole.
	struct Entry
	{
		int m_row = 0;
		int m_col = 0;
	};

	/// Symbolic analysis of an n-block matrix whose lower triangle has these entries (each once,
	/// the diagonal included; entry i is written through slot i). Returns false when an entry is
	/// out of range, above the diagonal or repeated, or a diagonal block is missing.
	bool analyze(int numBlocks, const std::vector<Entry>& lowerEntries);
	/// Same entries as the last analyze(): the analysis still holds.
	bool samePattern(int numBlocks, const std::vector<Entry>& lowerEntries) const;

	int numBlocks() const { return m_numBlocks; }
	/// Block of entry `slot` (as passed to analyze), in A's own (row, col) orientation.
	Eigen::Matrix3d& value(int slot) { return m_values[size_t(slot)]; }
	void setZero();

	/// Numeric factorisation of the values written. False when A is not positive definite (a
	/// pivot block is not) or not finite; solve() is then unusable until the next success.
	bool factorize();
	bool valid() const { return m_valid; }

	/// x = A^-1 b, both of 3 numBlocks() entries (x may alias b).
	void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const;

	/// Blocks of L below the diagonal (for statistics and tests).
	int numFactorBlocks() const { return int(m_lRow.size()); }
	/// Multiply-adds of one factorize() and one solve(), from the analysed pattern: what a
	/// caller weighs against an iterative solve of the same system.
	double operationCount() const;
	/// The part of operationCount() that one solve() costs (the rest is the factorisation).
	double solveOperationCount() const;

private:
	int m_numBlocks = 0;
	std::vector<Entry> m_entries;           ///< the analysed pattern, as given
	std::vector<int> m_newIndex;            ///< block -> its position in the elimination order
	// A's upper triangle in elimination order, by column: (row <= col) with the slot it is read
	// from and whether that block is stored transposed (it was given as (col, row)).
	std::vector<int> m_colStart;
	std::vector<int> m_upperRow, m_upperSlot;
	std::vector<unsigned char> m_upperTransposed;
	std::vector<int> m_parent;              ///< elimination tree
	std::vector<int> m_lStart;              ///< column starts of L's strictly lower blocks
	std::vector<int> m_lRow;                ///< row of each block of L
	std::vector<Eigen::Matrix3d> m_lValues; ///< blocks of L
	std::vector<Eigen::Matrix3d> m_dInverse; ///< D^-1, per block
	std::vector<Eigen::Matrix3d> m_values;  ///< A's blocks, by slot
	bool m_valid = false;
	// Factorisation scratch.
	std::vector<Eigen::Matrix3d> m_work;
	std::vector<int> m_flag, m_pattern, m_count;
	mutable Eigen::VectorXd m_z;
};

#endif
