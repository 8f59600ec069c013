// Contact between bodies of very different stiffness, and the CG stop test of a body at rest.
#include "FemContactTestUtil.h"

#include <algorithm>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);

struct SoftOnStiff
{
	double m_peakSlabEnergy = 0;  ///< J
	double m_worstPenetration = 0; ///< m
	double m_lateKinetic = 0;     ///< J
};

/// A soft cube (E = 20 kPa) dropped from 2 cm onto a slab 5000 times stiffer, fixed along its base.
SoftOnStiff dropSoftCubeOnStiffSlab()
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	auto slab = makeBox(btVector3(0.3f, 0.1f, 0.3f), {{4, 2, 4}}, btFemMaterial(1e8f, 0.3f, 1000, 1.0f), btVector3(0, -0.1f, 0), "slab");
	EXPECT_GT(fixPlane(*slab, 1, -0.2f), 0);
	w.m_world.addFemBody(slab.get());
	auto cube = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, btFemMaterial(2e4f, 0.3f, 1000, 1.0f), btVector3(0, 0.12f, 0), "cube");
	w.m_world.addFemBody(cube.get());
	SoftOnStiff r;
	for (int step = 0; step < 480; ++step)
	{
		w.step(1, kH);
		r.m_peakSlabEnergy = std::max(r.m_peakSlabEnergy, double(slab->getElasticEnergy()));
		r.m_worstPenetration = std::max(r.m_worstPenetration, penetration(w.m_world));
		if (step >= 420) r.m_lateKinetic = std::max(r.m_lateKinetic, double(cube->getKineticEnergy()));
	}
	return r;
}
}  // namespace

// In the coupled solve the stiff slab deforms only as much as the soft cube's weight and impact
// load it: it must not store energy that no force did work for.
TEST(FemContactStiffness, StiffSlabUnderSoftCubeStoresOnlyItsStaticLoadEnergy)
{
	const SoftOnStiff weighted = dropSoftCubeOnStiffSlab();
	// Theory: the cube's weight W on its footprint A compresses the slab (thickness t) by
	// W t / (E A), storing W^2 t / (2 E A); the dynamic peak of a 2 cm drop is at most a few times it.
	const double W = 1000 * 0.2 * 0.2 * 0.2 * 9.81, A = 0.2 * 0.2, t = 0.2, E = 1e8;
	const double staticEnergy = W * W * t / (2 * E * A);
	std::printf("stiff slab under soft cube: peak slab energy %.3g J (static load %.3g J); penetration %.3g m; late KE %.3g J\n",
				weighted.m_peakSlabEnergy, staticEnergy, weighted.m_worstPenetration, weighted.m_lateKinetic);
	EXPECT_LT(weighted.m_peakSlabEnergy, 100 * staticEnergy);
	EXPECT_EQ(weighted.m_worstPenetration, 0.0);  // barrier contact: nothing penetrates
	EXPECT_LT(weighted.m_lateKinetic, 1e-4 * 8 * 9.81 * 0.2);  // at rest: KE < 1e-4 m g size
}

// Forces of round-off size (a body at rest) must not make CG run to its cap.
TEST(FemSolver, BodyAtRestCostsNoCgIterations)
{
	FemTestWorld w(btVector3(0, 0, 0));
	auto plate = makeBox(btVector3(0.27f, 0.02f, 0.15f), {{6, 1, 3}}, btFemMaterial(1e8f, 0.3f, 1000, 2.0f), btVector3(0, 0, 0), "plate");
	EXPECT_GT(fixPlane(*plate, 0, -0.27f), 0);
	w.m_world.addFemBody(plate.get());
	int worst = 0;
	for (int step = 0; step < 30; ++step)
	{
		w.step(1, kH);
		worst = std::max(worst, plate->getLastStepStats().m_cgIterations);
		EXPECT_TRUE(plate->getLastStepStats().m_cgConverged);
	}
	EXPECT_LE(worst, 1);
	// And the floor costs no accuracy where forces are real: a node force is answered in full.
	const int tip = nearestRestNode(*plate, btVector3(0.27f, 0.02f, 0.15f));
	ASSERT_FALSE(plate->isNodeFixed(tip));
	plate->addNodeForce(tip, btVector3(0, 1, 0));
	const btVector3 before = plate->getNodePosition(tip);
	w.step(1, kH);
	EXPECT_GT(plate->getLastStepStats().m_cgIterations, 1);
	EXPECT_GT(plate->getNodePosition(tip).y(), before.y());
}

namespace
{
/// A 2 kPa ball (radius 0.1 m) driven at 10 m/s^2 into the rim of a plate 5e4 times stiffer
/// (the soft-robot scene's setting, Fig. 2); returns the largest node speed relative to the
/// ball's centre of mass over 1 s.
double softBallIntoRimPeakNodeSpeed()
{
	FemTestWorld w(btVector3(0, 10, 0));  // the push: a uniform acceleration of every node
	auto plate = makeBox(btVector3(0.27f, 0.02f, 0.15f), {{14, 2, 6}}, btFemMaterial(1e8f, 0.3f, 1000, 2.0f), btVector3(-0.36f, 0.3f, 0), "plate");
	plate->fixNodesInAabb(btVector3(-0.64f, 0.2f, -0.2f), btVector3(-0.62f, 0.4f, 0.2f));
	w.m_world.addFemBody(plate.get());
	auto ball = makeBall(0.1f, 7, btFemMaterial(2e3f, 0.3f, 1000, 1.0f), btVector3(0, 0.12f, 0), "ball");
	w.m_world.addFemBody(ball.get());
	double peak = 0;
	for (int step = 0; step < 60; ++step)
	{
		w.step(1, kH);
		const btVector3 mean = ball->getLinearMomentum() / ball->getTotalMass();
		for (int i = 0; i < ball->getNumNodes(); ++i) peak = std::max(peak, double((ball->getNodeVelocity(i) - mean).length()));
	}
	return peak;
}
}  // namespace

// A soft ball pushed onto a stiff plate's rim: contact forces come from the coupled solve, so
// no node is flung (the post-solve contact of earlier versions flung two nodes at 16-21 m/s).
TEST(FemContactStiffness, SoftBallMeetingARimDoesNotFlingItsNodes)
{
	const double peak = softBallIntoRimPeakNodeSpeed();
	std::printf("soft ball into a rim: peak node speed relative to the centre of mass %.2f m/s\n", peak);
	// The ball meets the rim at about 1.1 m/s (6 cm at 10 m/s^2); its nodes may swing around the
	// rim at a few times that.
	EXPECT_LT(peak, 3 * 1.1);
}
