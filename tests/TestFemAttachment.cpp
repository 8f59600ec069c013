// Attachments of FEM nodes to rigid bodies (issue 32, item 4): the nodes move with the rigid body
// and the rigid body feels the FEM body, two-way, with the rigid body's Bullet joints solved in
// the same implicit solve. Checked against theory: a hinged compound pendulum's period
// (2 pi sqrt(I / (m g d)) over both bodies) at mass ratios 1000:1, 1:1 and 1:1000, and a soft
// block hanging from a hinged rigid body against btFemBody::solveStatic with the same nodes fixed.
#include "FemContactTestUtil.h"

#include "BulletFEM/btFemError.h"

#include <BulletDynamics/ConstraintSolver/btHingeConstraint.h>
#include <gtest/gtest.h>
#include <cmath>
#include <cstdio>

namespace
{
const double kPi = 3.14159265358979323846;

/// Largest distance of an attached node from its point on the rigid body.
double attachmentOffset(const btFemBody& body)
{
	double worst = 0;
	for (const btFemAttachment& a : body.getAttachments())
		worst = std::max(worst, double((a.m_rigidBody->getCenterOfMassTransform() * a.m_localPoint - body.getNodePosition(a.m_node)).length()));
	return worst;
}

/// A rigid box whose mass is given, at pose T.
std::unique_ptr<btRigidBody> makeRigidBox(btBoxShape& shape, double mass, const btTransform& T)
{
	btVector3 inertia(0, 0, 0);
	shape.calculateLocalInertia(btScalar(mass), inertia);
	std::unique_ptr<btRigidBody> rb(new btRigidBody(btRigidBody::btRigidBodyConstructionInfo(btScalar(mass), nullptr, &shape, inertia)));
	rb->setWorldTransform(T);
	rb->setInterpolationWorldTransform(T);
	rb->setActivationState(DISABLE_DEACTIVATION);
	return rb;
}

struct PendulumResult
{
	double m_period = 0;          ///< measured: mean of the first two full periods (s)
	double m_expected = 0;        ///< 2 pi sqrt(I / (g sum m_i d_i)) about the pivot (s)
	double m_pivotError = 0;      ///< largest distance of the rod's hinge point from the pivot (m)
	double m_offset = 0;          ///< largest attachment offset (m)
	double m_amplitudeRatio = 0;  ///< second swing's amplitude over the first's
};

/// A soft ball (r 5 cm, E 1e6 Pa, 1000 kg/m^3: 0.5 kg) attached to the lower end of a thin rigid
/// rod (0.5 m) hinged at its upper end to the world, released at 10 degrees. `rodMass` sets the
/// ratio.
PendulumResult swingPendulum(double rodMass)
{
	FemTestWorld w(btVector3(0, -9.81f, 0));
	const btVector3 pivot(0, 1, 0);
	const double angle = 10 * kPi / 180;
	const btQuaternion tilt(btVector3(0, 0, 1), btScalar(angle));
	auto place = [&](const btVector3& p) { return pivot + quatRotate(tilt, p - pivot); };
	btBoxShape rodShape(btVector3(0.01f, 0.25f, 0.01f));
	auto rod = makeRigidBox(rodShape, rodMass, btTransform(tilt, place(btVector3(0, 0.75f, 0))));
	RigidInWorld rodInWorld(w.m_world, rod.get());
	btHingeConstraint hinge(*rod, btVector3(0, 0.25f, 0), btVector3(0, 0, 1));
	w.m_world.addConstraint(&hinge, true);
	const btScalar r = 0.05f;
	auto ball = makeBall(r, 5, btFemMaterial(1e6f, 0.3f, 1000), btVector3(0, 0, 0), "ball");
	ball->transform(btTransform(tilt, place(btVector3(0, 0.5f - r, 0))));
	w.m_world.addFemBody(ball.get());
	// The ball's cap inside the rod's lower end.
	const btTransform rodFrame = rod->getCenterOfMassTransform();
	int attached = 0;
	for (int i = 0; i < ball->getNumNodes(); ++i)
	{
		const btVector3 local = rodFrame.inverse() * ball->getNodePosition(i);
		if (local.y() > -0.25f - 0.5f * r && std::abs(local.x()) < 0.6f * r && std::abs(local.z()) < 0.6f * r)
		{
			ball->attachNodeToRigidBody(i, rod.get());
			++attached;
		}
	}
	EXPECT_GE(attached, 3);

	// Theory: compound pendulum about the pivot.
	const double m = double(ball->getTotalMass());
	btVector3 rodInertia;
	rodShape.calculateLocalInertia(btScalar(rodMass), rodInertia);
	const double dRod = 0.25, dBall = 0.5 + double(r);
	const double I = double(rodInertia.z()) + rodMass * dRod * dRod + m * (dBall * dBall + 0.4 * double(r * r));
	PendulumResult out;
	out.m_expected = 2 * kPi * std::sqrt(I / (9.81 * (rodMass * dRod + m * dBall)));

	const btScalar h = btScalar(1.0 / 120);
	std::vector<double> crossings;  // times the ball's centre crosses x = 0 (either way)
	double lastX = double(ball->getCenterOfMass().x()), amplitude[2] = {0, 0};
	for (int step = 0; step < int(2.6 * out.m_expected / double(h)); ++step)
	{
		w.m_world.stepSimulation(h, 1, h);
		const double x = double(ball->getCenterOfMass().x());
		const double t = double(step + 1) * double(h);
		if ((x > 0) != (lastX > 0)) crossings.push_back(t - double(h) * x / (x - lastX));
		const size_t swing = crossings.size() / 2;
		if (swing < 2) amplitude[swing] = std::max(amplitude[swing], std::abs(x));
		lastX = x;
		out.m_pivotError = std::max(out.m_pivotError, double((rod->getCenterOfMassTransform() * btVector3(0, 0.25f, 0) - pivot).length()));
		out.m_offset = std::max(out.m_offset, attachmentOffset(*ball));
	}
	EXPECT_GE(crossings.size(), 5u);
	if (crossings.size() >= 5) out.m_period = (crossings[4] - crossings[0]) / 2;
	out.m_amplitudeRatio = amplitude[0] > 0 ? amplitude[1] / amplitude[0] : 0;
	w.m_world.removeConstraint(&hinge);
	return out;
}
}  // namespace

