// The contact solve's sparse kernels against brute force: the block LDL^T (btFemBlockLdlt)
// against a dense Cholesky of the same matrix, its low-rank correction (btFemLowRankUpdate)
// against a dense solve of the changed matrix, and the surface BVH (btFemBvh) against testing
// every box.
#include "btFemBlockLdlt.h"
#include "contact/btFemBvh.h"
#include "step/btFemLowRankUpdate.h"

#include <Eigen/Cholesky>
#include <gtest/gtest.h>
#include <algorithm>
#include <random>

namespace
{
/// An SPD matrix shaped like a step matrix: n nodes on a line of clusters, each coupled to a few
/// neighbours by random SPD 3x3 "springs" (+K on both diagonals, -K between), plus a lumped mass.
struct SpringSystem
{
	int m_n = 0;
	std::vector<btFemBlockLdlt::Entry> m_entries;
	std::vector<Eigen::Matrix3d> m_values;
	Eigen::MatrixXd m_dense;
};

Eigen::Matrix3d randomSpd(std::mt19937& rng, double scale)
{
	std::uniform_real_distribution<double> u(-1, 1);
	Eigen::Matrix3d b;
	for (int i = 0; i < 9; ++i) b(i / 3, i % 3) = u(rng);
	return scale * (b * b.transpose() + 0.1 * Eigen::Matrix3d::Identity());
}

SpringSystem makeSpringSystem(int n, double mass, unsigned seed)
{
	std::mt19937 rng(seed);
	std::uniform_int_distribution<int> reach(1, 7);
	SpringSystem s;
	s.m_n = n;
	s.m_dense = Eigen::MatrixXd::Zero(3 * n, 3 * n);
	for (int i = 0; i < n; ++i) s.m_dense.block<3, 3>(3 * i, 3 * i) += mass * Eigen::Matrix3d::Identity();
	for (int i = 0; i < n; ++i)
		for (int c = 0; c < 3; ++c)
		{
			const int j = (i + reach(rng) * (c + 1)) % n;  // some long-range couplings too: fill-in
			if (j == i) continue;
			const Eigen::Matrix3d k = randomSpd(rng, 1e3);
			s.m_dense.block<3, 3>(3 * i, 3 * i) += k;
			s.m_dense.block<3, 3>(3 * j, 3 * j) += k;
			s.m_dense.block<3, 3>(3 * i, 3 * j) -= k;
			s.m_dense.block<3, 3>(3 * j, 3 * i) -= k;
		}
	// The lower-triangle blocks that are not zero, in a scrambled order (the class must not care).
	for (int c = 0; c < n; ++c)
		for (int r = c; r < n; ++r)
			if (r == c || s.m_dense.block<3, 3>(3 * r, 3 * c).norm() > 0) s.m_entries.push_back({r, c});
	std::shuffle(s.m_entries.begin(), s.m_entries.end(), rng);
	for (const btFemBlockLdlt::Entry& e : s.m_entries) s.m_values.push_back(s.m_dense.block<3, 3>(3 * e.m_row, 3 * e.m_col));
	return s;
}

bool factorize(btFemBlockLdlt& ldlt, const SpringSystem& s)
{
	for (size_t i = 0; i < s.m_values.size(); ++i) ldlt.value(int(i)) = s.m_values[i];
	return ldlt.factorize();
}
}  // namespace

