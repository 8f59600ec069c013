#include "btFemTwoLevelPreconditioner.h"

#include "btFemParallel.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace
{
/// S with S v = a x v.
inline Eigen::Matrix3d crossMatrix(const Eigen::Vector3d& a)
{
	Eigen::Matrix3d S;
	S << 0, -a.z(), a.y(), a.z(), 0, -a.x(), -a.y(), a.x(), 0;
	return S;
}

int findRoot(std::vector<int>& parent, int a)
{
	while (parent[size_t(a)] != a) a = parent[size_t(a)] = parent[size_t(parent[size_t(a)])];
	return a;
}
}  // namespace

size_t btFemTwoLevelPreconditioner::memoryBytes() const
{
	const size_t ints = m_nodeAggregate.size() + m_aggregateStart.size() + m_aggregateNodes.size() + m_coarseRowStart.size() +
						m_coarseColumn.size() + m_fineToCoarse.size() + m_numModes.size() + m_coarseOffset.size() + m_valueIndex.size();
	const size_t vectors = size_t(m_rc.size() + m_ec.size() + m_c.size());
	const size_t sparse = size_t(m_coarse.nonZeros()) * (sizeof(double) + sizeof(int));
	// The LDLT factor holds about as many entries as the matrix plus fill; count the matrix twice.
	return ints * sizeof(int) + m_fixed.size() + m_arm.size() * sizeof(Eigen::Vector3d) + m_coarseBlocks.size() * sizeof(Block6) +
		   vectors * sizeof(double) + 2 * sparse;
}

void btFemTwoLevelPreconditioner::buildAggregates(const btFemSparsityPattern& pattern, const std::vector<unsigned char>& fixed, int aggregateSize)
{
	// Greedy breadth-first growth from the lowest unassigned node, in node order (deterministic),
	// then small left-over groups merged into the neighbour they share most matrix blocks with.
	const int n = int(fixed.size());
	const int kUnassigned = -2;
	std::vector<int> label(size_t(n), kUnassigned);
	for (int i = 0; i < n; ++i)
		if (fixed[size_t(i)]) label[size_t(i)] = -1;
	std::vector<int> queue, sizes;
	queue.reserve(size_t(aggregateSize));
	for (int seed = 0; seed < n; ++seed)
	{
		if (label[size_t(seed)] != kUnassigned) continue;
		const int id = int(sizes.size());
		queue.assign(1, seed);
		label[size_t(seed)] = id;
		for (size_t head = 0; head < queue.size() && int(queue.size()) < aggregateSize; ++head)
		{
			const int u = queue[head];
			for (int k = pattern.m_rowStart[size_t(u)]; k < pattern.m_rowStart[size_t(u) + 1] && int(queue.size()) < aggregateSize; ++k)
			{
				const int j = pattern.m_column[size_t(k)];
				if (label[size_t(j)] != kUnassigned) continue;
				label[size_t(j)] = id;
				queue.push_back(j);
			}
		}
		sizes.push_back(int(queue.size()));
	}

	const int count = int(sizes.size());
	std::vector<int> parent(static_cast<size_t>(count));
	for (int a = 0; a < count; ++a) parent[size_t(a)] = a;
	std::vector<int> start(static_cast<size_t>(count) + 1, 0), nodes(static_cast<size_t>(n));
	for (int i = 0; i < n; ++i)
		if (label[size_t(i)] >= 0) ++start[size_t(label[size_t(i)]) + 1];
	for (int a = 0; a < count; ++a) start[size_t(a) + 1] += start[size_t(a)];
	{
		std::vector<int> fill(start.begin(), start.end() - 1);
		for (int i = 0; i < n; ++i)
			if (label[size_t(i)] >= 0) nodes[size_t(fill[size_t(label[size_t(i)])]++)] = i;
	}
	const int small = std::max(2, aggregateSize / 4);
	std::vector<int> links;
	for (int a = 0; a < count; ++a)
	{
		if (sizes[size_t(a)] >= small) continue;
		links.assign(size_t(count), 0);
		int best = -1;
		for (int p = start[size_t(a)]; p < start[size_t(a) + 1]; ++p)
		{
			const int u = nodes[size_t(p)];
			for (int k = pattern.m_rowStart[size_t(u)]; k < pattern.m_rowStart[size_t(u) + 1]; ++k)
			{
				const int j = pattern.m_column[size_t(k)];
				if (label[size_t(j)] < 0) continue;
				const int b = findRoot(parent, label[size_t(j)]);
				if (b == findRoot(parent, a)) continue;
				++links[size_t(b)];
				if (best < 0 || links[size_t(b)] > links[size_t(best)] || (links[size_t(b)] == links[size_t(best)] && b < best)) best = b;
			}
		}
		if (best < 0) continue;  // an isolated group stays on its own
		const int root = findRoot(parent, a);
		parent[size_t(root)] = best;
		sizes[size_t(best)] += sizes[size_t(root)];
	}

	// Compact numbering in order of each aggregate's first node.
	std::vector<int> compact(size_t(count), -1);
	int numAggregates = 0;
	m_nodeAggregate.assign(size_t(n), -1);
	for (int i = 0; i < n; ++i)
	{
		if (label[size_t(i)] < 0) continue;
		const int root = findRoot(parent, label[size_t(i)]);
		if (compact[size_t(root)] < 0) compact[size_t(root)] = numAggregates++;
		m_nodeAggregate[size_t(i)] = compact[size_t(root)];
	}
	m_aggregateStart.assign(size_t(numAggregates) + 1, 0);
	for (int i = 0; i < n; ++i)
		if (m_nodeAggregate[size_t(i)] >= 0) ++m_aggregateStart[size_t(m_nodeAggregate[size_t(i)]) + 1];
	for (int a = 0; a < numAggregates; ++a) m_aggregateStart[size_t(a) + 1] += m_aggregateStart[size_t(a)];
	m_aggregateNodes.resize(size_t(m_aggregateStart.back()));
	std::vector<int> fill(m_aggregateStart.begin(), m_aggregateStart.end() - 1);
	for (int i = 0; i < n; ++i)
		if (m_nodeAggregate[size_t(i)] >= 0) m_aggregateNodes[size_t(fill[size_t(m_nodeAggregate[size_t(i)])]++)] = i;
	m_numModes.assign(size_t(numAggregates), 0);
	m_arm.assign(size_t(n), Eigen::Vector3d::Zero());
}

