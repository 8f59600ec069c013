// Dynamic rigid bodies touching each other and an FEM body (issue 32, item 3): their contact is
// a term of the FEM contact solve, so a stack of two boxes on a soft slab stays stacked and quiet,
// and a box pushed by a soft body into another moves both. Box-box overlap is measured here by
// sampling one box's surface against the other box's own formula, not by the solver's distances.
#include "FemContactTestUtil.h"
#include "RigidSurfaceTestUtil.h"

#include <gtest/gtest.h>
#include <cstdio>

namespace
{
/// Deepest sample of box a's surface inside box b (0: none), both btBoxShape bodies.
double boxInBox(const btRigidBody& a, const btRigidBody& b)
{
	const btVector3 eb = static_cast<const btBoxShape*>(b.getCollisionShape())->getHalfExtentsWithMargin();
	const btTransform toB = b.getCenterOfMassTransform().inverse() * a.getCenterOfMassTransform();
	double deepest = 0;
	for (const Eigen::Vector3d& s : sampleRigidSurface(*a.getCollisionShape(), 0.002))
	{
		const btVector3 p = toB * btVector3(btScalar(s.x()), btScalar(s.y()), btScalar(s.z()));
		deepest = std::max(deepest, double(std::min({eb.x() - std::abs(p.x()), eb.y() - std::abs(p.y()), eb.z() - std::abs(p.z())})));
	}
	return deepest;
}

std::unique_ptr<btRigidBody> makeBoxBody(btBoxShape& shape, double mass, const btVector3& position, double friction)
{
	btVector3 inertia;
	shape.calculateLocalInertia(btScalar(mass), inertia);
	btRigidBody::btRigidBodyConstructionInfo info(btScalar(mass), nullptr, &shape, inertia);
	info.m_startWorldTransform = btTransform(btQuaternion::getIdentity(), position);
	info.m_friction = btScalar(friction);
	return std::unique_ptr<btRigidBody>(new btRigidBody(info));
}
}  // namespace

TEST(FemContactRigidStack, TwoBoxesStackedOnASoftSlabStayStackedAndQuiet)
{
	// The slab of rigid_on_tissue.json (5e4 Pa, nodes 5 cm apart, clamped below); a 0.4 kg box
	// dropped 1 cm onto it with a 0.3 kg box 5 mm above it.
	FemTestWorld w(btVector3(0, -9.81f, 0));
	auto slab = makeBox(btVector3(0.2f, 0.05f, 0.15f), {{8, 2, 6}}, btFemMaterial(5e4f, 0.3f, 1000, 2.0f), btVector3(0, -0.05f, 0), "slab");
	fixPlane(*slab, 1, -0.1f);
	slab->setFriction(0.5f);
	w.m_world.addFemBody(slab.get());
	btBoxShape lowerShape(btVector3(0.04f, 0.03f, 0.04f)), upperShape(btVector3(0.03f, 0.025f, 0.03f));
	auto lower = makeBoxBody(lowerShape, 0.4, btVector3(0.01f, 0.04f, 0.005f), 0.6);
	auto upper = makeBoxBody(upperShape, 0.3, btVector3(0.01f, 0.04f + 0.03f + 0.025f + 0.005f, 0.005f), 0.6);
	RigidInWorld lowerInWorld(w.m_world, lower.get());
	RigidInWorld upperInWorld(w.m_world, upper.get());
	double overlap = 0, slabDepth = 0;
	const btScalar h = btScalar(1.0 / 60);
	for (int step = 0; step < 180; ++step)
	{
		w.m_world.stepSimulation(h, 1, h);
		overlap = std::max({overlap, boxInBox(*upper, *lower), boxInBox(*lower, *upper)});
		slabDepth = std::max({slabDepth, rigidDepthInFemBody(*lower, *slab, 0.002)});
	}
	const btVector3 a = lower->getCenterOfMassPosition(), b = upper->getCenterOfMassPosition();
	const double lateral = double(btVector3(b.x() - a.x(), 0, b.z() - a.z()).length());
	const double speed = std::max({double(lower->getLinearVelocity().length()), double(upper->getLinearVelocity().length())});
	double nodeSpeed = 0;
	for (int i = 0; i < slab->getNumNodes(); ++i) nodeSpeed = std::max(nodeSpeed, double(slab->getNodeVelocity(i).length()));
	std::printf("lower box at y %.4f, upper at y %.4f (gap %.2e m), upper off axis %.2e m; deepest box in box %.2e m, box in slab %.2e m; "
				"speeds: boxes %.2e, slab %.2e m/s; rigid-rigid terms %d\n",
				a.y(), b.y(), double(b.y() - a.y()) - 0.055, lateral, overlap, slabDepth, speed, nodeSpeed, w.m_world.getContactStats().m_numRigidRigid);
	EXPECT_LT(overlap, 5e-5) << "no box inside the other deeper than 1e-3 of the smaller box's 5 cm";
	EXPECT_LT(slabDepth, 5e-5);
	EXPECT_NEAR(double(b.y() - a.y()), 0.055, 2e-3) << "the upper box rests on the lower one";
	EXPECT_LT(lateral, 2e-3) << "and stays on it";
	EXPECT_LT(speed, 0.01) << "quiet after 3 s";
	EXPECT_LT(nodeSpeed, 0.01);
	EXPECT_GT(double(a.y()), 0.02) << "the lower box rests on the slab (its centre 3 cm above the top unloaded)";
}