TEST(FemBlockLdlt, SolvesAsTheDenseCholeskyOfTheSameMatrix)
{
	for (unsigned seed : {1u, 2u, 3u})
	{
		const SpringSystem s = makeSpringSystem(60, 1.0, seed);
		btFemBlockLdlt ldlt;
		ASSERT_TRUE(ldlt.analyze(s.m_n, s.m_entries));
		ASSERT_TRUE(factorize(ldlt, s));
		std::mt19937 rng(seed);
		std::normal_distribution<double> g;
		Eigen::VectorXd b(3 * s.m_n);
		for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = g(rng);
		Eigen::VectorXd x;
		ldlt.solve(b, x);
		const Eigen::VectorXd reference = s.m_dense.llt().solve(b);
		EXPECT_LT((x - reference).norm(), 1e-9 * reference.norm()) << "seed " << seed;
		EXPECT_LT((s.m_dense * x - b).norm(), 1e-9 * b.norm()) << "seed " << seed;
		// Fill-in is reported, and bounded by the dense lower triangle.
		EXPECT_GT(ldlt.numFactorBlocks(), 0);
		EXPECT_LE(ldlt.numFactorBlocks(), s.m_n * (s.m_n - 1) / 2);
	}
}

TEST(FemBlockLdlt, RefactorisesNewValuesOnTheSamePattern)
{
	SpringSystem s = makeSpringSystem(40, 1.0, 7);
	btFemBlockLdlt ldlt;
	ASSERT_TRUE(ldlt.analyze(s.m_n, s.m_entries));
	ASSERT_TRUE(factorize(ldlt, s));
	// Stiffer: every value scaled and the mass kept (another matrix, same pattern).
	for (size_t i = 0; i < s.m_values.size(); ++i)
	{
		const btFemBlockLdlt::Entry& e = s.m_entries[i];
		s.m_values[i] *= 10;
		if (e.m_row == e.m_col) s.m_values[i] -= 9 * Eigen::Matrix3d::Identity();
	}
	s.m_dense *= 10;
	s.m_dense -= 9 * Eigen::MatrixXd::Identity(3 * s.m_n, 3 * s.m_n);
	EXPECT_TRUE(ldlt.samePattern(s.m_n, s.m_entries));
	ASSERT_TRUE(factorize(ldlt, s));
	const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(3 * s.m_n, -1, 1);
	Eigen::VectorXd x = b;
	ldlt.solve(x, x);  // in place
	EXPECT_LT((s.m_dense * x - b).norm(), 1e-9 * b.norm());
}

TEST(FemBlockLdlt, RejectsIndefiniteMatricesAndBadPatterns)
{
	SpringSystem s = makeSpringSystem(20, 1.0, 3);
	btFemBlockLdlt ldlt;
	ASSERT_TRUE(ldlt.analyze(s.m_n, s.m_entries));
	// One node with a negative mass far larger than its springs: A is indefinite.
	for (size_t i = 0; i < s.m_entries.size(); ++i)
		if (s.m_entries[i].m_row == 5 && s.m_entries[i].m_col == 5) s.m_values[i] -= 1e6 * Eigen::Matrix3d::Identity();
	EXPECT_FALSE(factorize(ldlt, s));
	EXPECT_FALSE(ldlt.valid());
	// A NaN is no factorisation either.
	s = makeSpringSystem(20, 1.0, 3);
	s.m_values[0](0, 0) = std::numeric_limits<double>::quiet_NaN();
	EXPECT_FALSE(factorize(ldlt, s));

	EXPECT_FALSE(ldlt.analyze(2, {{0, 0}, {0, 1}, {1, 1}}));  // above the diagonal
	EXPECT_FALSE(ldlt.analyze(2, {{0, 0}, {1, 0}}));          // no diagonal block for node 1
	EXPECT_FALSE(ldlt.analyze(2, {{0, 0}, {1, 1}, {1, 1}}));  // repeated
	EXPECT_FALSE(ldlt.analyze(2, {{0, 0}, {2, 0}, {1, 1}}));  // out of range
}