void btFemTwoLevelPreconditioner::buildCoarsePattern(const btFemSparsityPattern& pattern)
{
	const int numAggregates = this->numAggregates();
	m_coarseRowStart.assign(size_t(numAggregates) + 1, 0);
	m_coarseColumn.clear();
	m_fineToCoarse.assign(pattern.m_column.size(), -1);
	std::vector<int> neighbours;
	for (int a = 0; a < numAggregates; ++a)
	{
		neighbours.clear();
		for (int p = m_aggregateStart[size_t(a)]; p < m_aggregateStart[size_t(a) + 1]; ++p)
		{
			const int u = m_aggregateNodes[size_t(p)];
			for (int k = pattern.m_rowStart[size_t(u)]; k < pattern.m_rowStart[size_t(u) + 1]; ++k)
			{
				const int b = m_nodeAggregate[size_t(pattern.m_column[size_t(k)])];
				if (b >= 0) neighbours.push_back(b);
			}
		}
		std::sort(neighbours.begin(), neighbours.end());
		neighbours.erase(std::unique(neighbours.begin(), neighbours.end()), neighbours.end());
		const int first = int(m_coarseColumn.size());
		m_coarseColumn.insert(m_coarseColumn.end(), neighbours.begin(), neighbours.end());
		m_coarseRowStart[size_t(a) + 1] = int(m_coarseColumn.size());
		for (int p = m_aggregateStart[size_t(a)]; p < m_aggregateStart[size_t(a) + 1]; ++p)
		{
			const int u = m_aggregateNodes[size_t(p)];
			for (int k = pattern.m_rowStart[size_t(u)]; k < pattern.m_rowStart[size_t(u) + 1]; ++k)
			{
				const int b = m_nodeAggregate[size_t(pattern.m_column[size_t(k)])];
				if (b < 0) continue;
				m_fineToCoarse[size_t(k)] = first + int(std::lower_bound(neighbours.begin(), neighbours.end(), b) - neighbours.begin());
			}
		}
	}
	m_coarseBlocks.resize(m_coarseColumn.size());
}

