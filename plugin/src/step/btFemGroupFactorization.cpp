#include "btFemGroupFactorization.h"
#include "btFemStepContext.h"

#include <algorithm>

bool btFemGroupFactorization::bind(const std::vector<btFemStepBody>& bodies, const std::vector<size_t>& group)
{
	bool same = m_valid && group.size() == m_ids.size();
	for (size_t g = 0; same && g < group.size(); ++g) same = bodies[group[g]].m_id == m_ids[g] && *bodies[group[g]].m_fixed == m_fixed[g];
	if (!same) return false;
	m_group = group;
	m_position.assign(bodies.size(), -1);
	for (size_t g = 0; g < group.size(); ++g) m_position[group[g]] = int(g);
	return true;
}

bool btFemGroupFactorization::begin(const std::vector<btFemStepBody>& bodies, const std::vector<size_t>& group, int maxNodes)
{
	m_valid = false;
	m_group = group;
	m_position.assign(bodies.size(), -1);
	m_ids.clear();
	m_fixed.clear();
	m_freeDof.assign(group.size(), {});
	m_numDofs = 0;
	for (size_t g = 0; g < group.size(); ++g)
	{
		const btFemStepBody& body = bodies[group[g]];
		m_position[group[g]] = int(g);
		m_ids.push_back(body.m_id);
		m_fixed.push_back(*body.m_fixed);
		const std::vector<unsigned char>& fixed = *body.m_fixed;
		m_freeDof[g].assign(fixed.size(), -1);
		for (size_t i = 0; i < fixed.size(); ++i)
			if (!fixed[i])
			{
				m_freeDof[g][i] = m_numDofs;
				m_numDofs += 3;
			}
	}
	m_triplets.clear();
	return m_numDofs > 0 && m_numDofs <= 3 * maxNodes;
}

int btFemGroupFactorization::dof(int body, int node) const
{
	if (body < 0 || size_t(body) >= m_position.size() || m_position[size_t(body)] < 0) return -1;
	return m_freeDof[size_t(m_position[size_t(body)])][size_t(node)];
}

void btFemGroupFactorization::add(int row, int col, const Eigen::Matrix3d& block)
{
	// Lower triangle only; a block on the diagonal contributes its own lower half.
	for (int r = 0; r < 3; ++r)
		for (int c = 0; c < 3; ++c)
			if (col + c <= row + r) m_triplets.emplace_back(row + r, col + c, block(r, c));
}

void btFemGroupFactorization::addBody(size_t body, const btFemBlockMatrix& A)
{
	const btFemSparsityPattern& pattern = A.pattern();
	for (int i = 0; i < A.numRows(); ++i)
	{
		const int row = dof(int(body), i);
		if (row < 0) continue;
		for (int k = pattern.m_rowStart[size_t(i)]; k < pattern.m_rowStart[size_t(i) + 1]; ++k)
		{
			const int col = dof(int(body), pattern.m_column[size_t(k)]);
			if (col >= 0 && col <= row) add(row, col, A.block(k));
		}
	}
}

void btFemGroupFactorization::addTerms(const std::array<btFemContactTerm, 4>& terms, int count, const Eigen::Matrix3d& H)
{
	for (int i = 0; i < count; ++i)
	{
		const int row = dof(terms[size_t(i)].m_body, terms[size_t(i)].m_node);
		if (row < 0) continue;
		for (int j = 0; j < count; ++j)
		{
			const int col = dof(terms[size_t(j)].m_body, terms[size_t(j)].m_node);
			if (col < 0 || col > row) continue;
			add(row, col, terms[size_t(i)].m_coeff * terms[size_t(j)].m_coeff * H);
		}
	}
}

bool btFemGroupFactorization::factorize()
{
	m_valid = false;
	if (m_numDofs == 0) return false;
	m_matrix.resize(m_numDofs, m_numDofs);
	m_matrix.setFromTriplets(m_triplets.begin(), m_triplets.end());  // sums duplicates
	m_matrix.makeCompressed();
	// The ordering and symbolic analysis only depend on the pattern: redo them when the set of
	// contacts (or the group) changed it.
	const int* outer = m_matrix.outerIndexPtr();
	const int* inner = m_matrix.innerIndexPtr();
	const bool samePattern = m_analysedOuter.size() == size_t(m_numDofs + 1) && std::equal(outer, outer + m_numDofs + 1, m_analysedOuter.begin()) &&
							 m_analysedInner.size() == size_t(m_matrix.nonZeros()) && std::equal(inner, inner + m_matrix.nonZeros(), m_analysedInner.begin());
	if (!samePattern)
	{
		m_ldlt.analyzePattern(m_matrix);
		if (m_ldlt.info() != Eigen::Success) return false;
		m_analysedOuter.assign(outer, outer + m_numDofs + 1);
		m_analysedInner.assign(inner, inner + m_matrix.nonZeros());
	}
	m_ldlt.factorize(m_matrix);
	++m_numFactorizations;
	// The Newton matrix is SPD; a non-positive pivot means inverted elements made A indefinite.
	m_valid = m_ldlt.info() == Eigen::Success && (m_ldlt.vectorD().array() > 0).all();
	return m_valid;
}

void btFemGroupFactorization::apply(const std::vector<Eigen::VectorXd>& r, std::vector<Eigen::VectorXd>& z)
{
	m_rhs.resize(m_numDofs);
	for (size_t g = 0; g < m_group.size(); ++g)
		for (size_t i = 0; i < m_freeDof[g].size(); ++i)
			if (m_freeDof[g][i] >= 0) m_rhs.segment<3>(m_freeDof[g][i]) = r[m_group[g]].segment<3>(3 * Eigen::Index(i));
	m_solution = m_ldlt.solve(m_rhs);
	for (size_t g = 0; g < m_group.size(); ++g)
		for (size_t i = 0; i < m_freeDof[g].size(); ++i)
		{
			const size_t b = m_group[g];
			if (m_freeDof[g][i] >= 0)
				z[b].segment<3>(3 * Eigen::Index(i)) = m_solution.segment<3>(m_freeDof[g][i]);
			else
				z[b].segment<3>(3 * Eigen::Index(i)).setZero();
		}
}
