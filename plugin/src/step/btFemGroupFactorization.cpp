#include "btFemGroupFactorization.h"
#include "btFemStepContext.h"

#include <algorithm>
#include <limits>

namespace
{
const size_t kNoTerms = std::numeric_limits<size_t>::max();
}

bool btFemGroupFactorization::bind(const std::vector<btFemStepBody>& bodies, const std::vector<size_t>& group, const std::vector<size_t>& rigids)
{
	bool same = m_valid && group.size() == m_ids.size() && rigids == m_rigids;
	for (size_t g = 0; same && g < group.size(); ++g) same = bodies[group[g]].m_id == m_ids[g] && *bodies[group[g]].m_fixed == m_fixed[g];
	if (!same) return false;
	m_group = group;
	m_position.assign(bodies.size(), -1);
	for (size_t g = 0; g < group.size(); ++g) m_position[group[g]] = int(g);
	return true;
}

bool btFemGroupFactorization::begin(const std::vector<btFemStepBody>& bodies, const std::vector<size_t>& group, const std::vector<size_t>& rigids, int maxNodes)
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
	const int femDofs = m_numDofs;
	m_rigids = rigids;
	m_rigidDof.clear();
	for (size_t k = 0; k < rigids.size(); ++k)
	{
		m_rigidDof.push_back(m_numDofs);
		m_numDofs += 6;
	}
	m_triplets.clear();
	m_target = &m_triplets;
	m_termsBegin = kNoTerms;
	return m_numDofs > 0 && femDofs <= 3 * maxNodes;
}

int btFemGroupFactorization::dof(int body, int node) const
{
	if (body < 0 || size_t(body) >= m_position.size() || m_position[size_t(body)] < 0) return -1;
	return m_freeDof[size_t(m_position[size_t(body)])][size_t(node)];
}

void btFemGroupFactorization::add(int row, int col, const Eigen::MatrixXd& block)
{
	// Lower triangle only: the blocks above the diagonal are the transposes of those below.
	for (int br = 0; br < int(block.rows()) / 3; ++br)
		for (int bc = 0; bc < int(block.cols()) / 3; ++bc)
		{
			const int r = row / 3 + br, c = col / 3 + bc;
			if (c <= r) m_target->push_back({r, c, block.block<3, 3>(3 * br, 3 * bc)});
		}
}

void btFemGroupFactorization::addRigid(size_t entry, const Eigen::Matrix<double, 6, 6>& M)
{
	for (size_t k = 0; k < m_rigids.size(); ++k)
		if (m_rigids[k] == entry) add(m_rigidDof[k], m_rigidDof[k], M);
}

void btFemGroupFactorization::addRigidBlock(size_t entryA, size_t entryB, const Eigen::Matrix<double, 6, 6>& H)
{
	int a = -1, b = -1;
	for (size_t k = 0; k < m_rigids.size(); ++k)
	{
		if (m_rigids[k] == entryA) a = m_rigidDof[k];
		if (m_rigids[k] == entryB) b = m_rigidDof[k];
	}
	if (a >= 0 && b >= a) add(b, a, H.transpose());  // (b, a) is the lower one; add() keeps the blocks on or below the diagonal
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
			if (col >= 0 && col <= row) m_triplets.push_back({row / 3, col / 3, A.block(k)});
		}
	}
}

void btFemGroupFactorization::beginTerms() { m_termsBegin = m_triplets.size(); }

void btFemGroupFactorization::addTerms(const std::array<btFemContactTerm, 4>& terms, int count, const btFemRigidTerm& rigid, const Eigen::Matrix3d& H)
{
	// The relative position's Jacobian: c_i I on each FEM term's node (3 DOFs), the rigid term's
	// 3 x 6 jacobian() on its body's unknowns. J^T H J block by block, the lower triangle.
	std::array<std::pair<int, double>, 4> nodes;
	int numNodes = 0;
	for (int i = 0; i < count; ++i)
	{
		const int dofStart = dof(terms[size_t(i)].m_body, terms[size_t(i)].m_node);
		if (dofStart >= 0) nodes[size_t(numNodes++)] = {dofStart, terms[size_t(i)].m_coeff};
	}
	for (int i = 0; i < numNodes; ++i)
		for (int j = 0; j < numNodes; ++j)
			if (nodes[size_t(j)].first <= nodes[size_t(i)].first)
				m_target->push_back({nodes[size_t(i)].first / 3, nodes[size_t(j)].first / 3, (nodes[size_t(i)].second * nodes[size_t(j)].second) * H});
	for (size_t k = 0; k < m_rigids.size(); ++k)
	{
		if (rigid.m_unknown < 0 || m_rigids[k] != size_t(rigid.m_unknown)) continue;
		// The rigid body's DOFs come after every FEM DOF: its blocks lie below the nodes' rows.
		const Eigen::Matrix<double, 3, 6> R = rigid.jacobian();
		const Eigen::Matrix<double, 6, 6> rr = R.transpose() * H * R;
		add(m_rigidDof[k], m_rigidDof[k], rr);
		for (int j = 0; j < numNodes; ++j) add(m_rigidDof[k], nodes[size_t(j)].first, Eigen::MatrixXd(nodes[size_t(j)].second * (R.transpose() * H)));
	}
}