bool btFemTwoLevelPreconditioner::computeModes(const Eigen::VectorXd& positions)
{
	bool changed = false;
	for (int a = 0; a < numAggregates(); ++a)
	{
		const int begin = m_aggregateStart[size_t(a)], end = m_aggregateStart[size_t(a) + 1];
		Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
		for (int p = begin; p < end; ++p) centroid += positions.segment<3>(3 * m_aggregateNodes[size_t(p)]);
		centroid /= double(end - begin);
		double radius2 = 0;
		for (int p = begin; p < end; ++p) radius2 += (positions.segment<3>(3 * m_aggregateNodes[size_t(p)]) - centroid).squaredNorm();
		radius2 /= double(end - begin);
		// Arms scaled by the aggregate's radius keep the rotation unknowns of the same size as
		// the translations; the normalised inertia (trace 2) tells whether rotations are independent.
		const double inverseRadius = radius2 > 0 ? 1 / std::sqrt(radius2) : 0;
		Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
		for (int p = begin; p < end; ++p)
		{
			const int u = m_aggregateNodes[size_t(p)];
			const Eigen::Vector3d arm = (positions.segment<3>(3 * u) - centroid) * inverseRadius;
			m_arm[size_t(u)] = arm;
			inertia += arm.squaredNorm() * Eigen::Matrix3d::Identity() - arm * arm.transpose();
		}
		inertia /= double(end - begin);
		int modes = 3;
		if (end - begin >= 3 && inverseRadius > 0)
		{
			Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
			eig.computeDirect(inertia, Eigen::EigenvaluesOnly);
			if (eig.eigenvalues()(0) > 1e-6) modes = 6;
		}
		if (modes != m_numModes[size_t(a)]) changed = true;
		m_numModes[size_t(a)] = modes;
	}
	return changed;
}

void btFemTwoLevelPreconditioner::buildCoarseMatrixLayout()
{
	const int numAggregates = this->numAggregates();
	m_coarseOffset.assign(size_t(numAggregates) + 1, 0);
	for (int a = 0; a < numAggregates; ++a) m_coarseOffset[size_t(a) + 1] = m_coarseOffset[size_t(a)] + m_numModes[size_t(a)];
	m_numCoarseDofs = m_coarseOffset.back();
	std::vector<Eigen::Triplet<double>> triplets;
	for (int a = 0; a < numAggregates; ++a)
		for (int k = m_coarseRowStart[size_t(a)]; k < m_coarseRowStart[size_t(a) + 1]; ++k)
		{
			const int b = m_coarseColumn[size_t(k)];
			for (int i = 0; i < m_numModes[size_t(a)]; ++i)
				for (int j = 0; j < m_numModes[size_t(b)]; ++j)
				{
					const int row = m_coarseOffset[size_t(a)] + i, col = m_coarseOffset[size_t(b)] + j;
					if (row >= col) triplets.emplace_back(row, col, 1.0);
				}
		}
	m_coarse.resize(m_numCoarseDofs, m_numCoarseDofs);
	m_coarse.setFromTriplets(triplets.begin(), triplets.end());
	m_coarse.makeCompressed();
	m_valueIndex.assign(m_coarseColumn.size() * 36, -1);
	const int* outer = m_coarse.outerIndexPtr();
	const int* inner = m_coarse.innerIndexPtr();
	for (int a = 0; a < numAggregates; ++a)
		for (int k = m_coarseRowStart[size_t(a)]; k < m_coarseRowStart[size_t(a) + 1]; ++k)
		{
			const int b = m_coarseColumn[size_t(k)];
			for (int i = 0; i < m_numModes[size_t(a)]; ++i)
				for (int j = 0; j < m_numModes[size_t(b)]; ++j)
				{
					const int row = m_coarseOffset[size_t(a)] + i, col = m_coarseOffset[size_t(b)] + j;
					if (row < col) continue;
					const int* found = std::lower_bound(inner + outer[col], inner + outer[col + 1], row);
					m_valueIndex[size_t(k) * 36 + size_t(i * 6 + j)] = int(found - inner);
				}
		}
	m_rc.setZero(m_numCoarseDofs);
	m_ec.setZero(m_numCoarseDofs);
	m_analysed = false;
}

