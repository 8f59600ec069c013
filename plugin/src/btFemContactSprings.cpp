#include "btFemContactSprings.h"

#include <algorithm>

namespace
{
Eigen::Vector3d pointOf(const btFemContactSpring& s, const Eigen::VectorXd& x)
{
	Eigen::Vector3d p = Eigen::Vector3d::Zero();
	for (int k = 0; k < s.m_count; ++k) p += s.m_weights[size_t(k)] * x.segment<3>(3 * s.m_nodes[size_t(k)]);
	return p;
}

/// Block index of (row, column), or -1 when the two nodes share no tet.
int findBlock(const btFemSparsityPattern& pattern, int row, int column)
{
	const auto begin = pattern.m_column.begin() + pattern.m_rowStart[size_t(row)];
	const auto end = pattern.m_column.begin() + pattern.m_rowStart[size_t(row) + 1];
	const auto it = std::lower_bound(begin, end, column);
	return it != end && *it == column ? int(it - pattern.m_column.begin()) : -1;
}

/// Predicted gap at the end of the step with the current velocities.
double predictedGap(const btFemContactSpring& s, const Eigen::VectorXd& x, const Eigen::VectorXd& v, double h)
{
	return s.m_normal.dot(pointOf(s, x) + h * pointOf(s, v)) - s.m_offset;
}

/// The gap at which the spring's force preload + k (-gap) reaches zero.
double releaseGap(const btFemContactSpring& s) { return std::max(0.0, s.m_preload) / s.m_stiffness; }
}  // namespace

int btFemActivateSprings(const std::vector<btFemContactSpring>& springs, const Eigen::VectorXd& x, const Eigen::VectorXd& v, double h,
						 std::vector<char>& active)
{
	active.assign(springs.size(), 0);
	int count = 0;
	for (size_t i = 0; i < springs.size(); ++i)
		if (predictedGap(springs[i], x, v, h) <= releaseGap(springs[i]))
		{
			active[i] = 1;
			++count;
		}
	return count;
}

void btFemAddSpringTerms(const std::vector<btFemContactSpring>& springs, const std::vector<char>& which, const Eigen::VectorXd& x,
						 const Eigen::VectorXd& v, double h, double sign, btFemBlockMatrix& A, Eigen::VectorXd& b)
{
	const btFemSparsityPattern& pattern = A.pattern();
	for (size_t i = 0; i < springs.size(); ++i)
	{
		if (!which[i]) continue;
		const btFemContactSpring& s = springs[i];
		const Eigen::Matrix3d nn = s.m_normal * s.m_normal.transpose();
		const double push = std::max(0.0, s.m_preload) / s.m_stiffness - predictedGap(s, x, v, h);  // force / k
		// The full rank-one block w w^T keeps A's symmetry; if two nodes shared no block (not a
		// face of this mesh) the diagonal part alone still keeps A positive definite.
		int slots[3][3];
		bool complete = true;
		for (int a = 0; a < s.m_count; ++a)
			for (int c = 0; c < s.m_count; ++c)
			{
				slots[a][c] = findBlock(pattern, s.m_nodes[size_t(a)], s.m_nodes[size_t(c)]);
				complete = complete && slots[a][c] >= 0;
			}
		for (int a = 0; a < s.m_count; ++a)
		{
			const double wa = s.m_weights[size_t(a)];
			b.segment<3>(3 * s.m_nodes[size_t(a)]) += (sign * h * s.m_stiffness * push * wa) * s.m_normal;
			for (int c = 0; c < s.m_count; ++c)
			{
				if (!complete && a != c) continue;
				A.block(slots[a][c]).noalias() += (sign * h * h * s.m_stiffness * wa * s.m_weights[size_t(c)]) * nn;
			}
		}
	}
}

int btFemReleasePullingSprings(const std::vector<btFemContactSpring>& springs, const Eigen::VectorXd& x, const Eigen::VectorXd& v,
							   const Eigen::VectorXd& dv, double h, std::vector<char>& active, std::vector<char>& released)
{
	released.assign(springs.size(), 0);
	int count = 0;
	for (size_t i = 0; i < springs.size(); ++i)
	{
		if (!active[i]) continue;
		const btFemContactSpring& s = springs[i];
		// Linearised spring force at the end of the step: k (offset - n . p(x + h (v + dv))).
		const double end = s.m_normal.dot(pointOf(s, x) + h * (pointOf(s, v) + pointOf(s, dv))) - s.m_offset;
		if (end > releaseGap(s))
		{
			active[i] = 0;
			released[i] = 1;
			++count;
		}
	}
	return count;
}
