// Contact: FEM bodies against Bullet rigid bodies (static box, static plane, dynamic box).
#include "FemContactTestUtil.h"

#include <algorithm>
#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);
}  // namespace

TEST(FemContactRigid, FemCubeRestsOnStaticBoxAndOnStaticPlane)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btStaticPlaneShape planeShape(btVector3(0, 1, 0), 0);
	btRigidBody plane(0, nullptr, &planeShape);
	RigidInWorld planeInWorld(w.m_world, &plane);
	btBoxShape boxShape(btVector3(0.2f, 0.1f, 0.2f));
	btRigidBody box(0, nullptr, &boxShape);
	box.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(-0.5f, 0.1f, 0)));
	RigidInWorld boxInWorld(w.m_world, &box);
	auto onBox = makeBox(btVector3(0.08f, 0.08f, 0.08f), {{3, 3, 3}}, btFemMaterial(1e5f, 0.3f, 1000, 1.0f), btVector3(-0.5f, 0.35f, 0), "on box");
	auto onPlane = makeBall(0.08f, 4, btFemMaterial(1e5f, 0.3f, 1000, 1.0f), btVector3(0.5f, 0.2f, 0), "on plane");
	w.m_world.addFemBody(onBox.get());
	w.m_world.addFemBody(onPlane.get());
	double worst = 0, keLate = 0;
	for (int step = 0; step < 180; ++step)
	{
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
		if (step >= 150) keLate = std::max(keLate, double(onBox->getKineticEnergy() + onPlane->getKineticEnergy()));
	}
	btVector3 lo, hi, plo, phi;
	onBox->getAabb(lo, hi);
	onPlane->getAabb(plo, phi);
	std::printf("rigid supports: worst penetration %.3g m, late KE %.3g J, cube bottom %.4f (box top 0.2), ball bottom %.4f\n", worst, keLate,
				double(lo.y()), double(plo.y()));
	EXPECT_LT(worst, 1e-4);
	EXPECT_LT(keLate, 1e-5);
	EXPECT_NEAR(lo.y(), 0.2f, 2e-3f);
	EXPECT_NEAR(plo.y(), 0.0f, 2e-3f);
}

// DISABLED (issue 12, open). The box now moves with the contact solve (six unknowns) and is
// pushed 0.55 m with penetration 0, but its ground contact is Bullet's, solved in Bullet's step
// before ours: the push, below the box's centre of mass, tips it in our solve, Bullet's contact
// answers with an opposite spin, and the box ends 1.8 cm deep in the plane and slides aside, so
// the pusher passes it. Barriers on the box's corners against the ground inside our solve
// (tried) hold the corners but not the velocity Bullet integrates. The assertions stay for the
// fix: rigid-rigid contacts of a body in the solve must be solved with it.
TEST(FemContactRigid, DynamicRigidBoxPushedByFemBodyMoves)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btStaticPlaneShape planeShape(btVector3(0, 1, 0), 0);
	btRigidBody plane(0, nullptr, &planeShape);
	RigidInWorld planeInWorld(w.m_world, &plane);
	btBoxShape boxShape(btVector3(0.1f, 0.1f, 0.1f));
	const btScalar boxMass = 2;
	btVector3 inertia;
	boxShape.calculateLocalInertia(boxMass, inertia);
	btRigidBody box(btRigidBody::btRigidBodyConstructionInfo(boxMass, nullptr, &boxShape, inertia));
	box.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0.3f, 0.1f, 0)));
	RigidInWorld boxInWorld(w.m_world, &box);
	auto pusher = makeBox(btVector3(0.08f, 0.08f, 0.08f), {{3, 3, 3}}, btFemMaterial(2e5f, 0.3f, 1000, 1.0f), btVector3(0, 0.081f, 0), "pusher");
	pusher->setFriction(0.1f);
	w.m_world.addFemBody(pusher.get());
	const btVector3 start = box.getWorldTransform().getOrigin();
	double worst = 0;
	for (int step = 0; step < 90; ++step)
	{
		// Push the FEM body along +x with 10 N (a body force over its nodes).
		pusher->addAccelerationForSubstep(btVector3(10 / pusher->getTotalMass(), 0, 0));
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
	}
	const btVector3 moved = box.getWorldTransform().getOrigin() - start;
	std::printf("box at (%.3f %.3f %.3f), pusher centre (%.3f %.3f %.3f)\n", double(box.getWorldTransform().getOrigin().x()), double(box.getWorldTransform().getOrigin().y()), double(box.getWorldTransform().getOrigin().z()), double(pusher->getCenterOfMass().x()), double(pusher->getCenterOfMass().y()), double(pusher->getCenterOfMass().z()));
	std::printf("pushed box: moved %.3f m, box speed %.3f m/s, pusher speed %.3f m/s, worst penetration %.3g\n", double(moved.x()),
				double(box.getLinearVelocity().x()), double(pusher->getLinearMomentum().x() / pusher->getTotalMass()), worst);
	EXPECT_GT(moved.x(), 0.2f);
	EXPECT_GT(box.getLinearVelocity().x(), 0.2f);
	EXPECT_LT(worst, 1e-3);
	// The pusher stays behind the box, in contact (half widths 0.08 + 0.1): no passing through.
	const btScalar behind = box.getWorldTransform().getOrigin().x() - pusher->getCenterOfMass().x();
	EXPECT_GT(behind, 0.16f);
	EXPECT_LT(behind, 0.2f);
}
