#include "btFemDirectSolve.h"

#include <algorithm>
#include <cmath>

namespace
{
/// Calls visit(fi, fj, block, r, c) for every lower-triangle entry of the free rows, in a fixed order.
template <class Visit>
void forEachLowerEntry(const btFemBlockMatrix& A, const std::vector<int>& freeIndex, Visit visit)
{
	const btFemSparsityPattern& pattern = A.pattern();
	for (int i = 0; i < A.numRows(); ++i)
	{
		const int fi = freeIndex[size_t(i)];
		if (fi < 0) continue;
		for (int k = pattern.m_rowStart[size_t(i)]; k < pattern.m_rowStart[size_t(i) + 1]; ++k)
		{
			const int fj = freeIndex[size_t(pattern.m_column[size_t(k)])];
			if (fj < 0 || fj > fi) continue;
			for (int r = 0; r < 3; ++r)
				for (int c = 0; c < 3; ++c)
					if (3 * fj + c <= 3 * fi + r) visit(3 * fi + r, 3 * fj + c, k, r, c);
		}
	}
}

/// Builds the structure (free-node map, sparse matrix, value slots, symbolic factorisation).
bool buildStructure(const btFemBlockMatrix& A, const std::vector<unsigned char>& fixed, btFemDirectSolveWorkspace& work)
{
	const int rows = A.numRows();
	work.m_freeIndex.assign(size_t(rows), -1);
	int numFree = 0;
	for (int i = 0; i < rows; ++i)
		if (!fixed[size_t(i)]) work.m_freeIndex[size_t(i)] = numFree++;
	if (numFree == 0) return false;
	std::vector<Eigen::Triplet<double>> triplets;
	forEachLowerEntry(A, work.m_freeIndex, [&](int row, int col, int, int, int) { triplets.emplace_back(row, col, 1.0); });
	work.m_matrix.resize(3 * numFree, 3 * numFree);
	work.m_matrix.setFromTriplets(triplets.begin(), triplets.end());
	work.m_matrix.makeCompressed();
	work.m_valueSlot.clear();
	work.m_valueSlot.reserve(triplets.size());
	const double* values = work.m_matrix.valuePtr();
	forEachLowerEntry(A, work.m_freeIndex, [&](int row, int col, int, int, int) { work.m_valueSlot.push_back(int(&work.m_matrix.coeffRef(row, col) - values)); });
	work.m_ldlt.analyzePattern(work.m_matrix);
	if (work.m_ldlt.info() != Eigen::Success) return false;
	work.m_pattern = &A.pattern();
	work.m_fixed = fixed;
	return true;
}
}  // namespace

bool btFemSolveDirect(const btFemBlockMatrix& A, const Eigen::VectorXd& b, Eigen::VectorXd& dv, const std::vector<unsigned char>& fixed,
					  double referenceNorm, btFemDirectSolveWorkspace& work, double& relativeResidual)
{
	// The backward Euler matrix is positive definite: a non-positive pivot means it is not
	// (inverted elements with a negative stiffness), and the factorisation is no solution then.
	if (!btFemFactorizeDirect(A, fixed, work)) return false;
	Eigen::VectorXd x(dv.size());
	btFemApplyDirect(work, b, x);
	if (!work.m_solution.allFinite()) return false;
	// Residual with the full symmetric matrix (the stored lower half, mirrored).
	const Eigen::VectorXd r = work.m_matrix.selfadjointView<Eigen::Lower>() * work.m_solution - work.m_rhs;
	relativeResidual = r.norm() / std::max(work.m_rhs.norm(), referenceNorm > 0 ? referenceNorm : 1e-300);
	dv = x;
	return true;
}

bool btFemFactorizeDirect(const btFemBlockMatrix& A, const std::vector<unsigned char>& fixed, btFemDirectSolveWorkspace& work)
{
	if (work.m_pattern != &A.pattern() || work.m_fixed != fixed)
	{
		work.m_pattern = nullptr;
		if (!buildStructure(A, fixed, work)) return false;
	}
	double* values = work.m_matrix.valuePtr();
	std::fill(values, values + work.m_matrix.nonZeros(), 0.0);
	size_t slot = 0;
	forEachLowerEntry(A, work.m_freeIndex, [&](int, int, int k, int r, int c) { values[work.m_valueSlot[slot++]] = A.block(k)(r, c); });
	work.m_ldlt.factorize(work.m_matrix);
	return work.m_ldlt.info() == Eigen::Success && (work.m_ldlt.vectorD().array() > 0).all();
}

void btFemApplyDirect(btFemDirectSolveWorkspace& work, const Eigen::VectorXd& b, Eigen::VectorXd& x)
{
	const int rows = int(work.m_freeIndex.size());
	work.m_rhs.resize(work.m_matrix.rows());
	for (int i = 0; i < rows; ++i)
		if (work.m_freeIndex[size_t(i)] >= 0) work.m_rhs.segment<3>(3 * work.m_freeIndex[size_t(i)]) = b.segment<3>(3 * i);
	work.m_solution = work.m_ldlt.solve(work.m_rhs);
	for (int i = 0; i < rows; ++i)
	{
		const int fi = work.m_freeIndex[size_t(i)];
		if (fi >= 0)
			x.segment<3>(3 * i) = work.m_solution.segment<3>(3 * fi);
		else
			x.segment<3>(3 * i).setZero();
	}
}
