// Contact: bodies coming to rest on each other (soft cube on a soft slab, a stack of three).
#include "FemContactTestUtil.h"

#include <algorithm>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);

/// A slab 1.0 x 0.2 x 1.0 m with its top at y = 0, fixed along its base.
std::unique_ptr<btFemBody> makeSlab(FemTestWorld& w)
{
	auto slab = makeBox(btVector3(0.5f, 0.1f, 0.5f), {{6, 2, 6}}, btFemMaterial(2e5f, 0.3f, 1000, 1.0f), btVector3(0, -0.1f, 0), "slab");
	EXPECT_GT(fixPlane(*slab, 1, -0.2f), 0);
	w.m_world.addFemBody(slab.get());
	return slab;
}
}  // namespace

TEST(FemContact, SoftCubeComesToRestOnSoftSlab)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	auto slab = makeSlab(w);
	const btScalar size = 0.2f;
	auto cube = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, btFemMaterial(1e5f, 0.3f, 1000, 1.0f), btVector3(0, 0.15f, 0), "cube");
	w.m_world.addFemBody(cube.get());
	double worst = 0, maxContactMs = 0;
	double keLate = 0;
	for (int step = 0; step < 240; ++step)
	{
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
		maxContactMs = std::max(maxContactMs, 1e3 * w.m_world.getContactStats().m_seconds);
		if (step >= 200) keLate = std::max(keLate, double(cube->getKineticEnergy() + slab->getKineticEnergy()));
	}
	btVector3 lo, hi, slo, shi;
	cube->getAabb(lo, hi);
	slab->getAabb(slo, shi);
	const double weightScale = double(cube->getTotalMass()) * 9.81 * size;  // J
	std::printf("cube on slab: worst penetration %.3g m (limit %.3g), late KE %.3g J (m g L %.3g J), gap %.3g m, contacts %d, max contact %.2f ms\n",
				worst, 1e-3 * size, keLate, weightScale, double(lo.y() - shi.y()), w.m_world.getContactStats().m_numContacts, maxContactMs);
	EXPECT_LT(worst, 1e-3 * size);
	EXPECT_LT(keLate, 1e-5 * weightScale);
	// Resting on the slab: not fallen through, not floating, and the slab carries it (it sags).
	EXPECT_GT(lo.y(), shi.y() - 0.01f);
	EXPECT_LT(lo.y(), shi.y() + 0.01f);
	EXPECT_LT(shi.y(), 0.0f);
	EXPECT_GT(w.m_world.getContactStats().m_numContacts, 0);
}

TEST(FemContact, ThreeStackedSoftCubesStayStackedWithoutJitter)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btStaticPlaneShape groundShape(btVector3(0, 1, 0), 0);
	btRigidBody ground(0, nullptr, &groundShape);
	RigidInWorld groundInWorld(w.m_world, &ground);
	std::vector<std::unique_ptr<btFemBody>> cubes;
	const btScalar half = 0.1f, spacing = 0.005f;
	for (int i = 0; i < 3; ++i)
	{
		const btScalar y = half + i * (2 * half + spacing) + spacing;
		// Rubber-like (E = 1 MPa). Softer stacks on this coarse mesh still show slowly growing
		// jitter (see docs/contact.md, known limits).
		cubes.push_back(makeBox(btVector3(half, half, half), {{3, 3, 3}}, btFemMaterial(1e6f, 0.3f, 1000, 1.0f), btVector3(0, 0, 0), "cube"));
		// Each turned a little about the vertical, as a hand-built stack is: exactly coincident
		// rims are a degenerate case of their own (docs/contact.md).
		cubes.back()->transform(btTransform(btQuaternion(btVector3(0, 1, 0), btScalar(0.15 * i)), btVector3(0, y, 0)));
		w.m_world.addFemBody(cubes.back().get());
	}
	auto totalKe = [&]() {
		double ke = 0;
		for (const auto& c : cubes) ke += double(c->getKineticEnergy());
		return ke;
	};
	double worst = 0, keEarly = 0, keLate = 0;
	btVector3 top5s(0, 0, 0);
	const int steps = 600;  // 10 s
	for (int step = 0; step < steps; ++step)
	{
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
		if (step >= 240 && step < 360) keEarly = std::max(keEarly, totalKe());  // seconds 4-6
		if (step >= 480) keLate = std::max(keLate, totalKe());                  // seconds 8-10
		if (step == 299) top5s = cubes[2]->getCenterOfMass();
	}
	const btVector3 top10s = cubes[2]->getCenterOfMass();
	const double weightScale = 3 * double(cubes[0]->getTotalMass()) * 9.81 * 0.2;
	std::printf("stack: worst penetration %.3g m, max KE 4-6 s %.3g J, 8-10 s %.3g J, top cube drift 5-10 s %.3g m, contacts %d\n", worst, keEarly,
				keLate, double((top10s - top5s).length()), w.m_world.getContactStats().m_numContacts);
	EXPECT_LT(worst, 1e-3 * 0.2);
	EXPECT_LT(keLate, 1e-6 * weightScale);
	EXPECT_LE(keLate, keEarly + 1e-9 * weightScale);  // no growth
	EXPECT_LT((top10s - top5s).length(), 1e-3f);
	// Still a stack: each cube above the one below, centred.
	for (int i = 1; i < 3; ++i)
	{
		const btVector3 below = cubes[size_t(i - 1)]->getCenterOfMass(), above = cubes[size_t(i)]->getCenterOfMass();
		EXPECT_GT(above.y() - below.y(), 0.18f);
		EXPECT_LT(btVector3(above.x() - below.x(), 0, above.z() - below.z()).length(), 0.01f);
	}
}