namespace
{
/// Adds D (given by its lower-triangle blocks) to a dense symmetric matrix.
void addBlocks(Eigen::MatrixXd& dense, const std::vector<btFemBlockTriplet>& blocks)
{
	for (const btFemBlockTriplet& t : blocks)
	{
		dense.block<3, 3>(3 * t.m_row, 3 * t.m_col) += t.m_value;
		if (t.m_row != t.m_col) dense.block<3, 3>(3 * t.m_col, 3 * t.m_row) += t.m_value.transpose();
	}
}

/// Contact-like terms: a barrier k n n^T on single nodes, and one vertex-face coupling
/// J^T H J over four nodes (coefficients 1, -w0, -w1, -w2), in the lower triangle.
std::vector<btFemBlockTriplet> contactTerms(double k, const Eigen::Vector3d& normal)
{
	std::vector<btFemBlockTriplet> terms;
	const Eigen::Matrix3d H = k * normal * normal.transpose();
	for (int node : {3, 17, 29}) terms.push_back({node, node, H});
	const int nodes[4] = {41, 8, 12, 50};
	const double coeff[4] = {1, -0.2, -0.3, -0.5};
	for (int i = 0; i < 4; ++i)
		for (int j = 0; j < 4; ++j)
			if (nodes[j] <= nodes[i]) terms.push_back({nodes[i], nodes[j], coeff[i] * coeff[j] * H});
	return terms;
}
}  // namespace

// H = H0 + P^T D P, D on seven of 60 nodes: H0's factorisation corrected by btFemLowRankUpdate
// solves H as the dense Cholesky of H does (the Woodbury identity is exact), for a change that
// adds stiff barriers, for one that takes terms out again (D negative: the factorisation was
// built with them), and for none; and it declines a budget too small for its columns.
TEST(FemLowRankUpdate, CorrectsAFactorisationExactlyForAChangeOnAFewNodes)
{
	const SpringSystem s = makeSpringSystem(60, 1.0, 11);
	btFemBlockLdlt ldlt;
	ASSERT_TRUE(ldlt.analyze(s.m_n, s.m_entries));
	ASSERT_TRUE(factorize(ldlt, s));
	const int numDofs = 3 * s.m_n;
	const btFemLowRankUpdate::Solve solve = [&](const Eigen::VectorXd& b, Eigen::VectorXd& x) { ldlt.solve(b, x); };
	const double solveCost = ldlt.solveOperationCount(), unlimited = 1e300;
	const Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(numDofs, -1, 2);
	auto corrected = [&](const btFemLowRankUpdate& update) {
		Eigen::VectorXd z;
		ldlt.solve(r, z);
		update.apply(z);
		return z;
	};

	btFemLowRankUpdate update;
	// Barriers 1e3 and 1e7 times the springs' stiffness along a tilted normal.
	const Eigen::Vector3d normal = Eigen::Vector3d(1, 2, -0.5).normalized();
	for (double k : {1e6, 1e10})
	{
		const std::vector<btFemBlockTriplet> add = contactTerms(k, normal);
		ASSERT_TRUE(update.set(add, numDofs, solve, solveCost, unlimited)) << k;
		EXPECT_EQ(update.size(), 3 * 7);
		Eigen::MatrixXd H = s.m_dense;
		addBlocks(H, add);
		const Eigen::VectorXd reference = H.llt().solve(r);
		const Eigen::VectorXd x = corrected(update);
		EXPECT_LT((x - reference).norm(), 1e-8 * reference.norm()) << k;
		// Backward error: Woodbury's form cancels D's part of the answer, losing about the digits
		// of D's stiffness over H0's (1e7 here: 1e-16 x 1e7), which PCG takes in its stride.
		EXPECT_LT((H * x - r).norm(), 10 * 1e-16 * (k / 1e3) * H.norm() * x.norm()) << k;
	}
	// Taking terms out: H0 holds soft ones (the factorisation was built with them), H none.
	{
		SpringSystem withTerms = s;
		const std::vector<btFemBlockTriplet> terms = contactTerms(50.0, normal);
		addBlocks(withTerms.m_dense, terms);
		withTerms.m_entries.clear();
		withTerms.m_values.clear();
		for (int c = 0; c < s.m_n; ++c)
			for (int row = c; row < s.m_n; ++row)
				if (row == c || withTerms.m_dense.block<3, 3>(3 * row, 3 * c).norm() > 0)
				{
					withTerms.m_entries.push_back({row, c});
					withTerms.m_values.push_back(withTerms.m_dense.block<3, 3>(3 * row, 3 * c));
				}
		ASSERT_TRUE(ldlt.analyze(s.m_n, withTerms.m_entries));
		ASSERT_TRUE(factorize(ldlt, withTerms));
		update.clear();
		std::vector<btFemBlockTriplet> remove = terms;
		for (btFemBlockTriplet& t : remove) t.m_value = -t.m_value;
		ASSERT_TRUE(update.set(remove, numDofs, solve, solveCost, unlimited));
		const Eigen::VectorXd reference = s.m_dense.llt().solve(r);
		EXPECT_LT((corrected(update) - reference).norm(), 1e-8 * reference.norm());
		// The same terms added and taken out cancel: no correction, the factorisation as built.
		std::vector<btFemBlockTriplet> none = terms;
		none.insert(none.end(), remove.begin(), remove.end());
		ASSERT_TRUE(update.set(none, numDofs, solve, solveCost, unlimited));
		EXPECT_EQ(update.size(), 0);
		EXPECT_LT((corrected(update) - withTerms.m_dense.llt().solve(r)).norm(), 1e-9 * reference.norm());
	}
	// Seven nodes' columns cost 21 solves: a budget of 10 is declined, and no correction is left.
	update.clear();
	EXPECT_FALSE(update.set(contactTerms(1e6, normal), numDofs, solve, solveCost, 10 * solveCost));
	EXPECT_EQ(update.size(), 0);
}

