// Cantilever beams against beam theory: small deflection (Euler-Bernoulli / Timoshenko) with
// mesh refinement, and large deflection against the elastica.
#include "FemTestUtil.h"
#include "ReleasePassOnly.h"

#include <gtest/gtest.h>
#include <cmath>

namespace
{
const double kLength = 1.0, kWidth = 0.1, kE = 1e7, kNu = 0.3;
const double kI = kWidth * kWidth * kWidth * kWidth / 12;

struct Cantilever
{
	std::unique_ptr<btFemBody> m_body;
	std::vector<int> m_tip;  ///< nodes of the free end face
};

/// Beam along +x from x = 0 (clamped) to x = L, cross-section kWidth^2, n x n/10 x n/10 cells.
Cantilever makeCantilever(int cellsAlong, int cellsAcross)
{
	btFemTetMesh mesh = btFemTetMesh::box(btVector3(btScalar(kLength / 2), btScalar(kWidth / 2), btScalar(kWidth / 2)), cellsAlong, cellsAcross, cellsAcross);
	mesh.translate(btVector3(btScalar(kLength / 2), 0, 0));
	Cantilever c;
	c.m_body.reset(new btFemBody(mesh, btFemMaterial(btScalar(kE), btScalar(kNu), 1000)));
	c.m_body->fixNodesInAabb(btVector3(-1e-4f, -1, -1), btVector3(1e-4f, 1, 1));
	for (int i = 0; i < c.m_body->getNumNodes(); ++i)
		if (std::abs(c.m_body->getNodeRestPosition(i).x() - kLength) < 1e-4) c.m_tip.push_back(i);
	return c;
}

/// Applies a total downward (-y) tip force P spread evenly over the end face; returns the
/// static tip deflection (mean over the face) and the mean shortening along x.
std::pair<double, double> tipResponse(Cantilever& c, double P, bool corotational, int loadSteps)
{
	for (int n : c.m_tip) c.m_body->addNodeForce(n, btVector3(0, btScalar(-P / c.m_tip.size()), 0));
	btFemStaticSettings settings;
	settings.m_corotational = corotational;
	settings.m_loadSteps = loadSteps;
	settings.m_tolerance = 1e-6;
	const btFemStaticResult result = c.m_body->solveStatic(btVector3(0, 0, 0), settings);
	EXPECT_TRUE(result.m_converged) << "residual " << result.m_residual;
	double v = 0, u = 0;
	for (int n : c.m_tip)
	{
		v += -(c.m_body->getNodePosition(n).y() - c.m_body->getNodeRestPosition(n).y());
		u += -(c.m_body->getNodePosition(n).x() - c.m_body->getNodeRestPosition(n).x());
	}
	return {v / c.m_tip.size(), u / c.m_tip.size()};
}

double timoshenkoTip(double P)
{
	const double G = kE / (2 * (1 + kNu)), A = kWidth * kWidth;
	return P * kLength * kLength * kLength / (3 * kE * kI) + P * kLength / (5.0 / 6.0 * G * A);
}
}  // namespace

TEST(FemBeam, SmallDeflectionConvergesToTimoshenko)
{
	// Small load: tip deflection ~ 1e-3 L, well inside the linear regime.
	const double P = 3 * kE * kI * 1e-3 / (kLength * kLength * kLength);
	const double theory = timoshenkoTip(P);
	double previousError = 1e9;
	const int refinements[3][2] = {{20, 2}, {40, 4}, {80, 8}};
	for (const auto& cells : refinements)
	{
		Cantilever c = makeCantilever(cells[0], cells[1]);
		const double ratio = tipResponse(c, P, true, 1).first / theory;
		const double error = std::abs(1 - ratio);
		RecordProperty("tip_ratio_" + std::to_string(cells[0]), std::to_string(ratio));
		std::printf("cells %dx%dx%d: FEM / Timoshenko = %.4f\n", cells[0], cells[1], cells[1], ratio);
		EXPECT_LT(error, previousError) << "refinement must reduce the error";
		previousError = error;
		if (cells[1] >= 8) EXPECT_LT(error, 0.10) << "8 tets through the thickness";
	}
}

TEST(FemBeam, LargeDeflectionFollowsTheElastica)
{
	BULLETFEM_RELEASE_PASS_ONLY("FemBeam.SmallDeflectionConvergesToTimoshenko (the same beam solve)");
	// Linear tets are stiffer than the beam (shear locking), so first measure this mesh's
	// effective bending stiffness with a small linear load, then load it to alpha = P L^2 / EI = 2
	// of that stiffness. The elastica gives tip v/L = 0.4935 and shortening u/L = 0.1606; linear
	// theory gives v/L = 2/3 and no shortening.
	const double small = 3 * kE * kI * 1e-4 / (kLength * kLength * kLength);
	Cantilever probe = makeCantilever(40, 4);
	const double stiffening = tipResponse(probe, small, false, 1).first / (small * kLength * kLength * kLength / (3 * kE * kI));
	ASSERT_GT(stiffening, 0.5);
	ASSERT_LT(stiffening, 1.0);
	const double P = 2 * kE * kI / (stiffening * kLength * kLength);

	Cantilever corotational = makeCantilever(40, 4);
	const auto large = tipResponse(corotational, P, true, 8);
	Cantilever linear = makeCantilever(40, 4);
	const double linearTip = tipResponse(linear, P, false, 1).first;
	std::printf("alpha=2: corotational v/L %.4f u/L %.4f, linear v/L %.4f, elastica 0.4935 / 0.1606\n", large.first, large.second, linearTip);
	EXPECT_NEAR(large.first / kLength, 0.4935, 0.05 * 0.4935);
	EXPECT_NEAR(large.second / kLength, 0.1606, 0.05 * 0.1606);
	EXPECT_NEAR(linearTip / kLength, 2.0 / 3.0, 0.02);
	EXPECT_LT(std::abs(large.first / kLength - 0.4935), 0.2 * std::abs(linearTip / kLength - 0.4935));
}
