#include "btFemDirectSolve.h"

#include <algorithm>
#include <cmath>

namespace
{
/// Builds the structure (free-node map, the lower blocks of the free rows, symbolic factorisation).
bool buildStructure(const btFemBlockMatrix& A, const std::vector<unsigned char>& fixed, btFemDirectSolveWorkspace& work)
{
	const int rows = A.numRows();
	work.m_factored = false;
	work.m_freeIndex.assign(size_t(rows), -1);
	int numFree = 0;
	for (int i = 0; i < rows; ++i)
		if (!fixed[size_t(i)]) work.m_freeIndex[size_t(i)] = numFree++;
	if (numFree == 0) return false;
	const btFemSparsityPattern& pattern = A.pattern();
	std::vector<btFemBlockLdlt::Entry> entries;
	work.m_slotBlock.clear();
	for (int i = 0; i < rows; ++i)
	{
		const int fi = work.m_freeIndex[size_t(i)];
		if (fi < 0) continue;
		for (int k = pattern.m_rowStart[size_t(i)]; k < pattern.m_rowStart[size_t(i) + 1]; ++k)
		{
			const int fj = work.m_freeIndex[size_t(pattern.m_column[size_t(k)])];
			if (fj < 0 || fj > fi) continue;
			entries.push_back({fi, fj});
			work.m_slotBlock.push_back(k);
		}
	}
	if (!work.m_ldlt.analyze(numFree, entries)) return false;
	work.m_pattern = &A.pattern();
	work.m_fixed = fixed;
	return true;
}
}  // namespace

bool btFemSolveDirect(const btFemBlockMatrix& A, const Eigen::VectorXd& b, Eigen::VectorXd& dv, const std::vector<unsigned char>& fixed,
					  double referenceNorm, btFemDirectSolveWorkspace& work, double& relativeResidual, bool refactor)
{
	// The backward Euler matrix is positive definite: a pivot that is not means it is not
	// (inverted elements with a negative stiffness), and the factorisation is no solution then.
	const bool factored = !refactor && work.m_factored && work.m_pattern == &A.pattern() && work.m_fixed == fixed;
	if (!factored && !btFemFactorizeDirect(A, fixed, work)) return false;
	Eigen::VectorXd x(dv.size());
	btFemApplyDirect(work, b, x);
	if (!x.allFinite()) return false;
	// Residual over the free rows (fixed rows are not equations: dv is prescribed there).
	Eigen::VectorXd ax(x.size());
	A.multiplyDot(x, ax, fixed);
	double residual2 = 0, rhs2 = 0;
	for (int i = 0; i < A.numRows(); ++i)
		if (!fixed[size_t(i)])
		{
			residual2 += (ax.segment<3>(3 * i) - b.segment<3>(3 * i)).squaredNorm();
			rhs2 += b.segment<3>(3 * i).squaredNorm();
		}
	relativeResidual = std::sqrt(residual2) / std::max(std::sqrt(rhs2), referenceNorm > 0 ? referenceNorm : 1e-300);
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
	for (size_t slot = 0; slot < work.m_slotBlock.size(); ++slot) work.m_ldlt.value(int(slot)) = A.block(work.m_slotBlock[slot]);
	work.m_factored = work.m_ldlt.factorize();
	return work.m_factored;
}

double btFemDirectOperationCount(const btFemBlockMatrix& A, const std::vector<unsigned char>& fixed, btFemDirectSolveWorkspace& work)
{
	if (work.m_pattern != &A.pattern() || work.m_fixed != fixed)
	{
		work.m_pattern = nullptr;
		if (!buildStructure(A, fixed, work)) return 0;
	}
	return work.m_ldlt.operationCount();
}

void btFemApplyDirect(btFemDirectSolveWorkspace& work, const Eigen::VectorXd& b, Eigen::VectorXd& x)
{
	const int rows = int(work.m_freeIndex.size());
	work.m_rhs.resize(3 * Eigen::Index(work.m_ldlt.numBlocks()));
	for (int i = 0; i < rows; ++i)
		if (work.m_freeIndex[size_t(i)] >= 0) work.m_rhs.segment<3>(3 * work.m_freeIndex[size_t(i)]) = b.segment<3>(3 * i);
	work.m_ldlt.solve(work.m_rhs, work.m_solution);
	for (int i = 0; i < rows; ++i)
	{
		const int fi = work.m_freeIndex[size_t(i)];
		if (fi >= 0)
			x.segment<3>(3 * i) = work.m_solution.segment<3>(3 * fi);
		else
			x.segment<3>(3 * i).setZero();
	}
}
