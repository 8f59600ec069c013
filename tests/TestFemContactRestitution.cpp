// Contact: restitution. A stiff ball thrown at a fixed wall rebounds with the set coefficient,
// and does not rebound at restitution 0. Restitution of a pair is the product of the bodies'
// btCollisionObject::getRestitution (Bullet's rule); the wall's is 1 here.
#include "FemContactTestUtil.h"

#include <cstdio>

namespace
{
const btScalar kH = btScalar(1.0 / 60);

/// Rebound speed of the ball's centre of mass over its approach speed (both measured just
/// before the first contact and a few substeps after the bounce). No mass damping, so the
/// free flight keeps its speed.
double rebound(double restitution, bool rigidWall, double v)
{
	FemTestWorld w;
	std::unique_ptr<btFemBody> wall;
	std::unique_ptr<btBoxShape> wallShape;
	std::unique_ptr<btRigidBody> wallBody;
	if (rigidWall)
	{
		wallShape.reset(new btBoxShape(btVector3(0.05f, 0.5f, 0.5f)));
		wallBody.reset(new btRigidBody(0, nullptr, wallShape.get()));
		wallBody->setRestitution(1);
		w.m_world.addRigidBody(wallBody.get());
	}
	else
	{
		wall = makeBox(btVector3(0.05f, 0.4f, 0.4f), {{2, 6, 6}}, btFemMaterial(1e6f, 0.3f, 1000), btVector3(0, 0, 0), "wall");
		wall->fixNodesInAabb(btVector3(-1, -1, -1), btVector3(1, 1, 1));
		wall->setRestitution(1);
		w.m_world.addFemBody(wall.get());
	}
	auto ball = makeBall(0.08f, 4, btFemMaterial(5e6f, 0.3f, 1000, 0, 1e-3f), btVector3(0.3f, 0, 0), "ball");
	ball->setRestitution(btScalar(restitution));
	ball->setLinearVelocity(btVector3(btScalar(-v), 0, 0));
	w.m_world.addFemBody(ball.get());
	double approach = 0;
	int touched = -1;
	for (int step = 0; step < 60 && (touched < 0 || step < touched + 8); ++step)
	{
		const double before = double(ball->getLinearMomentum().x() / ball->getTotalMass());
		w.step(1, kH);
		EXPECT_LT(penetration(w.m_world), 2e-4);
		if (touched < 0 && w.m_world.getContactStats().m_numContacts + w.m_world.getContactStats().m_numImpacts > 0)
		{
			touched = step;
			approach = -before;
		}
	}
	EXPECT_GE(touched, 0) << "the ball never reached the wall";
	EXPECT_NEAR(approach, v, 0.05 * v);
	const double ratio = double(ball->getLinearMomentum().x() / ball->getTotalMass()) / approach;
	if (wallBody) w.m_world.removeRigidBody(wallBody.get());  // it is destroyed before the world
	return ratio;
}
}  // namespace

TEST(FemContactRestitution, ElasticReboundMatchesRestitutionAgainstFemWall)
{
	const double v = 3;
	for (double e : {0.5, 0.8})
	{
		const double out = rebound(e, false, v);
		std::printf("FEM wall, restitution %.2f: rebound / approach speed %.3f\n", e, out);
		EXPECT_NEAR(out, e, 0.1 * e);
	}
}

TEST(FemContactRestitution, ElasticReboundMatchesRestitutionAgainstRigidWall)
{
	const double v = 3, e = 0.6;
	const double out = rebound(e, true, v);
	std::printf("rigid wall, restitution %.2f: rebound / approach speed %.3f\n", e, out);
	EXPECT_NEAR(out, e, 0.1 * e);
}

TEST(FemContactRestitution, InelasticBallDoesNotRebound)
{
	const double v = 3;
	for (bool rigid : {false, true})
	{
		const double out = rebound(0, rigid, v);
		std::printf("%s wall, restitution 0: rebound / approach speed %.3f\n", rigid ? "rigid" : "FEM", out);
		EXPECT_LT(std::abs(out), 0.05);
	}
}
