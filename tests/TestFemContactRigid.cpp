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

namespace
{
/// Height of a box body's lowest corner above the plane y = 0 (negative: sunk in).
double lowestCorner(const btRigidBody& body, const btBoxShape& shape)
{
	double lowest = 1e30;
	for (int i = 0; i < shape.getNumVertices(); ++i)
	{
		btVector3 v;
		shape.getVertex(i, v);
		lowest = std::min(lowest, double((body.getWorldTransform() * v).y()));
	}
	return lowest;
}

/// Angle (rad) between the body's up axis and the world's.
double tilt(const btRigidBody& body)
{
	const btVector3 up = body.getWorldTransform().getBasis() * btVector3(0, 1, 0);
	return std::atan2(std::sqrt(double(up.x()) * double(up.x()) + double(up.z()) * double(up.z())), double(up.y()));
}
}  // namespace

// The box moves with the contact solve (six unknowns) and its ground contact is solved there too
// (its corners against the plane, with lagged friction; Bullet's response to that pair taken
// back, btFemRigidContacts.cpp). Before, the ground was Bullet's, solved before ours: the push,
// below the box's centre of mass, tipped it in our solve, Bullet's contact answered with an
// opposite spin, and the box ended 1.8 cm deep in the plane and slid aside until the pusher
// passed it. Statically the push cannot tip it (10 N at <= 0.16 m against 19.6 N at 0.1 m).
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
	const btVector3 pusherStart = pusher->getCenterOfMass();
	double worst = 0, lowest = 1, worstTilt = 0;
	for (int step = 0; step < 90; ++step)
	{
		// Push the FEM body along +x with 10 N (a body force over its nodes).
		pusher->addAccelerationForSubstep(btVector3(10 / pusher->getTotalMass(), 0, 0));
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
		lowest = std::min(lowest, lowestCorner(box, boxShape));
		worstTilt = std::max(worstTilt, tilt(box));
	}
	const btVector3 moved = box.getWorldTransform().getOrigin() - start;
	std::printf("box at (%.3f %.3f %.3f), pusher centre (%.3f %.3f %.3f)\n", double(box.getWorldTransform().getOrigin().x()), double(box.getWorldTransform().getOrigin().y()), double(box.getWorldTransform().getOrigin().z()), double(pusher->getCenterOfMass().x()), double(pusher->getCenterOfMass().y()), double(pusher->getCenterOfMass().z()));
	std::printf("pushed box: moved %.3f m, box speed %.3f m/s, pusher speed %.3f m/s, worst penetration %.3g\n", double(moved.x()),
				double(box.getLinearVelocity().x()), double(pusher->getLinearMomentum().x() / pusher->getTotalMass()), worst);
	std::printf("pushed box: lowest corner %.3g m, worst tilt %.3g rad, sideways %.3g m\n", lowest, worstTilt, double(moved.z()));
	EXPECT_GT(moved.x(), 0.2f);
	EXPECT_GT(box.getLinearVelocity().x(), 0.2f);
	EXPECT_LT(worst, 1e-3);
	// It does not sink into the plane (1e-3 of its size), tip or turn aside.
	EXPECT_GT(lowest, -2e-4);
	EXPECT_LT(worstTilt, 0.01);
	EXPECT_LT(std::abs(moved.z()), 0.01f);
	// Energy: the kinetic energy of both is at most the work of the push (friction takes the rest).
	const double work = 10 * double(pusher->getCenterOfMass().x() - pusherStart.x());
	const double kinetic = double(pusher->getKineticEnergy()) + 0.5 * double(boxMass) * double(box.getLinearVelocity().length2()) +
						   0.5 * double(box.getAngularVelocity().dot(box.getInvInertiaTensorWorld().inverse() * box.getAngularVelocity()));
	std::printf("pushed box: kinetic %.3f J of the push's work %.3f J\n", kinetic, work);
	EXPECT_LT(kinetic, work);
	// The pusher stays behind the box, in contact (half widths 0.08 + 0.1): no passing through.
	const btScalar behind = box.getWorldTransform().getOrigin().x() - pusher->getCenterOfMass().x();
	EXPECT_GT(behind, 0.16f);
	EXPECT_LT(behind, 0.2f);
}

