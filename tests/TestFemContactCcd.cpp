// Contact: continuous detection. A small stiff body at 20 m/s against a plate two elements
// thick, h = 1/60 s (it moves 0.33 m a substep, eight plate thicknesses), must never pass.
#include "FemContactTestUtil.h"

#include <algorithm>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);
const btScalar kPlateHalf = 0.02f;  // 4 cm thick: two 2 cm elements

/// Lowest node coordinate along z.
btScalar minZ(const btFemBody& b)
{
	btVector3 lo, hi;
	b.getAabb(lo, hi);
	return lo.z();
}

void runTunnelling(btFemBody& projectile, FemTestWorld& w, btScalar plateBack, const char* what)
{
	double worst = 0;
	btScalar lowest = 1e9f;
	for (int step = 0; step < 60; ++step)
	{
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
		lowest = std::min(lowest, minZ(projectile));
		ASSERT_GT(minZ(projectile), plateBack) << what << ": passed the plate's back face at step " << step;
		ASSERT_GT(projectile.getCenterOfMass().z(), plateBack) << what << ": centre of mass behind the plate at step " << step;
	}
	std::printf("%s: deepest node z %.4f (plate back %.4f), worst penetration %.3g m, final vz %.3g m/s\n", what, double(lowest), double(plateBack),
				worst, double(projectile.getLinearMomentum().z() / projectile.getTotalMass()));
	EXPECT_LT(worst, 2e-3);
	// It was stopped, not slowed: moving away or resting at the end.
	EXPECT_GT(projectile.getLinearMomentum().z() / projectile.getTotalMass(), -0.5f);
}
}  // namespace

TEST(FemContactCcd, StiffBodyAt20MetresPerSecondDoesNotTunnelThinFemPlate)
{
	FemTestWorld w;
	auto plate = makeBox(btVector3(0.3f, 0.3f, kPlateHalf), {{6, 6, 2}}, btFemMaterial(1e6f, 0.3f, 1000, 1.0f), btVector3(0, 0, 0), "plate");
	// Clamp the rim.
	for (int i = 0; i < plate->getNumNodes(); ++i)
	{
		const btVector3 p = plate->getNodePosition(i);
		if (std::abs(p.x()) > 0.299f || std::abs(p.y()) > 0.299f) plate->fixNode(i);
	}
	w.m_world.addFemBody(plate.get());
	auto cube = makeBox(btVector3(0.04f, 0.04f, 0.04f), {{2, 2, 2}}, btFemMaterial(1e7f, 0.3f, 2000), btVector3(0.01f, -0.02f, 0.25f), "bullet");
	cube->setLinearVelocity(btVector3(0, 0, -20));
	w.m_world.addFemBody(cube.get());
	runTunnelling(*cube, w, -kPlateHalf, "FEM cube vs FEM plate");
}

TEST(FemContactCcd, StiffBallAt20MetresPerSecondDoesNotTunnelThinRigidBox)
{
	FemTestWorld w;
	btBoxShape plateShape(btVector3(0.3f, 0.3f, kPlateHalf));
	btRigidBody plate(0, nullptr, &plateShape);
	RigidInWorld plateInWorld(w.m_world, &plate);
	auto ball = makeBall(0.04f, 3, btFemMaterial(1e7f, 0.3f, 2000), btVector3(0, 0, 0.25f), "ball");
	ball->setLinearVelocity(btVector3(0, 0, -20));
	w.m_world.addFemBody(ball.get());
	runTunnelling(*ball, w, -kPlateHalf, "FEM ball vs static btBoxShape");
}

TEST(FemContactCcd, EdgeAgainstEdgeIsCaught)
{
	// Two bars crossed at right angles, moving through each other edge first: no vertex of either
	// ever comes near a face of the other, only their edges meet.
	FemTestWorld w;
	// Square bars turned 45 degrees about their own axes, so an edge of each faces the other.
	auto lower = makeBox(btVector3(0.3f, 0.03f, 0.03f), {{6, 1, 1}}, btFemMaterial(1e7f, 0.3f, 1000), btVector3(0, 0, 0), "lower");
	auto upper = makeBox(btVector3(0.03f, 0.3f, 0.03f), {{1, 6, 1}}, btFemMaterial(1e7f, 0.3f, 1000), btVector3(0, 0, 0), "upper");
	lower->transform(btTransform(btQuaternion(btVector3(1, 0, 0), SIMD_PI / 4), btVector3(0, 0, 0)));
	upper->transform(btTransform(btQuaternion(btVector3(0, 1, 0), SIMD_PI / 4), btVector3(0, 0, 0.2f)));
	lower->fixNodesInAabb(btVector3(-1, -1, -1), btVector3(1, 1, 1));
	upper->setLinearVelocity(btVector3(0, 0, -6));
	w.m_world.addFemBody(lower.get());
	w.m_world.addFemBody(upper.get());
	int edgeEdge = 0;
	for (int step = 0; step < 30; ++step)
	{
		w.step(1, kH);
		edgeEdge += w.m_world.getContactStats().m_numEdgeEdge;
		ASSERT_GT(upper->getCenterOfMass().z(), 0.0f) << "the upper bar passed through at step " << step;
	}
	std::printf("crossed bars: edge-edge contacts seen %d, upper bar centre z %.4f\n", edgeEdge, double(upper->getCenterOfMass().z()));
	EXPECT_GT(edgeEdge, 0);
	EXPECT_GT(upper->getCenterOfMass().z(), 0.04f);
}