TEST(FemContactRigidStack, ASoftBodyPushingABoxIntoAnotherMovesBoth)
{
	// A soft cube (2 kg, launched at 1 m/s, no gravity) hits a 0.5 kg box touching another
	// 0.5 kg box: momentum goes through both boxes, and they never overlap.
	FemTestWorld w(btVector3(0, 0, 0));
	auto cube = makeBox(btVector3(0.05f, 0.05f, 0.05f), {{3, 3, 3}}, btFemMaterial(1e5f, 0.3f, 2000), btVector3(-0.2f, 0, 0), "pusher");
	w.m_world.addFemBody(cube.get());
	cube->setLinearVelocity(btVector3(1, 0, 0));
	btBoxShape shape(btVector3(0.04f, 0.04f, 0.04f));
	auto first = makeBoxBody(shape, 0.5, btVector3(0, 0, 0), 0.3);
	auto second = makeBoxBody(shape, 0.5, btVector3(0.0805f, 0, 0), 0.3);
	RigidInWorld firstInWorld(w.m_world, first.get());
	RigidInWorld secondInWorld(w.m_world, second.get());
	double overlap = 0;
	const btScalar h = btScalar(1.0 / 60);
	for (int step = 0; step < 30; ++step)
	{
		w.m_world.stepSimulation(h, 1, h);
		overlap = std::max({overlap, boxInBox(*first, *second), boxInBox(*second, *first)});
	}
	const double p = double(cube->getLinearMomentum().x()) + 0.5 * double(first->getLinearVelocity().x() + second->getLinearVelocity().x());
	std::printf("after 0.5 s: boxes moved %.4f and %.4f m, at %.3f and %.3f m/s; cube at %.3f m/s; momentum %.4f of %.4f; deepest box in box %.2e m\n",
				double(first->getCenterOfMassPosition().x()), double(second->getCenterOfMassPosition().x() - 0.0805f), double(first->getLinearVelocity().x()),
				double(second->getLinearVelocity().x()), double(cube->getLinearMomentum().x()) / double(cube->getTotalMass()), p, double(cube->getTotalMass()));
	EXPECT_GT(double(second->getCenterOfMassPosition().x()) - 0.0805, 0.05) << "the far box moved";
	EXPECT_GT(double(first->getCenterOfMassPosition().x()), 0.02) << "the near box moved";
	EXPECT_LT(overlap, 8e-5);
	EXPECT_NEAR(p, double(cube->getTotalMass()), 0.02 * double(cube->getTotalMass())) << "momentum is kept through the chain";
}
