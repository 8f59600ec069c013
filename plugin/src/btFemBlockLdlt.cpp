#include "btFemBlockLdlt.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <numeric>

namespace
{
/// Fill-reducing order of the block graph (AMD): newIndex[block] = its elimination position.
std::vector<int> minimumDegreeOrder(int n, const std::vector<btFemBlockLdlt::Entry>& entries)
{
	std::vector<Eigen::Triplet<double>> graph;
	graph.reserve(2 * entries.size());
	for (const btFemBlockLdlt::Entry& e : entries)
	{
		graph.emplace_back(e.m_row, e.m_col, 1.0);
		if (e.m_row != e.m_col) graph.emplace_back(e.m_col, e.m_row, 1.0);
	}
	Eigen::SparseMatrix<double> pattern(n, n);
	pattern.setFromTriplets(graph.begin(), graph.end());
	Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> inverse;
	Eigen::AMDOrdering<int> amd;
	amd(pattern, inverse);  // inverse.indices()[position] = block (as Eigen's SimplicialLDLT takes it)
	std::vector<int> newIndex(static_cast<size_t>(n), 0);
	for (int p = 0; p < n; ++p) newIndex[size_t(inverse.indices()[p])] = p;
	return newIndex;
}

/// D^-1 = L^-T L^-1 from the Cholesky factor L of a symmetric 3x3 block, written out: Eigen's
/// LLT<Matrix3d>::solve goes through its dynamic triangular solver, which cost an eighth of the
/// factorisation on the plates. False when D is not positive definite or not finite.
bool choleskyInverse(const Eigen::Matrix3d& d, Eigen::Matrix3d& inverse)
{
	const double p0 = d(0, 0);
	if (!(p0 > 0) || !std::isfinite(p0)) return false;
	const double l00 = std::sqrt(p0), l10 = d(1, 0) / l00, l20 = d(2, 0) / l00;
	const double p1 = d(1, 1) - l10 * l10;
	if (!(p1 > 0) || !std::isfinite(p1)) return false;
	const double l11 = std::sqrt(p1), l21 = (d(2, 1) - l20 * l10) / l11;
	const double p2 = d(2, 2) - l20 * l20 - l21 * l21;
	if (!(p2 > 0) || !std::isfinite(p2)) return false;
	const double l22 = std::sqrt(p2);
	// M = L^-1 (lower triangular).
	const double m00 = 1 / l00, m11 = 1 / l11, m22 = 1 / l22;
	const double m10 = -l10 * m00 * m11, m21 = -l21 * m11 * m22, m20 = -(l20 * m00 + l21 * m10) * m22;
	inverse(0, 0) = m00 * m00 + m10 * m10 + m20 * m20;
	inverse(1, 1) = m11 * m11 + m21 * m21;
	inverse(2, 2) = m22 * m22;
	inverse(1, 0) = inverse(0, 1) = m10 * m11 + m20 * m21;
	inverse(2, 0) = inverse(0, 2) = m20 * m22;
	inverse(2, 1) = inverse(1, 2) = m21 * m22;
	return inverse.allFinite();
}
}  // namespace

