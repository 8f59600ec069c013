// Determinism (issue 8): the same world stepped twice gives bit-identical node positions, on one
// thread and on two. The body is large enough (> btFemParallel::kMinParallelItems nodes) that the
// solver stages really run in parallel; contact with a second FEM body and a rigid box is on.
#include "FemContactTestUtil.h"
#include "ReleasePassOnly.h"

#include <gtest/gtest.h>
#include <vector>

namespace
{
struct Final
{
	std::vector<Eigen::VectorXd> m_fem;
	btVector3 m_rigid;
	int m_cgIterations = 0;
};

// Under the sanitizers (10-25x slower) the runs are half as long: four substeps still land the
// ball on the slab (a 1 cm fall takes 45 ms) and run every threaded stage, which is what the
// sanitizers look at; the Release pass keeps eight.
#if defined(__SANITIZE_ADDRESS__)
constexpr int kSubsteps = 4;
#else
constexpr int kSubsteps = 8;
#endif

Final runOnce(int threads)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	// 24 x 3 x 24 cells: 25 * 4 * 25 = 2500 nodes, over the 2048 where threads start.
	auto slab = makeBox(btVector3(0.3f, 0.05f, 0.3f), {{24, 3, 24}}, btFemMaterial(1e5f, 0.35f, 1000, 0.5f, 0.001f), btVector3(0, 0, 0), "slab");
	fixPlane(*slab, 0, -0.3f);
	fixPlane(*slab, 0, 0.3f);
	auto ball = makeBall(0.06f, 3, btFemMaterial(1e6f, 0.3f, 1000), btVector3(0.05f, 0.12f, 0), "ball");
	for (btFemBody* body : {slab.get(), ball.get()})
	{
		body->getSolverSettings().m_numThreads = threads;
		world.m_world.addFemBody(body);
	}
	btBoxShape shape(btVector3(0.04f, 0.04f, 0.04f));
	btVector3 inertia;
	shape.calculateLocalInertia(0.5f, inertia);
	btDefaultMotionState motion(btTransform(btQuaternion::getIdentity(), btVector3(-0.15f, 0.1f, 0.05f)));
	btRigidBody box(btRigidBody::btRigidBodyConstructionInfo(0.5f, &motion, &shape, inertia));
	world.m_world.addRigidBody(&box);
	Final out;
	for (int i = 0; i < kSubsteps; ++i)
	{
		world.step(1, btScalar(1.0 / 60));
		out.m_cgIterations += slab->getLastStepStats().m_cgIterations;
	}
	out.m_fem = {slab->getPositions(), ball->getPositions()};
	out.m_rigid = box.getCenterOfMassPosition();
	world.m_world.removeRigidBody(&box);
	return out;
}

void expectIdentical(const Final& a, const Final& b, const char* what)
{
	for (size_t i = 0; i < a.m_fem.size(); ++i)
		EXPECT_TRUE(a.m_fem[i] == b.m_fem[i]) << what << ": FEM body " << i << " differs by up to " << (a.m_fem[i] - b.m_fem[i]).cwiseAbs().maxCoeff() << " m";
	EXPECT_EQ(a.m_rigid.x(), b.m_rigid.x()) << what;
	EXPECT_EQ(a.m_rigid.y(), b.m_rigid.y()) << what;
	EXPECT_EQ(a.m_rigid.z(), b.m_rigid.z()) << what;
	EXPECT_EQ(a.m_cgIterations, b.m_cgIterations) << what;
}
}  // namespace

TEST(FemDeterminism, SameWorldTwiceIsBitIdenticalOnOneAndOnTwoThreads)
{
	// Four runs of a 2,500-node slab in contact: over the 600 s limit under ASan (the group's
	// factorisation).
	BULLETFEM_RELEASE_PASS_ONLY("FemDeterminism.OneAndTwoThreadsAgreeBitForBit (two of the four runs)");
	const Final one = runOnce(1), again = runOnce(1), two = runOnce(2), twoAgain = runOnce(2);
	expectIdentical(one, again, "one thread, twice");
	expectIdentical(two, twoAgain, "two threads, twice");
	// Something happened: the ball landed on the slab.
	double y = 0;
	for (Eigen::Index i = 1; i < one.m_fem[1].size(); i += 3) y += one.m_fem[1][i] / double(one.m_fem[1].size() / 3);
	EXPECT_LT(y, 0.12);
}

// btFemSolverSettings::m_numThreads promises bit-identical results for any thread count. Disabled
// at first (one and two threads differed on this world); enabled in issue 8 after 10 passing runs
// of 10 in Release and 2 of 2 under ASan/UBSan on 07624c6 (docs/robustness.md, "Determinism").
TEST(FemDeterminism, OneAndTwoThreadsAgreeBitForBit)
{
	expectIdentical(runOnce(1), runOnce(2), "one thread vs two");
}