namespace
{
std::vector<btFemBvh::Box> randomBoxes(int n, double size, unsigned seed)
{
	std::mt19937 rng(seed);
	std::uniform_real_distribution<double> u(0, 1);
	std::vector<btFemBvh::Box> boxes;
	for (int i = 0; i < n; ++i)
	{
		const Eigen::Vector3d c(u(rng), u(rng), u(rng));
		const Eigen::Vector3d half = size * Eigen::Vector3d(u(rng), u(rng), u(rng));
		boxes.emplace_back(c - half, c + half);
	}
	return boxes;
}
}  // namespace

TEST(FemBvh, QueriesFindExactlyTheOverlappingBoxesAfterRefits)
{
	btFemBvh a, b;
	std::vector<btFemBvh::Box> boxesA = randomBoxes(300, 0.03, 1), boxesB = randomBoxes(200, 0.04, 2);
	a.build(boxesA);
	b.build(boxesB);
	for (int round = 0; round < 3; ++round)
	{
		// Box queries against testing every box.
		for (const btFemBvh::Box& q : randomBoxes(50, 0.1, 10 + unsigned(round)))
		{
			std::vector<int> found, expected;
			a.query(q, found);
			for (int i = 0; i < int(boxesA.size()); ++i)
				if (boxesA[size_t(i)].intersects(q)) expected.push_back(i);
			EXPECT_EQ(found, expected);  // ascending, as documented
		}
		// Tree against tree.
		std::vector<std::pair<int, int>> pairs, expected;
		a.query(b, pairs);
		for (int i = 0; i < int(boxesA.size()); ++i)
			for (int j = 0; j < int(boxesB.size()); ++j)
				if (boxesA[size_t(i)].intersects(boxesB[size_t(j)])) expected.emplace_back(i, j);
		std::sort(pairs.begin(), pairs.end());
		EXPECT_EQ(pairs, expected);
		EXPECT_FALSE(expected.empty());
		// Move everything (as a deforming body does) and refit: the tree built for the first
		// positions must still answer exactly.
		boxesA = randomBoxes(300, 0.03, 100 + unsigned(round));
		boxesB = randomBoxes(200, 0.04, 200 + unsigned(round));
		a.refit(boxesA);
		b.refit(boxesB);
	}
}