void btFemGroupFactorization::addNodeBlock(int body, int nodeA, int nodeB, const Eigen::Matrix3d& H)
{
	const int row = dof(body, nodeA), col = dof(body, nodeB);
	if (row >= 0 && col >= 0 && col <= row) m_target->push_back({row / 3, col / 3, H});
}

bool btFemGroupFactorization::factorize()
{
	m_valid = false;
	if (m_numDofs == 0) return false;
	// Sum the blocks added at the same place. The additions come in the same order as last time
	// while the group's bodies and active contacts stay (most Newton steps of a substep, and
	// resting contact from one substep to the next): the map from addition to entry is then
	// reused, and only a changed sequence is sorted again, by (column, row).
	std::vector<unsigned long long>& keys = m_keyScratch;
	keys.resize(m_triplets.size());
	for (size_t t = 0; t < m_triplets.size(); ++t)
		keys[t] = (static_cast<unsigned long long>(unsigned(m_triplets[t].m_col)) << 32) | unsigned(m_triplets[t].m_row);
	if (keys != m_keys)
	{
		std::vector<std::pair<unsigned long long, int>> order(m_triplets.size());
		for (size_t t = 0; t < order.size(); ++t) order[t] = {keys[t], int(t)};
		std::sort(order.begin(), order.end());
		m_entries.clear();
		m_entryOf.assign(m_triplets.size(), 0);
		for (size_t i = 0; i < order.size(); ++i)
		{
			if (i == 0 || order[i].first != order[i - 1].first) m_entries.push_back({int(order[i].first & 0xffffffffu), int(order[i].first >> 32)});
			m_entryOf[size_t(order[i].second)] = int(m_entries.size()) - 1;
		}
		m_keys.swap(keys);
	}
	// The ordering and symbolic analysis only depend on the pattern: redo them when the set of
	// contacts (or the group) changed it.
	const int numBlocks = m_numDofs / 3;
	if (!m_ldlt.samePattern(numBlocks, m_entries) && !m_ldlt.analyze(numBlocks, m_entries)) return false;
	m_ldlt.setZero();
	// In addition order: the sums are the same for the same additions, whichever map was used.
	for (size_t t = 0; t < m_triplets.size(); ++t) m_ldlt.value(m_entryOf[t]) += m_triplets[t].m_value;
	// The Newton matrix is SPD; a pivot that is not means inverted elements made A indefinite.
	m_valid = m_ldlt.factorize();
	++m_numFactorizations;
	m_update.clear();
	if (m_termsBegin == kNoTerms)
		m_factorTerms.clear();
	else
		m_factorTerms.assign(m_triplets.begin() + std::ptrdiff_t(m_termsBegin), m_triplets.end());
	return m_valid;
}

void btFemGroupFactorization::beginUpdate()
{
	m_updateTerms.clear();
	m_target = &m_updateTerms;
}

bool btFemGroupFactorization::update()
{
	m_target = &m_triplets;
	if (!m_valid || m_termsBegin == kNoTerms) return false;
	// The change: this iterate's terms minus the factorisation's.
	std::vector<btFemBlockTriplet> change = m_updateTerms;
	for (btFemBlockTriplet t : m_factorTerms)
	{
		t.m_value = -t.m_value;
		change.push_back(t);
	}
	const double solve = m_ldlt.solveOperationCount();
	const double refactorise = m_ldlt.operationCount() - solve;
	auto solveWith = [this](const Eigen::VectorXd& b, Eigen::VectorXd& x) { m_ldlt.solve(b, x); };
	return m_update.set(std::move(change), m_numDofs, solveWith, solve, refactorise);
}

void btFemGroupFactorization::apply(const std::vector<Eigen::VectorXd>& r, std::vector<Eigen::VectorXd>& z)
{
	m_rhs.resize(m_numDofs);
	for (size_t g = 0; g < m_group.size(); ++g)
		for (size_t i = 0; i < m_freeDof[g].size(); ++i)
			if (m_freeDof[g][i] >= 0) m_rhs.segment<3>(m_freeDof[g][i]) = r[m_group[g]].segment<3>(3 * Eigen::Index(i));
	for (size_t k = 0; k < m_rigids.size(); ++k) m_rhs.segment<6>(m_rigidDof[k]) = r[m_rigids[k]];
	m_ldlt.solve(m_rhs, m_solution);
	m_update.apply(m_solution);
	for (size_t k = 0; k < m_rigids.size(); ++k) z[m_rigids[k]] = m_solution.segment<6>(m_rigidDof[k]);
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

double btFemGroupFactorization::factorizationInIterations() const
{
	if (m_entries.empty()) return 0;
	const double solve = m_ldlt.solveOperationCount();
	const double multiply = 9.0 * double(2 * m_entries.size()) - 9.0 * double(m_numDofs / 3);  // both triangles of A
	return (m_ldlt.operationCount() - solve) / (solve + m_update.applyCost() + multiply);
}