namespace
{
/// A dynamic box resting on a static ground (top face at y = 0) with an FEM cube resting on it:
/// the box's ground contact and the cube's contact with the box are one solve. 30 s: nothing
/// sinks (1e-3 of the box's size), everything comes to rest.
void restStackOnGround(btCollisionShape& groundShape, const btTransform& groundPose, const char* what)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btRigidBody ground(0, nullptr, &groundShape);
	ground.setWorldTransform(groundPose);
	RigidInWorld groundInWorld(w.m_world, &ground);
	btBoxShape boxShape(btVector3(0.1f, 0.1f, 0.1f));
	const btScalar boxMass = 2;
	btVector3 inertia;
	boxShape.calculateLocalInertia(boxMass, inertia);
	btRigidBody box(btRigidBody::btRigidBodyConstructionInfo(boxMass, nullptr, &boxShape, inertia));
	box.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0.1f, 0)));
	box.setActivationState(DISABLE_DEACTIVATION);  // rests by the solve, not by Bullet's sleeping
	RigidInWorld boxInWorld(w.m_world, &box);
	auto cube = makeBox(btVector3(0.08f, 0.08f, 0.08f), {{3, 3, 3}}, btFemMaterial(1e5f, 0.3f, 1000, 1.0f), btVector3(0.01f, 0.283f, 0), "on box");
	w.m_world.addFemBody(cube.get());
	const int steps = int(30 / kH + 0.5f), settled = int(5 / kH);
	// The penetration measure covers the cube's nodes inside the box; the box's corners in the
	// ground are measured here.
	double worst = 0, lowest = 1, worstTilt = 0, lateSpeed = 0, lateBoxSpeed = 0;
	for (int step = 0; step < steps; ++step)
	{
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
		lowest = std::min(lowest, lowestCorner(box, boxShape));
		worstTilt = std::max(worstTilt, tilt(box));
		if (step < settled) continue;
		const Eigen::VectorXd& v = cube->getVelocities();
		for (int n = 0; n < cube->getNumNodes(); ++n) lateSpeed = std::max(lateSpeed, v.segment<3>(3 * n).norm());
		lateBoxSpeed = std::max(lateBoxSpeed, double(box.getLinearVelocity().length()) + 0.1 * double(box.getAngularVelocity().length()));
	}
	btVector3 lo, hi;
	cube->getAabb(lo, hi);
	std::printf("stack at rest on %s: box lowest corner %.3g m, tilt %.3g rad, cube bottom %.4f, penetration %.3g, late node speed %.3g m/s, late box speed %.3g m/s\n",
				what, lowest, worstTilt, double(lo.y()), worst, lateSpeed, lateBoxSpeed);
	EXPECT_GT(lowest, -2e-4);
	EXPECT_LT(worstTilt, 0.01);
	EXPECT_LT(worst, 1e-4);
	EXPECT_LT(lateSpeed, 0.01);
	EXPECT_LT(lateBoxSpeed, 0.01);
}
}  // namespace

TEST(FemContactRigid, FemCubeRestsOnDynamicBoxOnPlane)
{
	btStaticPlaneShape plane(btVector3(0, 1, 0), 0);
	restStackOnGround(plane, btTransform::getIdentity(), "a plane");
}

TEST(FemContactRigid, FemCubeRestsOnDynamicBoxOnStaticBox)
{
	btBoxShape slab(btVector3(0.5f, 0.05f, 0.5f));
	restStackOnGround(slab, btTransform(btQuaternion::getIdentity(), btVector3(0.05f, -0.05f, 0)), "a static box");
}

// A dynamic box dropped onto the plane beside an FEM cube (so that it is in the contact solve when
// it lands): it lands on its corners without sinking in and comes to rest, from 0.3 m, tilted.
TEST(FemContactRigid, DynamicBoxDroppedBesideFemCubeLandsOnThePlane)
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
	box.setWorldTransform(btTransform(btQuaternion(btVector3(1, 0, 1).normalized(), 0.3f), btVector3(0.2f, 0.45f, 0)));
	box.setActivationState(DISABLE_DEACTIVATION);
	RigidInWorld boxInWorld(w.m_world, &box);
	auto cube = makeBox(btVector3(0.08f, 0.08f, 0.08f), {{3, 3, 3}}, btFemMaterial(1e5f, 0.3f, 1000, 1.0f), btVector3(0, 0.081f, 0), "beside");
	w.m_world.addFemBody(cube.get());
	double worst = 0, lowest = 1, lateBoxSpeed = 0;
	const int steps = int(4 / kH);
	for (int step = 0; step < steps; ++step)
	{
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
		lowest = std::min(lowest, lowestCorner(box, boxShape));
		if (step > steps - int(1 / kH)) lateBoxSpeed = std::max(lateBoxSpeed, double(box.getLinearVelocity().length()) + 0.1 * double(box.getAngularVelocity().length()));
	}
	std::printf("dropped box: lowest corner %.3g m, penetration %.3g, late box speed %.3g m/s, rests at (%.3f %.3f %.3f), tilt %.3g\n", lowest, worst, lateBoxSpeed,
				double(box.getWorldTransform().getOrigin().x()), double(box.getWorldTransform().getOrigin().y()), double(box.getWorldTransform().getOrigin().z()), tilt(box));
	EXPECT_GT(lowest, -2e-4);
	EXPECT_LT(worst, 1e-4);
	EXPECT_LT(lateBoxSpeed, 0.01);
	// The box is in the contact solve (paired with the cube; the cube with the plane), so its ground
	// contact was the solve's.
	EXPECT_EQ(w.m_world.getContactStats().m_numBodyPairs, 2);
}

