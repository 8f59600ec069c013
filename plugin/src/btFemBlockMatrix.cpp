#include "btFemBlockMatrix.h"

#include "btFemParallel.h"

void btFemBlockMatrix::reset(const btFemSparsityPattern& pattern)
{
	m_pattern = &pattern;
	m_blocks.assign(pattern.m_column.size(), Eigen::Matrix3d::Zero());
}

void btFemBlockMatrix::setZero()
{
	for (Eigen::Matrix3d& b : m_blocks) b.setZero();
}

void btFemBlockMatrix::multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y, int threads) const
{
	const int n = numRows();
	const int* rowStart = m_pattern->m_rowStart.data();
	const int* column = m_pattern->m_column.data();
	const Eigen::Matrix3d* blocks = m_blocks.data();
	y.resize(3 * n);
	btFemParallel::forRange(btFemParallel::threadsFor(threads, n), n, [&](Eigen::Index first, Eigen::Index last) {
		for (Eigen::Index i = first; i < last; ++i)
		{
			Eigen::Vector3d sum = Eigen::Vector3d::Zero();
			for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) sum.noalias() += blocks[k] * x.segment<3>(3 * column[k]);
			y.segment<3>(3 * i) = sum;
		}
	});
}

double btFemBlockMatrix::multiplyDot(const Eigen::VectorXd& x, Eigen::VectorXd& y, const std::vector<unsigned char>& zeroRows, int threads) const
{
	const int n = numRows();
	const int* rowStart = m_pattern->m_rowStart.data();
	const int* column = m_pattern->m_column.data();
	const Eigen::Matrix3d* blocks = m_blocks.data();
	const unsigned char* zero = zeroRows.data();
	y.resize(3 * n);
	return btFemParallel::sumOverNodeChunks(btFemParallel::threadsFor(threads, n), n, [&](Eigen::Index first, Eigen::Index last) {
		double dot = 0;
		for (Eigen::Index i = first; i < last; ++i)
		{
			if (zero[i])
			{
				y.segment<3>(3 * i).setZero();
				continue;
			}
			Eigen::Vector3d sum = Eigen::Vector3d::Zero();
			for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) sum.noalias() += blocks[k] * x.segment<3>(3 * column[k]);
			y.segment<3>(3 * i) = sum;
			dot += x.segment<3>(3 * i).dot(sum);
		}
		return dot;
	});
}