TEST(FemAttachment, AHingedSoftPendulumSwingsWithTheCompoundPendulumPeriodAtEveryMassRatio)
{
	// Soft over rigid 1000:1, 1:1, 1:1000. A light rod carrying a heavy soft ball is the case a
	// split (rigid first, then FEM) scheme cannot hold: the hinge sees only the rod's mass.
	for (double rodMass : {0.52e-3, 0.52, 520.0})
	{
		const PendulumResult r = swingPendulum(rodMass);
		std::printf("rod %.4g kg: period %.4f s (compound pendulum %.4f), pivot error %.2e m, attachment offset %.2e m, amplitude kept %.3f\n", rodMass,
					r.m_period, r.m_expected, r.m_pivotError, r.m_offset, r.m_amplitudeRatio);
		EXPECT_NEAR(r.m_period, r.m_expected, 0.02 * r.m_expected) << "rod mass " << rodMass;
		EXPECT_LT(r.m_pivotError, 1e-4) << "the hinge holds within 1e-3 of the ball's size, rod mass " << rodMass;
		EXPECT_LT(r.m_offset, 1e-4) << "the attached nodes stay on the rod, rod mass " << rodMass;
		EXPECT_GT(r.m_amplitudeRatio, 0.7) << "it swings on (no spurious damping), rod mass " << rodMass;
		EXPECT_LT(r.m_amplitudeRatio, 1.0) << "and gains no energy, rod mass " << rodMass;
	}
}