// A rigid ball on the plane pushed through its centre by an FEM cube: its ground contact is a
// round corner of the solve (the centre, less the radius), with friction at the contact point,
// so it rolls (v = w r, the no-slip solution when 2/7 of the push is within mu m g) and does not
// sink in.
TEST(FemContactRigid, DynamicBallPushedByFemBodyRolls)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	btStaticPlaneShape planeShape(btVector3(0, 1, 0), 0);
	btRigidBody plane(0, nullptr, &planeShape);
	RigidInWorld planeInWorld(w.m_world, &plane);
	const btScalar radius = 0.08f, ballMass = 2;
	btSphereShape ballShape(radius);
	btVector3 inertia;
	ballShape.calculateLocalInertia(ballMass, inertia);
	btRigidBody ball(btRigidBody::btRigidBodyConstructionInfo(ballMass, nullptr, &ballShape, inertia));
	ball.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0.2f, radius, 0)));
	ball.setActivationState(DISABLE_DEACTIVATION);
	ball.setFriction(1.0f);
	RigidInWorld ballInWorld(w.m_world, &ball);
	auto pusher = makeBox(btVector3(0.08f, 0.08f, 0.08f), {{3, 3, 3}}, btFemMaterial(2e5f, 0.3f, 1000, 1.0f), btVector3(0, 0.081f, 0), "pusher");
	pusher->setFriction(0.1f);
	w.m_world.addFemBody(pusher.get());
	double lowest = 1, worst = 0;
	for (int step = 0; step < 60; ++step)
	{
		pusher->addAccelerationForSubstep(btVector3(10 / pusher->getTotalMass(), 0, 0));
		w.step(1, kH);
		worst = std::max(worst, penetration(w.m_world));
		lowest = std::min(lowest, double(ball.getCenterOfMassPosition().y() - radius));
	}
	const double v = ball.getLinearVelocity().x(), spin = -ball.getAngularVelocity().z() * radius;
	std::printf("pushed ball: at x %.3f, speed %.3f m/s, w r %.3f m/s, lowest %.3g m, penetration %.3g, pairs %d\n", double(ball.getCenterOfMassPosition().x()), v, spin, lowest, worst,
				w.m_world.getContactStats().m_numBodyPairs);
	EXPECT_GT(v, 0.2);
	EXPECT_NEAR(spin, v, 0.05 * v);
	EXPECT_GT(lowest, -1.6e-4);
	EXPECT_LT(worst, 1e-3);
}

TEST(FemContactRigid, DynamicBoxStartingAHairInsideAnFemSlabSinksNoFurther)
{
	// A dynamic box whose bottom face starts 1e-6 m below the top nodes of a clamped FEM slab
	// (the round-off an earlier substep's motion bound can leave; stress seed 753). The motion
	// limit has no room to advance in for those nodes; it must still not let Bullet's gravity
	// step carry the box deeper (before: unguarded, 1.1 mm in one substep in seed 753).
	FemTestWorld w(btVector3(0, -9.81f, 0));
	auto slab = makeBox(btVector3(0.2f, 0.05f, 0.2f), {{4, 2, 4}}, btFemMaterial(1e6f, 0.3f, 1000, 1.0f), btVector3(0, -0.05f, 0), "slab");
	slab->fixNodesInAabb(btVector3(-1, -0.1001f, -1), btVector3(1, -0.0999f, 1));
	w.m_world.addFemBody(slab.get());
	btBoxShape boxShape(btVector3(0.05f, 0.05f, 0.05f));
	const btScalar boxMass = 5;
	btVector3 inertia;
	boxShape.calculateLocalInertia(boxMass, inertia);
	btRigidBody box(btRigidBody::btRigidBodyConstructionInfo(boxMass, nullptr, &boxShape, inertia));
	const double start = 1e-6;
	box.setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, btScalar(0.05 - start), 0)));
	box.setActivationState(DISABLE_DEACTIVATION);
	RigidInWorld boxInWorld(w.m_world, &box);
	// Measured here: the slab's nodes inside the box (this test's seed-753 case) and, with the
	// penetration measure's samples of the box's surface, the box inside the slab. Session 19:
	// nodes 1.0e-5 m, but the box's corners, held by an unsigned distance on the wrong side of
	// the faces, let its bottom sink 2.3 mm between the nodes. Session 20 (corners that start
	// inside get a signed distance, btFemContactPrimitive::m_signed): 6e-5 m either way, the
	// slab's own compression under the box's 49 N apart. The limit is the issue's: 1e-3 of the box.
	double worst = 0, surface = 0;
	const btVector3 half = boxShape.getHalfExtentsWithMargin();
	for (int step = 0; step < 60; ++step)
	{
		w.step(1, kH);
		const btTransform inv = box.getWorldTransform().inverse();
		for (int i = 0; i < slab->getNumNodes(); ++i)
		{
			const btVector3 p = inv * slab->getNodePosition(i);
			worst = std::max(worst, double(std::min({half.x() - std::abs(p.x()), half.y() - std::abs(p.y()), half.z() - std::abs(p.z())})));
		}
		surface = std::max(surface, penetration(w.m_world));
	}
	std::printf("box started %.1g m inside the slab: deepest node %.3g m, deepest of either kind %.3g m, box bottom %.6f m\n", start, worst, surface,
				double(box.getCenterOfMassPosition().y()) - 0.05);
	EXPECT_LT(worst, 1e-4);
	EXPECT_LT(surface, 1e-4);
}