void btFemTwoLevelPreconditioner::assembleCoarse(const btFemBlockMatrix& A, int threads)
{
	// P_i = [I, -S_i] (a rotation w moves node i by w x arm_i), so the block of fine block A_ij is
	//   P_i^T A_ij P_j = [[A, -A S_j], [S_i A, -S_i A S_j]].
	// One aggregate (coarse row) per work item: each thread owns the coarse blocks it writes.
	const btFemSparsityPattern& pattern = A.pattern();
	double* values = m_coarse.valuePtr();
	const int numAggregates = this->numAggregates();
	btFemParallel::forRange(btFemParallel::threadsFor(threads, A.numRows()), numAggregates, [&](Eigen::Index first, Eigen::Index last) {
		for (Eigen::Index a = first; a < last; ++a)
		{
			for (int k = m_coarseRowStart[size_t(a)]; k < m_coarseRowStart[size_t(a) + 1]; ++k) m_coarseBlocks[size_t(k)].setZero();
			for (int p = m_aggregateStart[size_t(a)]; p < m_aggregateStart[size_t(a) + 1]; ++p)
			{
				const int u = m_aggregateNodes[size_t(p)];
				const Eigen::Matrix3d Si = crossMatrix(m_arm[size_t(u)]);
				for (int k = pattern.m_rowStart[size_t(u)]; k < pattern.m_rowStart[size_t(u) + 1]; ++k)
				{
					const int cb = m_fineToCoarse[size_t(k)];
					if (cb < 0) continue;
					const Eigen::Matrix3d& B = A.block(k);
					const Eigen::Matrix3d BS = B * crossMatrix(m_arm[size_t(pattern.m_column[size_t(k)])]);
					Block6& C = m_coarseBlocks[size_t(cb)];
					C.topLeftCorner<3, 3>() += B;
					C.topRightCorner<3, 3>() -= BS;
					C.bottomLeftCorner<3, 3>().noalias() += Si * B;
					C.bottomRightCorner<3, 3>().noalias() -= Si * BS;
				}
			}
			for (int k = m_coarseRowStart[size_t(a)]; k < m_coarseRowStart[size_t(a) + 1]; ++k)
			{
				const int* index = &m_valueIndex[size_t(k) * 36];
				const Block6& C = m_coarseBlocks[size_t(k)];
				for (int e = 0; e < 36; ++e)
					if (index[e] >= 0) values[index[e]] = C(e / 6, e % 6);
			}
		}
	});
}

bool btFemTwoLevelPreconditioner::update(const btFemBlockMatrix& A, const Eigen::VectorXd& positions, const std::vector<unsigned char>& fixed,
										 int aggregateSize, int threads)
{
	bool layout = false;
	if (m_pattern != &A.pattern() || m_fixed != fixed || m_aggregateSize != aggregateSize)
	{
		m_pattern = &A.pattern();
		m_fixed = fixed;
		m_aggregateSize = aggregateSize;
		buildAggregates(A.pattern(), fixed, aggregateSize);
		buildCoarsePattern(A.pattern());
		layout = true;
	}
	if (computeModes(positions)) layout = true;
	if (layout) buildCoarseMatrixLayout();
	if (m_numCoarseDofs == 0) return false;
	assembleCoarse(A, threads);
	if (!m_analysed)
	{
		m_factor.analyzePattern(m_coarse);
		m_analysed = true;
	}
	m_factor.factorize(m_coarse);
	if (m_factor.info() != Eigen::Success) return false;
	// P has full column rank and A is SPD on the free unknowns, so every pivot must be positive.
	return (m_factor.vectorD().array() > 0).all();
}

