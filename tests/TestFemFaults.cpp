// Faults (issue 8): a body whose state explodes is detected in the substep it happens, reported
// with its name, node and substep, restored to its last finite state, and then either stops the
// world (btFemFaultPolicy::Throw, the default) or is isolated (Isolate) while the rest steps on.
// A CG solve that hits its cap is counted and stays finite.
#include "btFemBodyAccess.h"
#include "FemContactTestUtil.h"

#include <gtest/gtest.h>
#include <string>

namespace
{
const btScalar kH = btScalar(1.0 / 60);
/// Near float's largest value: the solve gives a finite state, but far beyond BT_LARGE_FLOAT.
const btVector3 kHugeForce(btScalar(3e38), 0, 0);

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }
}  // namespace

TEST(FemFaults, ExplodingBodyStopsTheWorldCleanlyByDefault)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	auto bomb = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{2, 2, 2}}, btFemMaterial(), btVector3(0, 0, 0), "bomb");
	auto bystander = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{2, 2, 2}}, btFemMaterial(), btVector3(5, 0, 0), "bystander");
	world.m_world.addFemBody(bomb.get());
	world.m_world.addFemBody(bystander.get());
	EXPECT_EQ(world.m_world.getFaultPolicy(), btFemFaultPolicy::Throw);
	world.step(3, kH);
	const Eigen::VectorXd before = bomb->getPositions();
	bomb->addNodeForce(5, kHugeForce);
	try
	{
		world.step(1, kH);
		FAIL() << "no btFemError";
	}
	catch (const btFemError& e)
	{
		EXPECT_TRUE(contains(e.what(), "'bomb'")) << e.what();
		EXPECT_TRUE(contains(e.what(), "substep 3")) << e.what();
		EXPECT_TRUE(contains(e.what(), "after the FEM solve")) << e.what();
	}
	ASSERT_EQ(world.m_world.getFaults().size(), 1u);
	const btFemFault& fault = world.m_world.getFaults()[0];
	EXPECT_EQ(fault.m_body, bomb.get());
	EXPECT_EQ(fault.m_bodyName, "bomb");
	EXPECT_EQ(fault.m_substep, 3);
	EXPECT_GE(fault.m_node, 0);
	EXPECT_LT(fault.m_node, bomb->getNumNodes());
	EXPECT_TRUE(contains(fault.message(), "node " + std::to_string(fault.m_node)));
	// Nothing non-finite is left: the bomb is back at its state before the failed substep.
	EXPECT_TRUE(bomb->getPositions() == before);
	EXPECT_EQ(btFemBodyAccess::findNonFiniteStateNode(*bomb), -1);
	EXPECT_EQ(btFemBodyAccess::findNonFiniteStateNode(*bystander), -1);
	EXPECT_FALSE(world.m_world.isFemBodyIsolated(bomb.get()));
}

TEST(FemFaults, IsolatePolicyKeepsTheRestOfTheWorldRunning)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	world.m_world.setFaultPolicy(btFemFaultPolicy::Isolate);
	// The bystander rests on the bomb: a NaN could only reach it through contact.
	auto bomb = makeBox(btVector3(0.2f, 0.05f, 0.2f), {{3, 1, 3}}, btFemMaterial(1e6f, 0.3f, 1000), btVector3(0, 0, 0), "bomb");
	fixPlane(*bomb, 1, -0.05f);
	auto bystander = makeBox(btVector3(0.05f, 0.05f, 0.05f), {{1, 1, 1}}, btFemMaterial(1e6f, 0.3f, 1000), btVector3(0, 0.101f, 0), "bystander");
	world.m_world.addFemBody(bomb.get());
	world.m_world.addFemBody(bystander.get());
	world.step(5, kH);
	const Eigen::VectorXd frozen = bomb->getPositions();
	bomb->addNodeForce(nearestRestNode(*bomb, btVector3(0, 0.05f, 0)), kHugeForce);
	EXPECT_NO_THROW(world.step(1, kH));
	ASSERT_EQ(world.m_world.getFaults().size(), 1u);
	EXPECT_TRUE(world.m_world.isFemBodyIsolated(bomb.get()));
	EXPECT_FALSE(world.m_world.isFemBodyIsolated(bystander.get()));
	const double y0 = bystander->getCenterOfMass().y();
	world.step(30, kH);
	// The isolated bomb is neither stepped nor in contact: the bystander falls through it.
	EXPECT_TRUE(bomb->getPositions() == frozen);
	EXPECT_LT(bystander->getCenterOfMass().y(), y0 - 0.1);
	EXPECT_EQ(btFemBodyAccess::findNonFiniteStateNode(*bystander), -1);
	EXPECT_EQ(world.m_world.getFaults().size(), 1u);
	// Forces were cleared at the end of the faulting step, so the bomb can be put back.
	world.m_world.reinstateFemBody(bomb.get());
	world.step(5, kH);
	EXPECT_FALSE(world.m_world.isFemBodyIsolated(bomb.get()));
	EXPECT_EQ(btFemBodyAccess::findNonFiniteStateNode(*bomb), -1);
	EXPECT_EQ(world.m_world.getFaults().size(), 1u);
}

