// Contact springs in the implicit solve (btFemContactSpring): a body held on a plane by them,
// checked against the static load balance, and released where they would pull.
#include "FemContactTestUtil.h"

#include <algorithm>
#include <cstdio>

namespace
{
const double kH = 1.0 / 60;

/// Offers one spring per bottom node of `cube`: the plane y = 0, stiffness k.
void offerFloorSprings(btFemBody& cube, const std::vector<int>& bottom, double k)
{
	for (int node : bottom)
	{
		btFemContactSpring s;
		s.m_nodes = {{node, 0, 0}};
		s.m_count = 1;
		s.m_normal = Eigen::Vector3d::UnitY();
		s.m_offset = 0;
		s.m_stiffness = k;
		cube.addContactSpringForSubstep(s);
	}
}

std::vector<int> nodesAtHeight(const btFemBody& body, double y)
{
	std::vector<int> out;
	for (int i = 0; i < body.getNumNodes(); ++i)
		if (std::abs(double(body.getNodePosition(i).y()) - y) < 1e-6) out.push_back(i);
	return out;
}
}  // namespace

// Load balance: at rest the springs carry the weight, sum_i k (0 - y_i) = M g, so the bottom
// sinks by M g / (N k) on average; and nothing moves any more.
TEST(FemContactSprings, BodyRestsOnSpringsWithItsWeightBalanced)
{
	btFemBody cube(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}), btFemMaterial(1e6f, 0.3f, 1000, 2.0f));
	cube.transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.1f, 0)));
	const std::vector<int> bottom = nodesAtHeight(cube, 0.0);
	ASSERT_EQ(bottom.size(), 16u);
	const double k = 1e6;
	for (int step = 0; step < 600; ++step)
	{
		offerFloorSprings(cube, bottom, k);
		cube.stepDynamics(kH, btVector3(0, -9.81f, 0));
	}
	double meanY = 0;
	for (int node : bottom) meanY += double(cube.getNodePosition(node).y()) / double(bottom.size());
	const double expected = -double(cube.getTotalMass()) * 9.81 / (double(bottom.size()) * k);
	std::printf("springs: mean bottom height %.4g m (load balance %.4g m), KE %.3g J, active %d of %d\n", meanY, expected,
				double(cube.getKineticEnergy()), cube.getLastStepStats().m_springs.m_numActive, cube.getLastStepStats().m_springs.m_numSprings);
	EXPECT_NEAR(meanY, expected, 0.02 * std::abs(expected));
	EXPECT_LT(double(cube.getKineticEnergy()), 1e-9);
	EXPECT_EQ(cube.getLastStepStats().m_springs.m_numActive, 16);
}

// No glue: a body moving onto the plane but pulled off it within the step leaves exactly as it
// would with no springs (they activate on the predicted approach, then are released).
TEST(FemContactSprings, SpringsThatWouldPullAreReleased)
{
	auto run = [](bool springs) {
		btFemBody cube(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), {{2, 2, 2}}), btFemMaterial(1e6f, 0.3f, 1000, 2.0f));
		cube.transform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.1f, 0)));
		for (int i = 0; i < cube.getNumNodes(); ++i) cube.setNodeVelocity(i, btVector3(0, -0.2f, 0));
		const std::vector<int> bottom = nodesAtHeight(cube, 0.0);
		if (springs) offerFloorSprings(cube, bottom, 1e6);
		cube.addAccelerationForSubstep(btVector3(0, 60, 0));  // up at 60 m/s^2 against 9.81 down
		cube.stepDynamics(kH, btVector3(0, -9.81f, 0));
		return std::make_pair(cube.getCenterOfMass(), cube.getLastStepStats().m_springs);
	};
	const auto with = run(true), without = run(false);
	std::printf("pulled off: centre of mass y %.7f with springs, %.7f without; %d released, %d re-solves\n", double(with.first.y()),
				double(without.first.y()), with.second.m_numReleased, with.second.m_numResolves);
	EXPECT_NEAR(with.first.y(), without.first.y(), 1e-7f);
	// Backward Euler with mass damping alpha = 2, one step: v = (-0.2 + h (60 - 9.81)) / (1 + h alpha), y = 0.1 + h v.
	EXPECT_NEAR(double(with.first.y()), 0.1 + kH * (-0.2 + kH * (60 - 9.81)) / (1 + 2 * kH), 1e-6);
	EXPECT_EQ(with.second.m_numReleased, 9);  // the 3 x 3 bottom nodes: all were active, none may pull
	EXPECT_EQ(with.second.m_numActive, 0);
}

TEST(FemContactSprings, BadSpringsAreRejected)
{
	btFemBody cube(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), {{1, 1, 1}}), btFemMaterial(1e6f, 0.3f, 1000));
	btFemContactSpring s;
	s.m_stiffness = 1;
	s.m_nodes = {{cube.getNumNodes(), 0, 0}};
	EXPECT_THROW(cube.addContactSpringForSubstep(s), btFemError);
	s.m_nodes = {{0, 0, 0}};
	s.m_normal = Eigen::Vector3d(0, 2, 0);
	EXPECT_THROW(cube.addContactSpringForSubstep(s), btFemError);
	s.m_normal = Eigen::Vector3d::UnitY();
	s.m_stiffness = 0;
	EXPECT_THROW(cube.addContactSpringForSubstep(s), btFemError);
	s.m_stiffness = 1;
	s.m_offset = std::nan("");
	EXPECT_THROW(cube.addContactSpringForSubstep(s), btFemError);
}