TEST(FemAttachment, ASoftBlockHangingFromAHingedRigidBodySettlesIntoTheStaticSolution)
{
	// A 20 cm block (E 1e5 Pa, 8 kg) attached by its top face to a rigid plate hinged to the world
	// at the plate's centre hangs straight down: at rest its shape is the static solution of the
	// block with its top face fixed (solveStatic, another code path), its sag rho g L^2 / (2E) ~ 2 mm.
	for (double plateMass : {8e-3, 8e3})
	{
		FemTestWorld w(btVector3(0, -9.81f, 0));
		btBoxShape plateShape(btVector3(0.12f, 0.02f, 0.12f));
		auto plate = makeRigidBox(plateShape, plateMass, btTransform(btQuaternion::getIdentity(), btVector3(0, 0.52f, 0)));
		RigidInWorld plateInWorld(w.m_world, plate.get());
		btHingeConstraint hinge(*plate, btVector3(0, 0, 0), btVector3(0, 0, 1));
		w.m_world.addConstraint(&hinge, true);
		const btFemMaterial material(1e5f, 0.3f, 1000, 4.0f);
		auto block = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{4, 4, 4}}, material, btVector3(0, 0.4f, 0), "block");
		w.m_world.addFemBody(block.get());
		const int attached = block->attachNodesInAabbToRigidBody(btVector3(-1, 0.5f - 1e-4f, -1), btVector3(1, 0.5f + 1e-4f, 1), plate.get());
		EXPECT_EQ(attached, 25);

		auto reference = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{4, 4, 4}}, material, btVector3(0, 0.4f, 0), "reference");
		EXPECT_EQ(fixPlane(*reference, 1, 0.5f), 25);
		const btFemStaticResult statics = reference->solveStatic(btVector3(0, -9.81f, 0));
		ASSERT_TRUE(statics.m_converged);

		const btScalar h = btScalar(1.0 / 120);
		double offset = 0;
		for (int step = 0; step < 360; ++step)
		{
			w.m_world.stepSimulation(h, 1, h);
			offset = std::max(offset, attachmentOffset(*block));
		}
		const double pivotError = double(plate->getCenterOfMassTransform().getOrigin().distance(btVector3(0, 0.52f, 0)));
		double worst = 0, sag = 0;
		for (int i = 0; i < block->getNumNodes(); ++i)
		{
			worst = std::max(worst, double(block->getNodePosition(i).distance(reference->getNodePosition(i))));
			sag = std::max(sag, double(block->getNodeRestPosition(i).y() - reference->getNodePosition(i).y()) + 0.4);
		}
		double speed = 0;
		for (int i = 0; i < block->getNumNodes(); ++i) speed = std::max(speed, double(block->getNodeVelocity(i).length()));
		std::printf("plate %.3g kg: largest node distance from the static solution %.2e m (sag %.2e m), pivot error %.2e m, attachment offset %.2e m, "
					"fastest node %.2e m/s\n",
					plateMass, worst, sag, pivotError, offset, speed);
		EXPECT_LT(worst, 2e-4) << "within 1e-3 of the block's size of the static solution, plate mass " << plateMass;
		EXPECT_GT(sag, 1e-3) << "the static solution sags (the comparison means something)";
		EXPECT_LT(pivotError, 2e-4) << "plate mass " << plateMass;
		EXPECT_LT(offset, 2e-4) << "plate mass " << plateMass;
		EXPECT_LT(speed, 0.01) << "at rest, plate mass " << plateMass;
		w.m_world.removeConstraint(&hinge);
	}
}

