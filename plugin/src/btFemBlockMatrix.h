#ifndef BT_FEM_BLOCK_MATRIX_H
#define BT_FEM_BLOCK_MATRIX_H

#include "BulletFEM/btFemSharedSettings.h"

#include <Eigen/Core>
#include <vector>

/// Symmetric block-sparse matrix with 3x3 blocks on a fixed btFemSparsityPattern (rows are
/// nodes). Values live in one contiguous array so a matrix-vector product streams it once.
class btFemBlockMatrix
{
public:
	void reset(const btFemSparsityPattern& pattern);
	void setZero();
	Eigen::Matrix3d& block(int index) { return m_blocks[size_t(index)]; }
	const Eigen::Matrix3d& block(int index) const { return m_blocks[size_t(index)]; }
	const btFemSparsityPattern& pattern() const { return *m_pattern; }
	int numRows() const { return int(m_pattern->m_diagonal.size()); }
	/// y = A x (rows split over `threads`; each row is summed in pattern order, so the result does
	/// not depend on the thread count).
	void multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y, int threads = 1) const;
	/// y = A x with the rows where zeroRows[i] != 0 set to 0 (not computed); returns x . y, summed
	/// over fixed node chunks (btFemParallel::sumOverNodeChunks), in the same pass.
	double multiplyDot(const Eigen::VectorXd& x, Eigen::VectorXd& y, const std::vector<unsigned char>& zeroRows, int threads = 1) const;
	size_t memoryBytes() const { return m_blocks.size() * sizeof(Eigen::Matrix3d); }

private:
	const btFemSparsityPattern* m_pattern = nullptr; ///< owned by the shared settings
	std::vector<Eigen::Matrix3d> m_blocks;           ///< values, in pattern order
};

#endif
