#include "btFemLowRankUpdate.h"

#include <algorithm>
#include <cmath>

void btFemLowRankUpdate::clear()
{
	m_columnOf.clear();
	m_columns.clear();
	m_dofs.clear();
}

namespace
{
/// Sums the blocks given at the same place and drops those that sum to zero (a term that did
/// not change cancels exactly: it was computed by the same operations from the same numbers).
std::vector<btFemBlockTriplet> summed(std::vector<btFemBlockTriplet> blocks)
{
	std::sort(blocks.begin(), blocks.end(), [](const btFemBlockTriplet& a, const btFemBlockTriplet& b) { return a.m_row != b.m_row ? a.m_row < b.m_row : a.m_col < b.m_col; });
	std::vector<btFemBlockTriplet> out;
	for (const btFemBlockTriplet& t : blocks)
	{
		if (!out.empty() && out.back().m_row == t.m_row && out.back().m_col == t.m_col)
			out.back().m_value += t.m_value;
		else
			out.push_back(t);
	}
	out.erase(std::remove_if(out.begin(), out.end(), [](const btFemBlockTriplet& t) { return t.m_value.isZero(0); }), out.end());
	return out;
}
}  // namespace

bool btFemLowRankUpdate::set(std::vector<btFemBlockTriplet> change, int numDofs, const Solve& solve, double solveCost, double maxCost)
{
	m_dofs.clear();
	const std::vector<btFemBlockTriplet> blocks = summed(std::move(change));
	if (blocks.empty()) return true;
	// S: every block row the change touches, and where each sits in it.
	std::vector<int> rows;
	for (const btFemBlockTriplet& t : blocks)
	{
		rows.push_back(t.m_row);
		rows.push_back(t.m_col);
	}
	std::sort(rows.begin(), rows.end());
	rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
	m_columnOf.resize(size_t(numDofs / 3), -1);
	int missing = 0;
	for (int r : rows) missing += m_columnOf[size_t(r)] < 0;
	const double s = 3.0 * double(rows.size());
	// New columns, then forming I + G D (D by its blocks, both triangles) and factorising it.
	const double cost = 3.0 * missing * solveCost + 2 * 9.0 * s * double(blocks.size()) + (2.0 / 3.0) * s * s * s;
	if (cost > maxCost) return false;
	addColumns(rows, numDofs, solve);
	std::vector<int> position(size_t(numDofs / 3), -1);
	for (size_t i = 0; i < rows.size(); ++i) position[size_t(rows[i])] = int(i);
	const Eigen::Index n = Eigen::Index(s);
	for (int r : rows)
		for (int k = 0; k < 3; ++k) m_dofs.push_back(3 * r + k);
	m_y.resize(numDofs, n);
	for (size_t i = 0; i < rows.size(); ++i)
		for (int k = 0; k < 3; ++k) m_y.col(Eigen::Index(3 * i) + k) = m_columns[size_t(m_columnOf[size_t(rows[i])] + k)];
	m_d.setZero(n, n);
	for (const btFemBlockTriplet& t : blocks)
	{
		const Eigen::Index r = 3 * position[size_t(t.m_row)], c = 3 * position[size_t(t.m_col)];
		m_d.block<3, 3>(r, c) += t.m_value;
		if (r != c) m_d.block<3, 3>(c, r) += t.m_value.transpose();
	}
	Dense g(n, n);
	for (Eigen::Index j = 0; j < n; ++j) g.row(j) = m_y.row(m_dofs[size_t(j)]);
	// I + G D by D's blocks: most of D is zero (a contact touches at most four nodes).
	Dense system = Dense::Identity(n, n);
	for (const btFemBlockTriplet& t : blocks)
	{
		const Eigen::Index r = 3 * position[size_t(t.m_row)], c = 3 * position[size_t(t.m_col)];
		system.middleCols<3>(c).noalias() += g.middleCols<3>(r) * t.m_value;
		if (r != c) system.middleCols<3>(r).noalias() += g.middleCols<3>(c) * t.m_value.transpose();
	}
	m_lu.compute(system);
	// H is SPD whenever the caller's matrix is, so I + G D is regular; a tiny estimate means the
	// correction's round-off would swamp it (a barrier many orders stiffer than H0).
	if (!(m_lu.rcond() > 1e-12))
	{
		m_dofs.clear();
		return false;
	}
	return true;
}

void btFemLowRankUpdate::addColumns(const std::vector<int>& blocks, int numDofs, const Solve& solve)
{
	Eigen::VectorXd unit = Eigen::VectorXd::Zero(numDofs), column;
	for (int b : blocks)
	{
		if (m_columnOf[size_t(b)] >= 0) continue;
		m_columnOf[size_t(b)] = int(m_columns.size());
		for (int k = 0; k < 3; ++k)
		{
			unit[3 * b + k] = 1;
			solve(unit, column);
			unit[3 * b + k] = 0;
			m_columns.push_back(column);
		}
	}
}

void btFemLowRankUpdate::apply(Eigen::VectorXd& z) const
{
	if (m_dofs.empty()) return;
	m_t.resize(Eigen::Index(m_dofs.size()));
	for (size_t j = 0; j < m_dofs.size(); ++j) m_t[Eigen::Index(j)] = z[m_dofs[j]];
	const Eigen::VectorXd w = m_d * m_lu.solve(m_t);
	z.noalias() -= m_y * w;
}

double btFemLowRankUpdate::applyCost() const
{
	const double s = double(m_dofs.size());
	return s * double(m_y.rows()) + 3 * s * s;
}