TEST(FemFaults, ExplosionInTheContactStageIsCaughtAfterContact)
{
	FemTestWorld world;
	world.m_world.setFaultPolicy(btFemFaultPolicy::Isolate);
	auto body = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{1, 1, 1}}, btFemMaterial(), btVector3(0, 0, 0), "kicked");
	world.m_world.addFemBody(body.get());
	int calls = 0;
	// A user stage that launches a node far past BT_LARGE_FLOAT in its third substep.
	world.m_world.setFemContactStage([&](btFemDynamicsWorld&, btScalar) {
		if (++calls == 3) body->setNodePosition(2, btVector3(btScalar(1e30), 0, 0));
	});
	world.step(4, kH);
	ASSERT_EQ(world.m_world.getFaults().size(), 1u);
	EXPECT_EQ(world.m_world.getFaults()[0].m_node, 2);
	EXPECT_EQ(world.m_world.getFaults()[0].m_substep, 2);
	EXPECT_TRUE(contains(world.m_world.getFaults()[0].m_what, "after contact"));
	EXPECT_EQ(btFemBodyAccess::findNonFiniteStateNode(*body), -1);
	EXPECT_LT(body->getPositions().cwiseAbs().maxCoeff(), 1.0);
}

TEST(FemFaults, CgHittingItsCapIsCountedAndStaysFinite)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	auto beam = makeBox(btVector3(0.5f, 0.05f, 0.05f), {{10, 1, 1}}, btFemMaterial(1e8f, 0.45f, 1000), btVector3(0, 0, 0), "beam");
	fixPlane(*beam, 0, -0.5f);
	beam->getSolverSettings().m_maxCgIterations = 2;
	beam->getSolverSettings().m_coarseAggregateSize = 0;  // block Jacobi alone: 2 iterations cannot converge
	beam->getSolverSettings().m_directFallbackMaxNodes = 0; // and no exact solve behind the cap
	world.m_world.addFemBody(beam.get());
	long capped = 0;
	for (int i = 0; i < 10; ++i)
	{
		world.step(1, btScalar(1.0 / 30));
		capped += beam->getLastStepStats().m_cgConverged ? 0 : 1;
		EXPECT_LE(beam->getLastStepStats().m_cgIterations, 2);
	}
	EXPECT_GE(capped, 5);
	EXPECT_EQ(world.m_world.getNumCgNotConverged(), capped);
	EXPECT_EQ(btFemBodyAccess::findNonFiniteStateNode(*beam), -1);
	EXPECT_TRUE(world.m_world.getFaults().empty());
}

namespace
{
/// Tip height of the clamped beam above after 10 steps of 1/30 s, with the given CG cap and fallback.
double beamTipAfterTenSteps(int maxCgIterations, int directFallbackMaxNodes, int* fallbacks)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	auto beam = makeBox(btVector3(0.5f, 0.05f, 0.05f), {{10, 1, 1}}, btFemMaterial(1e8f, 0.45f, 1000), btVector3(0, 0, 0), "beam");
	fixPlane(*beam, 0, -0.5f);
	beam->getSolverSettings().m_maxCgIterations = maxCgIterations;
	beam->getSolverSettings().m_cgTolerance = 1e-10;
	beam->getSolverSettings().m_coarseAggregateSize = 0;
	beam->getSolverSettings().m_directFallbackMaxNodes = directFallbackMaxNodes;
	world.m_world.addFemBody(beam.get());
	*fallbacks = 0;
	for (int i = 0; i < 10; ++i)
	{
		world.step(1, btScalar(1.0 / 30));
		*fallbacks += beam->getLastStepStats().m_directFallback;
		EXPECT_TRUE(beam->getLastStepStats().m_cgConverged) << "step " << i;
	}
	EXPECT_EQ(world.m_world.getNumCgNotConverged(), 0);
	return double(beam->getNodePosition(nearestRestNode(*beam, btVector3(0.5f, 0.05f, 0.05f))).y());
}
}  // namespace

// A step whose CG hits its cap is solved exactly by the direct fallback: the same motion as CG
// run to a tight tolerance, not the cap's half-converged one.
TEST(FemSolver, CgCapFallsBackToAnExactDirectSolve)
{
	int fallbacks = 0, none = 0;
	const double direct = beamTipAfterTenSteps(2, 5000, &fallbacks);
	const double converged = beamTipAfterTenSteps(100000, 0, &none);
	EXPECT_EQ(fallbacks, 10);
	EXPECT_EQ(none, 0);
	EXPECT_NEAR(direct, converged, 1e-7);
	EXPECT_LT(direct, 0.05 - 1e-4);  // it did sag under gravity
}