bool btFemBlockLdlt::analyze(int numBlocks, const std::vector<Entry>& lowerEntries)
{
	m_valid = false;
	m_numBlocks = 0;
	const int n = numBlocks;
	if (n <= 0) return false;
	std::vector<unsigned char> hasDiagonal(size_t(n), 0);
	for (const Entry& e : lowerEntries)
	{
		if (e.m_col < 0 || e.m_row >= n || e.m_row < e.m_col) return false;
		if (e.m_row == e.m_col) hasDiagonal[size_t(e.m_row)] = 1;
	}
	if (std::find(hasDiagonal.begin(), hasDiagonal.end(), 0) != hasDiagonal.end()) return false;
	m_newIndex = minimumDegreeOrder(n, lowerEntries);

	// Upper triangle of P A P^T by columns, rows sorted.
	std::vector<int> count(size_t(n) + 1, 0);
	for (const Entry& e : lowerEntries) ++count[size_t(std::max(m_newIndex[size_t(e.m_row)], m_newIndex[size_t(e.m_col)])) + 1];
	std::partial_sum(count.begin(), count.end(), count.begin());
	m_colStart = count;
	m_upperRow.assign(lowerEntries.size(), 0);
	m_upperSlot.assign(lowerEntries.size(), 0);
	m_upperTransposed.assign(lowerEntries.size(), 0);
	std::vector<int> next(count.begin(), count.end() - 1);
	for (size_t s = 0; s < lowerEntries.size(); ++s)
	{
		const int r = m_newIndex[size_t(lowerEntries[s].m_row)], c = m_newIndex[size_t(lowerEntries[s].m_col)];
		const int col = std::max(r, c), at = next[size_t(col)]++;
		m_upperRow[size_t(at)] = std::min(r, c);
		m_upperSlot[size_t(at)] = int(s);
		m_upperTransposed[size_t(at)] = r > c ? 1 : 0;  // stored A(row, col) with row after col: P A P^T holds its transpose above
	}
	for (int k = 0; k < n; ++k)
	{
		std::vector<int> order(size_t(m_colStart[size_t(k) + 1] - m_colStart[size_t(k)]));
		std::iota(order.begin(), order.end(), m_colStart[size_t(k)]);
		std::sort(order.begin(), order.end(), [&](int a, int b) { return m_upperRow[size_t(a)] < m_upperRow[size_t(b)]; });
		for (size_t i = 1; i < order.size(); ++i)
			if (m_upperRow[size_t(order[i])] == m_upperRow[size_t(order[i - 1])]) return false;  // a repeated entry
		std::vector<int> rows, slots;
		std::vector<unsigned char> transposed;
		for (int a : order)
		{
			rows.push_back(m_upperRow[size_t(a)]);
			slots.push_back(m_upperSlot[size_t(a)]);
			transposed.push_back(m_upperTransposed[size_t(a)]);
		}
		std::copy(rows.begin(), rows.end(), m_upperRow.begin() + m_colStart[size_t(k)]);
		std::copy(slots.begin(), slots.end(), m_upperSlot.begin() + m_colStart[size_t(k)]);
		std::copy(transposed.begin(), transposed.end(), m_upperTransposed.begin() + m_colStart[size_t(k)]);
	}

	// Elimination tree and the block count of each column of L.
	m_parent.assign(size_t(n), -1);
	m_flag.assign(size_t(n), -1);
	m_count.assign(size_t(n), 0);
	for (int k = 0; k < n; ++k)
	{
		m_flag[size_t(k)] = k;
		for (int p = m_colStart[size_t(k)]; p < m_colStart[size_t(k) + 1]; ++p)
			for (int i = m_upperRow[size_t(p)]; i < k && m_flag[size_t(i)] != k; i = m_parent[size_t(i)])
			{
				if (m_parent[size_t(i)] == -1) m_parent[size_t(i)] = k;
				++m_count[size_t(i)];
				m_flag[size_t(i)] = k;
			}
	}
	m_lStart.assign(size_t(n) + 1, 0);
	for (int k = 0; k < n; ++k) m_lStart[size_t(k) + 1] = m_lStart[size_t(k)] + m_count[size_t(k)];
	m_lRow.assign(size_t(m_lStart[size_t(n)]), 0);
	m_lValues.assign(size_t(m_lStart[size_t(n)]), Eigen::Matrix3d::Zero());
	m_dInverse.assign(size_t(n), Eigen::Matrix3d::Zero());
	m_values.assign(lowerEntries.size(), Eigen::Matrix3d::Zero());
	m_work.assign(size_t(n), Eigen::Matrix3d::Zero());
	m_pattern.assign(size_t(n), 0);
	m_entries = lowerEntries;
	m_numBlocks = n;
	return true;
}

bool btFemBlockLdlt::samePattern(int numBlocks, const std::vector<Entry>& lowerEntries) const
{
	if (numBlocks != m_numBlocks || lowerEntries.size() != m_entries.size()) return false;
	for (size_t i = 0; i < lowerEntries.size(); ++i)
		if (lowerEntries[i].m_row != m_entries[i].m_row || lowerEntries[i].m_col != m_entries[i].m_col) return false;
	return true;
}

double btFemBlockLdlt::operationCount() const
{
	// Row k of L updates, for each of its blocks L(k, i), the blocks of column i found so far:
	// column i of c blocks costs c (c + 1) / 2 block products (27 multiply-adds) over the
	// factorisation. The solve reads every block of L twice (9 each) and D^-1 once.
	double products = 0;
	for (size_t i = 0; i + 1 < m_lStart.size(); ++i)
	{
		const double c = m_lStart[i + 1] - m_lStart[i];
		products += 0.5 * c * (c + 1);
	}
	return 27 * (products + m_numBlocks) + 18.0 * double(m_lRow.size()) + 9.0 * m_numBlocks;
}