TEST(FemAttachment, AMovingSoftBodyCarriesItsAttachedRigidBodyAlongAndMomentumIsKept)
{
	// No gravity, no joint, no damping: a soft block launched at 1 m/s drags the rigid plate
	// attached to its top face. The pair's momentum stays m_soft v0 (the attachment is internal),
	// so the plate ends up moving with the pair's centre of mass, m_soft v0 / (m_soft + m_plate).
	FemTestWorld w(btVector3(0, 0, 0));
	btBoxShape plateShape(btVector3(0.12f, 0.02f, 0.12f));
	const double plateMass = 8.0;
	auto plate = makeRigidBox(plateShape, plateMass, btTransform(btQuaternion::getIdentity(), btVector3(0, 0.52f, 0)));
	RigidInWorld plateInWorld(w.m_world, plate.get());
	auto block = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{3, 3, 3}}, btFemMaterial(1e5f, 0.3f, 1000), btVector3(0, 0.4f, 0), "block");
	w.m_world.addFemBody(block.get());
	block->attachNodesInAabbToRigidBody(btVector3(-1, 0.5f - 1e-4f, -1), btVector3(1, 0.5f + 1e-4f, 1), plate.get());
	block->setLinearVelocity(btVector3(1, 0, 0));
	const double mSoft = double(block->getTotalMass());
	const double p0 = mSoft * 1.0;
	const btScalar h = btScalar(1.0 / 120);
	double worstMomentum = 0, offset = 0;
	for (int step = 0; step < 120; ++step)
	{
		w.m_world.stepSimulation(h, 1, h);
		const double p = double(plate->getLinearVelocity().x()) * plateMass + double(block->getLinearMomentum().x());
		worstMomentum = std::max(worstMomentum, std::abs(p - p0));
		offset = std::max(offset, attachmentOffset(*block));
	}
	const double vcm = p0 / (mSoft + plateMass);
	const double plateTravel = double(plate->getCenterOfMassPosition().x());
	const double pairTravel = (plateMass * plateTravel + mSoft * double(block->getCenterOfMass().x())) / (plateMass + mSoft);
	std::printf("momentum error %.2e of %.3g kg m/s; in 1 s the pair's centre of mass travelled %.4f m (%.4f expected), the plate %.4f m; attachment offset %.2e m\n",
				worstMomentum, p0, pairTravel, vcm, plateTravel, offset);
	EXPECT_LT(worstMomentum, 1e-3 * p0);
	EXPECT_NEAR(pairTravel, vcm * 1.0, 1e-3 * vcm);
	EXPECT_NEAR(plateTravel, vcm * 1.0, 0.05 * vcm) << "the plate is carried along (it lags the centre of mass by the pair's vibration only)";
	EXPECT_LT(offset, 1e-4);
}

TEST(FemAttachment, BadAttachmentsAreClearErrors)
{
	btBoxShape shape(btVector3(0.1f, 0.1f, 0.1f));
	auto rb = makeRigidBox(shape, 1.0, btTransform::getIdentity());
	auto block = makeBox(btVector3(0.1f, 0.1f, 0.1f), {{2, 2, 2}}, btFemMaterial(1e5f, 0.3f, 1000), btVector3(0, 0, 0), "block");
	EXPECT_THROW(block->attachNodeToRigidBody(block->getNumNodes(), rb.get()), btFemError);
	EXPECT_THROW(block->attachNodeToRigidBody(0, nullptr), btFemError);
	block->fixNode(1);
	EXPECT_THROW(block->attachNodeToRigidBody(1, rb.get()), btFemError);
	block->attachNodeToRigidBody(2, rb.get());
	EXPECT_THROW(block->fixNode(2), btFemError);
	try
	{
		block->attachNodesInAabbToRigidBody(btVector3(5, 5, 5), btVector3(6, 6, 6), rb.get());
		ADD_FAILURE() << "an empty box must not attach silently";
	}
	catch (const btFemError& e)
	{
		EXPECT_NE(std::string(e.what()).find("no node lies in the box"), std::string::npos) << e.what();
		EXPECT_NE(std::string(e.what()).find("'block'"), std::string::npos) << e.what();
	}
	EXPECT_FALSE(block->checkCollideWith(rb.get())) << "an attached pair does not collide";
	EXPECT_EQ(block->detachFromRigidBody(rb.get()), 1);
	EXPECT_TRUE(block->checkCollideWith(rb.get()));
	EXPECT_TRUE(block->getAttachments().empty());
}
