// Misuse of the world and body API (issue 8): each is a btFemError whose message says what and
// where. Complements FemWorld.MisuseIsReported (adding twice, two worlds, a stranger, null).
#include "btFemBodyAccess.h"
#include "FemTestUtil.h"

#include <gtest/gtest.h>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

namespace
{
/// Expects fn to throw btFemError whose message contains every one of `parts`.
void expectError(const std::function<void()>& fn, std::initializer_list<const char*> parts)
{
	try
	{
		fn();
		ADD_FAILURE() << "no btFemError (expected one mentioning " << *parts.begin() << ")";
	}
	catch (const btFemError& e)
	{
		for (const char* part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << "'" << part << "' not in: " << e.what();
	}
}

const btScalar kNaN = std::numeric_limits<btScalar>::quiet_NaN();
const btScalar kInf = std::numeric_limits<btScalar>::infinity();
}  // namespace

TEST(FemMisuse, StepSimulationRejectsBadTimeSteps)
{
	FemTestWorld world(btVector3(0, -9.81f, 0));
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	world.m_world.addFemBody(&body);
	const Eigen::VectorXd x0 = body.getPositions();
	for (btScalar h : {kNaN, kInf, -kInf, btScalar(0), btScalar(-1.0 / 60)})
	{
		expectError([&] { world.m_world.stepSimulation(h, 1, btScalar(1.0 / 60)); }, {"stepSimulation", "timeStep"});
		expectError([&] { world.m_world.stepSimulation(btScalar(1.0 / 60), 1, h); }, {"stepSimulation", "fixedTimeStep"});
	}
	EXPECT_EQ(world.m_world.getNumSubsteps(), 0);
	EXPECT_TRUE(body.getPositions() == x0);  // nothing moved
	EXPECT_EQ(world.m_world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60)), 1);  // still usable
}

TEST(FemMisuse, NonFiniteGravityIsRejectedBeforeAnythingMoves)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	world.m_world.addFemBody(&body);
	world.m_world.setGravity(btVector3(0, kNaN, 0));
	expectError([&] { world.m_world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60)); }, {"gravity"});
	EXPECT_TRUE(body.getPositions().allFinite());
}

TEST(FemMisuse, BodyStepDynamicsRejectsBadSteps)
{
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	for (double h : {0.0, -1.0, double(kNaN), double(kInf)}) expectError([&] { body.stepDynamics(h, btVector3(0, 0, 0)); }, {"time step"});
}

TEST(FemMisuse, RemovingTwiceOrAfterRemoveCollisionObject)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	body.setName("twice");
	world.m_world.addFemBody(&body);
	world.m_world.removeFemBody(&body);
	expectError([&] { world.m_world.removeFemBody(&body); }, {"removeFemBody", "'twice'", "not in this world"});
	expectError([&] { world.m_world.removeFemBody(nullptr); }, {"removeFemBody"});
	world.m_world.addFemBody(&body);
	world.m_world.removeCollisionObject(&body);
	expectError([&] { world.m_world.removeFemBody(&body); }, {"not in this world"});
}

// Issue 13, defect 12: Bullet's generic addCollisionObject would put the body in the broadphase
// but never step it; the world refuses and names the call to make instead.
TEST(FemMisuse, AddCollisionObjectOfAnFemBodySaysToCallAddFemBody)
{
	FemTestWorld world(btVector3(0, -10, 0));
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	body.setName("generic");
	btCollisionObject* object = &body;
	expectError([&] { world.m_world.addCollisionObject(object); }, {"addCollisionObject", "'generic'", "addFemBody"});
	EXPECT_EQ(world.m_world.getNumFemBodies(), 0);
	EXPECT_EQ(world.m_world.getNumCollisionObjects(), 0);
	EXPECT_NO_THROW(world.m_world.addFemBody(&body));  // the refused call left nothing behind
	world.m_world.removeFemBody(&body);
}

TEST(FemMisuse, EveryNodeAccessorChecksTheIndex)
{
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	body.setName("probe");
	const int n = body.getNumNodes();
	const btVector3 v(0, 0, 0);
	const std::pair<const char*, std::function<void(int)>> accessors[] = {
		{"getNodeRestPosition", [&](int i) { body.getNodeRestPosition(i); }},
		{"getNodeMass", [&](int i) { body.getNodeMass(i); }},
		{"getNodePosition", [&](int i) { body.getNodePosition(i); }},
		{"getNodeVelocity", [&](int i) { body.getNodeVelocity(i); }},
		{"setNodePosition", [&](int i) { body.setNodePosition(i, v); }},
		{"setNodeVelocity", [&](int i) { body.setNodeVelocity(i, v); }},
		{"fixNode", [&](int i) { body.fixNode(i); }},
		{"unfixNode", [&](int i) { body.unfixNode(i); }},
		{"isNodeFixed", [&](int i) { body.isNodeFixed(i); }},
		{"addNodeForce", [&](int i) { body.addNodeForce(i, v); }},
		{"addNodeForceForSubstep", [&](int i) { body.addNodeForceForSubstep(i, v); }},
	};
	for (const auto& accessor : accessors)
		for (int bad : {-1, n, n + 1000, std::numeric_limits<int>::min()})
			expectError([&] { accessor.second(bad); }, {accessor.first, "'probe'", ("node index " + std::to_string(bad)).c_str()});
}

TEST(FemMisuse, NonFiniteInputsNameTheBodyAndNode)
{
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	body.setName("probe");
	const btVector3 bad(0, kNaN, 0), infinite(kInf, 0, 0);
	expectError([&] { body.addNodeForce(3, bad); }, {"'probe'", "addNodeForce", "node 3", "not finite"});
	expectError([&] { body.addNodeForceForSubstep(2, infinite); }, {"'probe'", "node 2", "not finite"});
	expectError([&] { body.addAccelerationForSubstep(bad); }, {"'probe'", "acceleration"});
	expectError([&] { body.setNodePosition(1, bad); }, {"'probe'", "node 1"});
	expectError([&] { body.setNodeVelocity(1, infinite); }, {"'probe'", "node 1"});
	expectError([&] { body.setLinearVelocity(bad); }, {"'probe'", "velocity"});
	expectError([&] { body.transform(btTransform(btQuaternion::getIdentity(), bad)); }, {"transform"});
	Eigen::VectorXd x = body.getPositions();
	x[4] = std::nan("");
	expectError([&] { body.setPositions(x); }, {"setPositions", "finite"});
	expectError([&] { body.setVelocities(Eigen::VectorXd::Zero(5)); }, {"setVelocities"});
	EXPECT_TRUE(body.getPositions().allFinite());
	EXPECT_EQ(btFemBodyAccess::findNonFiniteForceNode(body), -1);  // nothing of the rejected calls stuck
}

TEST(FemMisuse, ReinstatingABodyThatIsNotIsolated)
{
	FemTestWorld world;
	btFemBody body(btFemTetMesh::box(btVector3(0.1f, 0.1f, 0.1f), 1), btFemMaterial());
	body.setName("fine");
	world.m_world.addFemBody(&body);
	expectError([&] { world.m_world.reinstateFemBody(&body); }, {"reinstateFemBody", "'fine'", "not isolated"});
	expectError([&] { btFemBodyAccess::restoreSavedState(body); }, {"restoreSavedState", "no saved state"});
}