double btFemBlockLdlt::solveOperationCount() const { return 18.0 * double(m_lRow.size()) + 9.0 * m_numBlocks; }

void btFemBlockLdlt::setZero()
{
	for (Eigen::Matrix3d& v : m_values) v.setZero();
}

bool btFemBlockLdlt::factorize()
{
	m_valid = false;
	const int n = m_numBlocks;
	if (n <= 0) return false;
	for (int k = 0; k < n; ++k)
	{
		// Column k of P A P^T above the diagonal, scattered into m_work, and the rows of L's row k
		// (the elimination tree's reach of its entries) in topological order in m_pattern[top..n).
		int top = n;
		m_flag[size_t(k)] = k;
		m_count[size_t(k)] = 0;
		Eigen::Matrix3d d = Eigen::Matrix3d::Zero();
		for (int p = m_colStart[size_t(k)]; p < m_colStart[size_t(k) + 1]; ++p)
		{
			const int i = m_upperRow[size_t(p)];
			const Eigen::Matrix3d& a = m_values[size_t(m_upperSlot[size_t(p)])];
			if (i == k)
			{
				d = a;
				continue;
			}
			m_work[size_t(i)] = m_upperTransposed[size_t(p)] ? Eigen::Matrix3d(a.transpose()) : a;
			int length = 0;
			for (int j = i; m_flag[size_t(j)] != k; j = m_parent[size_t(j)])
			{
				m_pattern[size_t(length++)] = j;
				m_flag[size_t(j)] = k;
			}
			while (length > 0) m_pattern[size_t(--top)] = m_pattern[size_t(--length)];
		}
		// Sparse triangular solve L y = a(:, k); then L(k, i) = y_i^T D_i^-1 and D_k = a_kk - sum L(k, i) y_i.
		for (; top < n; ++top)
		{
			const int i = m_pattern[size_t(top)];
			const Eigen::Matrix3d y = m_work[size_t(i)];
			m_work[size_t(i)].setZero();
			const int begin = m_lStart[size_t(i)], end = begin + m_count[size_t(i)];
			for (int p = begin; p < end; ++p) m_work[size_t(m_lRow[size_t(p)])].noalias() -= m_lValues[size_t(p)] * y;
			const Eigen::Matrix3d l = y.transpose() * m_dInverse[size_t(i)];
			d.noalias() -= l * y;
			m_lRow[size_t(end)] = k;
			m_lValues[size_t(end)] = l;
			++m_count[size_t(i)];
		}
		// D_k must be symmetric positive definite (A is): its Cholesky factor says so.
		if (!choleskyInverse(0.5 * (d + d.transpose()), m_dInverse[size_t(k)])) return false;
	}
	m_valid = true;
	return true;
}

void btFemBlockLdlt::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const
{
	const int n = m_numBlocks;
	m_z.resize(3 * Eigen::Index(n));
	for (int i = 0; i < n; ++i) m_z.segment<3>(3 * Eigen::Index(m_newIndex[size_t(i)])) = b.segment<3>(3 * Eigen::Index(i));
	for (int i = 0; i < n; ++i)
	{
		const Eigen::Vector3d zi = m_z.segment<3>(3 * Eigen::Index(i));
		for (int p = m_lStart[size_t(i)]; p < m_lStart[size_t(i) + 1]; ++p) m_z.segment<3>(3 * Eigen::Index(m_lRow[size_t(p)])).noalias() -= m_lValues[size_t(p)] * zi;
	}
	for (int i = 0; i < n; ++i) m_z.segment<3>(3 * Eigen::Index(i)) = m_dInverse[size_t(i)] * m_z.segment<3>(3 * Eigen::Index(i)).eval();
	for (int i = n; i-- > 0;)
	{
		Eigen::Vector3d zi = m_z.segment<3>(3 * Eigen::Index(i));
		for (int p = m_lStart[size_t(i)]; p < m_lStart[size_t(i) + 1]; ++p)
			zi.noalias() -= m_lValues[size_t(p)].transpose() * m_z.segment<3>(3 * Eigen::Index(m_lRow[size_t(p)]));
		m_z.segment<3>(3 * Eigen::Index(i)) = zi;
	}
	x.resize(3 * Eigen::Index(n));
	for (int i = 0; i < n; ++i) x.segment<3>(3 * Eigen::Index(i)) = m_z.segment<3>(3 * Eigen::Index(m_newIndex[size_t(i)]));
}