// A block of 1,331 nodes alone on a frictionless static ground is preconditioned in the contact
// solve by its two-level preconditioner (block Jacobi plus the aggregates' rigid modes, built on
// A plus the barrier terms) instead of an exact factorisation, which cost 1.5 ms a PCG iteration
// on such a block (issue 33). The physics must not notice: resting on a frictionless support a
// column carries its own weight in uniaxial stress, sigma_yy = -rho g (L - y), so it shortens by
// rho g L^2 / (2 E), exactly representable by linear tets (the patch test's linear field).
TEST(FemContact, LargeBlockRestingAloneShortensByItsSelfWeight)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btBoxShape groundShape(btVector3(2, 0.5f, 2));
	btRigidBody ground(0, nullptr, &groundShape);
	ground.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, -0.5f, 0)));
	ground.setFriction(0);
	RigidInWorld groundInWorld(w.m_world, &ground);
	const double E = 1e5, rho = 1000, g = 9.81, L = 0.2;
	auto block = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{10, 10, 10}}, btFemMaterial(btScalar(E), 0.3f, btScalar(rho), 4.0f), btVector3(0, 0.1005f, 0), "block");
	block->setFriction(0);
	ASSERT_GE(block->getNumNodes(), 1000);
	w.m_world.addFemBody(block.get());
	std::vector<int> top, bottom;
	for (int i = 0; i < block->getNumNodes(); ++i)
	{
		if (block->getNodePosition(i).y() > 0.2005f - 1e-4f) top.push_back(i);
		if (block->getNodePosition(i).y() < 0.0005f + 1e-4f) bottom.push_back(i);
	}
	double worst = 0;
	w.m_world.resetProfile();
	for (int step = 0; step < 240; ++step)
	{
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
	}
	auto meanY = [&](const std::vector<int>& nodes) {
		double sum = 0;
		for (int i : nodes) sum += double(block->getNodePosition(i).y());
		return sum / double(nodes.size());
	};
	const double shortening = L - (meanY(top) - meanY(bottom)), expected = rho * g * L * L / (2 * E);
	double fastest = 0;
	for (int i = 0; i < block->getNumNodes(); ++i) fastest = std::max(fastest, double(block->getNodeVelocity(i).length()));
	const btFemContactStats& profile = w.m_world.getProfile();
	std::printf("block of %d nodes on a frictionless ground: shortening %.4g m (rho g L^2 / 2E = %.4g m), penetration %.3g m, fastest node %.3g m/s, "
				"Newton iterations %d, PCG %d, factorisations %d\n",
				block->getNumNodes(), shortening, expected, worst, fastest, profile.m_totalNewtonIterations, profile.m_totalCgIterations, profile.m_factorizations);
	EXPECT_NEAR(shortening, expected, 0.03 * expected);
	EXPECT_LT(worst, 1e-3 * L);
	EXPECT_LT(fastest, 1e-4);
	EXPECT_GT(profile.m_totalNewtonIterations, 0);  // in contact all along
	EXPECT_EQ(profile.m_factorizations, 0);         // and preconditioned without a factorisation
}