void btFemTwoLevelPreconditioner::restrictVector(const Eigen::VectorXd& r, Eigen::VectorXd& c, int threads) const
{
	btFemParallel::forRange(btFemParallel::threadsFor(threads, r.size() / 3), numAggregates(), [&](Eigen::Index first, Eigen::Index last) {
		for (Eigen::Index a = first; a < last; ++a)
		{
			Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
			for (int p = m_aggregateStart[size_t(a)]; p < m_aggregateStart[size_t(a) + 1]; ++p)
			{
				const int u = m_aggregateNodes[size_t(p)];
				const Eigen::Vector3d ru = r.segment<3>(3 * u);
				force += ru;
				torque += m_arm[size_t(u)].cross(ru);
			}
			const int offset = m_coarseOffset[size_t(a)];
			c.segment<3>(offset) = force;
			if (m_numModes[size_t(a)] == 6) c.segment<3>(offset + 3) = torque;
		}
	});
}

void btFemTwoLevelPreconditioner::prolong(const Eigen::VectorXd& c, Eigen::VectorXd& z, int threads) const
{
	const Eigen::Index n = Eigen::Index(m_nodeAggregate.size());
	z.resize(3 * n);
	btFemParallel::forRange(btFemParallel::threadsFor(threads, n), n, [&](Eigen::Index first, Eigen::Index last) {
		for (Eigen::Index i = first; i < last; ++i)
		{
			const int a = m_nodeAggregate[size_t(i)];
			if (a < 0)
			{
				z.segment<3>(3 * i).setZero();
				continue;
			}
			const int offset = m_coarseOffset[size_t(a)];
			Eigen::Vector3d u = c.segment<3>(offset);
			if (m_numModes[size_t(a)] == 6) u += c.segment<3>(offset + 3).cross(m_arm[size_t(i)]);
			z.segment<3>(3 * i) = u;
		}
	});
}

void btFemTwoLevelPreconditioner::coarseCorrection(const Eigen::VectorXd& r, Eigen::VectorXd& z, int threads)
{
	restrictVector(r, m_rc, threads);
	m_ec = m_factor.solve(m_rc);
	prolong(m_ec, z, threads);
}

void btFemTwoLevelPreconditioner::apply(const std::vector<Eigen::Matrix3d>& inverseDiagonal, const Eigen::VectorXd& r, Eigen::VectorXd& z, int threads)
{
	// Additive: z = D^-1 r + Q r. The symmetric multiplicative form (Q + (I - QA) D^-1 (I - AQ))
	// took ~25 % fewer iterations here but two more matrix products each, so it was slower.
	coarseCorrection(r, m_c, threads);
	const Eigen::Index n = Eigen::Index(inverseDiagonal.size());
	z.resize(r.size());
	btFemParallel::forRange(btFemParallel::threadsFor(threads, n), n, [&](Eigen::Index first, Eigen::Index last) {
		for (Eigen::Index i = first; i < last; ++i)
			z.segment<3>(3 * i).noalias() = inverseDiagonal[size_t(i)] * r.segment<3>(3 * i) + m_c.segment<3>(3 * i);
	});
}

double btFemTwoLevelPreconditioner::applyDot(const std::vector<Eigen::Matrix3d>& inverseDiagonal, const Eigen::VectorXd& r, Eigen::VectorXd& z,
											 int threads)
{
	restrictVector(r, m_rc, threads);
	m_ec = m_factor.solve(m_rc);
	const Eigen::Index n = Eigen::Index(inverseDiagonal.size());
	z.resize(r.size());
	return btFemParallel::sumOverNodeChunks(btFemParallel::threadsFor(threads, n), n, [&](Eigen::Index first, Eigen::Index last) {
		double dot = 0;
		for (Eigen::Index i = first; i < last; ++i)
		{
			Eigen::Vector3d zi = inverseDiagonal[size_t(i)] * r.segment<3>(3 * i);
			const int a = m_nodeAggregate[size_t(i)];
			if (a >= 0)
			{
				// + P e_c: the aggregate's translation, plus its rotation about the centroid.
				const int offset = m_coarseOffset[size_t(a)];
				zi += m_ec.segment<3>(offset);
				if (m_numModes[size_t(a)] == 6) zi += m_ec.segment<3>(offset + 3).cross(m_arm[size_t(i)]);
			}
			z.segment<3>(3 * i) = zi;
			dot += r.segment<3>(3 * i).dot(zi);
		}
		return dot;
	});
}
